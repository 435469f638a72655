// Running mean / variance (rl_games RunningMeanStd) against a two-pass reference over all the
// data, and its normalisation against the evaluator's ObservationNormalizer (bit for bit).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "aeromanip/learning/running_mean_std.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/sim/random.hpp"
#include "support/alloc_counter.hpp"

using aeromanip::learning::RunningMeanStd;

TEST_CASE("RunningMeanStd equals a two-pass reference", "[learning][statistics]") {
  // rl_games starts from (mean 0, var 1, count 1) and merges each batch's mean and unbiased
  // variance. Written as one pooled computation, that is a weighted two-pass over groups: the
  // prior (1 point at 0 with "within" sum of squares 1) and each batch b (n_b points, within sum
  // of squares SS_b n_b / (n_b - 1), since the batch variance has Bessel's correction):
  //   mean = sum x / (1 + N)
  //   var  = [1 + sum_b SS_b n_b / (n_b - 1) + 1 (0 - mean)^2 + sum_b n_b (mean_b - mean)^2]
  //          / (1 + N)
  // Both are sums of O(N) double terms of similar magnitude: agreement to 1e-12 relative.
  aeromanip::sim::Rng rng(42);
  const int F = 3;
  const std::vector<int> counts = {2, 7, 64, 5, 128};
  RunningMeanStd rms;
  REQUIRE(rms.init(F));
  std::vector<Eigen::MatrixXd> batches;
  for (int n : counts) {
    Eigen::MatrixXd X(F, n);
    for (int j = 0; j < n; ++j) {
      X(0, j) = rng.normal<double>() * 3.0 + 10.0;  // offset: catastrophic in a one-pass formula
      X(1, j) = rng.uniform(-1.0, 1.0);
      X(2, j) = 1e-3 * rng.normal<double>();
    }
    batches.push_back(X);
    aeromanip_test::AllocationGuard guard;
    rms.update(X);
    if (aeromanip_test::allocation_counting_enabled()) CHECK(guard.count() == 0);
  }
  double N = 0;
  for (int n : counts) N += n;
  CHECK(rms.count() == 1.0 + N);
  for (int i = 0; i < F; ++i) {
    double sum = 0.0;
    for (const auto& X : batches) sum += X.row(i).sum();
    const double mean = sum / (1.0 + N);
    double within = 1.0, between = mean * mean;
    for (const auto& X : batches) {
      const double n = double(X.cols());
      const double mb = X.row(i).mean();
      const double ss = (X.row(i).array() - mb).square().sum();
      within += ss * n / (n - 1.0);
      between += n * (mb - mean) * (mb - mean);
    }
    const double var = (within + between) / (1.0 + N);
    CHECK(rms.mean()(i) == Approx(mean).epsilon(1e-12).margin(1e-15));
    CHECK(rms.var()(i) == Approx(var).epsilon(1e-12));
  }
  // a single-sample batch carries no variance: ignored
  Eigen::MatrixXd one = Eigen::MatrixXd::Ones(F, 1);
  const double c = rms.count();
  rms.update(one);
  CHECK(rms.count() == c);
  rms.reset();
  CHECK(rms.count() == 1.0);
  CHECK(rms.mean().isZero());
  CHECK(rms.var().isOnes());
}

TEMPLATE_TEST_CASE("RunningMeanStd normalisation equals the evaluator's normaliser bit for bit",
                   "[learning][statistics]", float, double) {
  aeromanip::sim::Rng rng(7);
  const int F = 6;
  RunningMeanStd rms;
  REQUIRE(rms.init(F));
  Eigen::MatrixXd X(F, 50);
  for (int j = 0; j < 50; ++j) {
    for (int i = 0; i < F; ++i) X(i, j) = rng.normal<double>() * (i + 1) + i;
  }
  rms.update(X);
  aeromanip::ObservationNormalizer<TestType, F> ref;
  REQUIRE(ref.set(rms.mean().data(), rms.var().data(), rms.eps(), rms.clip()));
  Eigen::Matrix<TestType, F, Eigen::Dynamic> obs = (X * 3.0).cast<TestType>();  // some clamped
  Eigen::Matrix<TestType, F, Eigen::Dynamic> out(F, 50);
  rms.normalize(obs, out);
  int clamped = 0;
  for (int j = 0; j < 50; ++j) {
    Eigen::Matrix<TestType, F, 1> r;
    ref.apply(obs.col(j).data(), r.data());
    CHECK(r == out.col(j));
    clamped += (out.col(j).cwiseAbs().array() == TestType(5)).count() > 0 ? 1 : 0;
  }
  CHECK(clamped > 0);
  // denormalise inverts normalise inside the clip range
  Eigen::Matrix<TestType, 1, Eigen::Dynamic> v(1, 3), vn(1, 3), back(1, 3);
  RunningMeanStd vs;
  REQUIRE(vs.init(1));
  Eigen::MatrixXd vals(1, 4);
  vals << 1.0, 2.0, 4.0, 8.0;
  vs.update(vals);
  v << TestType(1.5), TestType(3), TestType(6);
  vs.normalize(v, vn);
  vs.denormalize(vn, back);
  for (int j = 0; j < 3; ++j)
    CHECK(back(j) == Approx(v(j)).epsilon(10 * std::numeric_limits<TestType>::epsilon()));
}
