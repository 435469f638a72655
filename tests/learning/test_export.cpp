// The batched MLP against the static evaluator on the same weights (export is a copy), export
// of a trained actor to AEROMLP with its normaliser and goldens (the evaluator reproduces the
// trainer's deterministic action), and the PPO driver's reproducibility and memory behaviour.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/export.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_format.hpp"
#include "reach_env.hpp"
#include "support/alloc_counter.hpp"

namespace {

using aeromanip::Activation;
using namespace aeromanip::learning;

// A-priori bound on |evaluator - trainer| for one output (docs/learning.md): each side is
// within e_L of the exact network output, with, per layer with K inputs and u the unit
// round-off, e_y = |W| e + gamma_{K+1} (|W| (|x| + e) + |b|) and e_elu = e_y + 8 u |elu(y)| + 2 u
// (ELU is 1-Lipschitz; the last terms cover expm1 or exp(z) - 1). So the two differ by at most
// 2 e_L. Computed in double from the actual weights and activations.
template <typename Scalar>
Eigen::VectorXd forward_bound(const BatchedMlp<Scalar>& net, const Scalar* params,
                              const Eigen::VectorXd& x0) {
  const double u = double(std::numeric_limits<Scalar>::epsilon()) / 2.0;
  Eigen::VectorXd x = x0, e = Eigen::VectorXd::Zero(x0.size());
  for (int l = 0; l < net.layers(); ++l) {
    const Eigen::MatrixXd W = net.weight(params, l).template cast<double>();
    const Eigen::VectorXd b = net.bias(params, l).template cast<double>();
    const double K = double(net.in_size(l) + 1);
    const double gamma = K * u / (1.0 - K * u);
    Eigen::VectorXd y = W * x + b;
    Eigen::VectorXd ey =
        W.cwiseAbs() * e + gamma * (W.cwiseAbs() * (x.cwiseAbs() + e) + b.cwiseAbs());
    if (l + 1 < net.layers()) {
      for (Eigen::Index i = 0; i < y.size(); ++i) {
        y(i) = y(i) > 0 ? y(i) : std::expm1(y(i));
        ey(i) += 8 * u * std::abs(y(i)) + 2 * u;
      }
    }
    x = y;
    e = ey;
  }
  return 2.0 * e;
}

}  // namespace

TEMPLATE_TEST_CASE("Batched MLP forward equals the static evaluator on the same weights",
                   "[learning][mlp]", float, double) {
  using S = TestType;
  using Net = aeromanip::Mlp<S, Activation::kElu, 33, 96, 48, 10>;
  BatchedMlp<S> net;
  REQUIRE(net.init({33, 96, 48, 10}, Activation::kElu, 40));
  REQUIRE(net.parameter_count() == Net::parameter_count());
  std::vector<S> params(net.parameter_count());
  aeromanip::sim::Rng rng(5);
  net.initialize(params.data(), rng, S(3));
  for (int l = 0; l < net.layers(); ++l) {  // non-zero biases
    for (int o = 0; o < net.out_size(l); ++o) {
      params[net.bias_offset(l) + std::size_t(o)] = rng.uniform(S(-0.5), S(0.5));
    }
  }
  auto eval = std::make_unique<Net>();
  for (int l = 0; l < net.layers(); ++l) {  // the copy that export does
    REQUIRE(eval->set_layer(l, params.data() + net.weight_offset(l),
                            params.data() + net.bias_offset(l)));
  }
  BatchMatrix<S> X(33, 40);
  for (Eigen::Index i = 0; i < X.size(); ++i) X(i) = rng.uniform(S(-3), S(3));
  // the full batch, then a smaller one on the same (reused) buffers
  for (const int n : {40, 5}) {
    const BatchMatrix<S> Y = net.forward(params.data(), X.leftCols(n));
    REQUIRE(Y.cols() == n);
    for (int j = 0; j < n; ++j) {
      Eigen::Matrix<S, 10, 1> y;
      eval->forward(X.col(j).data(), y.data());
      const Eigen::VectorXd bound =
          forward_bound(net, params.data(), X.col(j).template cast<double>());
      for (int i = 0; i < 10; ++i) {
        INFO("batch " << n << " sample " << j << " output " << i);
        CHECK(std::abs(double(Y(i, j)) - double(y(i))) <= bound(i));
      }
    }
  }
}

namespace {

PpoConfig small_config() {
  PpoConfig c;
  c.actor_hidden = {32, 32};
  c.critic_hidden = {32, 32};
  c.horizon = 16;
  c.minibatch_size = 128;
  c.seed = 11;
  return c;
}

}  // namespace

TEST_CASE("Exported actor: the evaluator reproduces the trainer's deterministic action",
          "[learning][export]") {
  learning_test::ReachEnv<float> env(32);
  PpoTrainer<float> tr;
  REQUIRE(tr.init(small_config(), 4, 2, 32));
  tr.reset(env, 1);
  for (int i = 0; i < 3; ++i) tr.iterate(env);  // non-trivial weights and statistics
  REQUIRE(tr.observation_statistics().count() > 1.0);

  aeromanip::sim::Rng rng(9);
  BatchMatrix<float> golden(4, 16);
  for (Eigen::Index i = 0; i < golden.size(); ++i) golden(i) = rng.uniform(-3.0f, 3.0f);
  golden.col(0).setConstant(1e3f);  // clamped by the normaliser
  const std::vector<double> low = {-2.0, -2.0}, high = {2.0, 2.0};
  const aeromanip::MlpFileData d =
      export_actor(tr, golden, default_golden_tolerance<float>(), &low, &high);
  REQUIRE(d.golden_inputs.size() == 16);
  CHECK(d.has_normalization);
  CHECK(d.norm_eps == 1e-5);
  CHECK(d.norm_clip == 5.0);

  // through the file format and back
  const std::vector<std::uint8_t> bytes = aeromanip::serialize_mlp(d);
  REQUIRE(!bytes.empty());
  aeromanip::MlpFileData back;
  REQUIRE(aeromanip::parse_mlp_bytes(bytes.data(), bytes.size(), back).ok());
  aeromanip::MlpPolicy<float, Activation::kElu, 4, 32, 32, 2> policy;
  const aeromanip::MlpLoadResult r = aeromanip::load_policy(back, policy);
  INFO(r.message);
  REQUIRE(r.ok());  // the loader re-evaluated every golden within the tolerance

  BatchMatrix<float> mu;
  tr.deterministic_action(golden, mu);
  double worst = 0.0;
  for (int j = 0; j < 16; ++j) {
    const Eigen::Vector4f o = golden.col(j);
    const auto out = policy.update(o);
    REQUIRE(out.valid);
    for (int i = 0; i < 2; ++i) {
      worst = std::max(worst, double(std::abs(out.mu(i) - mu(i, j))) /
                                  std::max(1.0, double(std::abs(mu(i, j)))));
      const float c = std::min(1.0f, std::max(-1.0f, mu(i, j)));
      CHECK(out.action(i) == Approx(2.0f * c).margin(4e-4));
    }
  }
  INFO("worst relative |evaluator - trainer| = " << worst);
  CHECK(worst <= default_golden_tolerance<float>());
  // a header export of the same data exists
  CHECK(!aeromanip::export_cpp_header(d, "trained_actor").empty());
  // a wrong golden is caught by the loader
  aeromanip::MlpFileData bad = d;
  bad.golden_outputs[3][1] += 0.01;
  CHECK(aeromanip::load_policy(bad, policy).error == aeromanip::MlpLoadError::kGoldenMismatch);
}

TEST_CASE("PPO driver: same seed, bit-identical training", "[learning][ppo]") {
  auto run = [](std::uint64_t seed) {
    learning_test::ReachEnv<float> env(32);
    PpoTrainer<float> tr;
    PpoConfig c = small_config();
    c.seed = seed;
    REQUIRE(tr.init(c, 4, 2, 32));
    tr.reset(env, seed);
    PpoIterationStats s;
    for (int i = 0; i < 4; ++i) s = tr.iterate(env);
    return std::make_pair(BatchVector<float>(tr.parameters()), s.lr);
  };
  const auto a = run(21), b = run(21), c = run(22);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);
  CHECK(a.first != c.first);
}

TEST_CASE("PPO driver: no allocation per iteration after warm-up", "[learning][ppo]") {
  learning_test::ReachEnv<float> env(32);
  PpoTrainer<float> tr;
  REQUIRE(tr.init(small_config(), 4, 2, 32));
  tr.reset(env, 3);
  tr.iterate(env);
  aeromanip_test::AllocationGuard guard;
  const PpoIterationStats s = tr.iterate(env);
  if (aeromanip_test::allocation_counting_enabled()) CHECK(guard.count() == 0);
  CHECK(s.iteration == 2);
  CHECK(s.samples == 2 * 16 * 32);
  CHECK(std::isfinite(s.kl));
  CHECK(s.lr > 0.0);
}

TEST_CASE("PPO driver: invalid settings are rejected at init", "[learning][ppo]") {
  PpoTrainer<float> tr;
  PpoConfig c = small_config();
  CHECK_FALSE(tr.init(c, 4, 2, 30));  // 16 * 30 = 480 is not a multiple of 128
  c.mini_epochs = 0;
  CHECK_FALSE(tr.init(c, 4, 2, 32));
  c = small_config();
  c.loss.e_clip = -1.0;
  CHECK_FALSE(tr.init(c, 4, 2, 32));
  BatchedMlp<float> net;
  CHECK_FALSE(net.init({4}, Activation::kElu, 8));
  CHECK_FALSE(net.init({4, 0, 2}, Activation::kElu, 8));
  CHECK_FALSE(net.init({4, 2}, Activation::kElu, 0));
}

TEST_CASE("PPO driver: the log-std cap bounds the exploration and changes nothing below it",
          "[learning][ppo]") {
  const double log_half = std::log(0.5);
  auto run = [](PpoConfig c, int iterations, double cap_from_iteration_2) {
    learning_test::ReachEnv<float> env(32);
    PpoTrainer<float> tr;
    REQUIRE(tr.init(c, 4, 2, 32));
    tr.reset(env, 5);
    PpoIterationStats s;
    for (int i = 0; i < iterations; ++i) {
      if (i == 2) tr.set_log_std_max(cap_from_iteration_2);
      s = tr.iterate(env);
    }
    return std::make_pair(BatchVector<float>(tr.parameters()), s);
  };
  const float inf = std::numeric_limits<float>::infinity();
  PpoConfig c = small_config();
  c.sigma_init = 0.0;

  // A cap far above every log-std (which moves by much less than 5 here) and an infinite one
  // leave the training bit for bit as it is without a cap.
  const auto free_run = run(c, 4, inf);
  PpoConfig high = c;
  high.log_std_max = 5.0;
  const auto high_run = run(high, 4, 5.0);
  CHECK(high_run.first == free_run.first);
  CHECK(high_run.second.lr == free_run.second.lr);

  // A binding cap at init: every log-std starts at it and stays at or below it; the entropy the
  // loss reports is that of the capped std (per component 0.5 + 0.5 log(2 pi) + log_std).
  PpoConfig capped = c;
  capped.log_std_max = log_half;
  learning_test::ReachEnv<float> env(32);
  PpoTrainer<float> tr;
  REQUIRE(tr.init(capped, 4, 2, 32));
  for (int a = 0; a < 2; ++a) CHECK(tr.log_std()(a) == static_cast<float>(log_half));
  tr.reset(env, 5);
  PpoIterationStats s;
  for (int i = 0; i < 3; ++i) {
    s = tr.iterate(env);
    for (int a = 0; a < 2; ++a) CHECK(tr.log_std()(a) <= static_cast<float>(log_half));
  }
  const double ent_bound = 2.0 * (0.5 + 0.5 * std::log(2.0 * 3.14159265358979) + log_half);
  CHECK(s.entropy <= ent_bound + 1e-5);
  // The free run's log-std is above the cap (so the cap did bind) and its parameters differ.
  const auto& fp = free_run.first;
  const Eigen::Index ls =
      Eigen::Index(tr.parameters().size()) - Eigen::Index(tr.critic().parameter_count()) - 2;
  CHECK(fp(ls) > static_cast<float>(log_half));

  // Lowered between iterations (a schedule): projected at once, the parameters before the log-std
  // are untouched by the projection itself.
  const BatchVector<float> before(tr.parameters());
  tr.set_log_std_max(std::log(0.2));
  for (int a = 0; a < 2; ++a) CHECK(tr.log_std()(a) == static_cast<float>(std::log(0.2)));
  CHECK(tr.parameters().head(ls) == before.head(ls));
  CHECK(tr.log_std_max() == std::log(0.2));
  tr.set_log_std_max(std::nan(""));  // ignored
  CHECK(tr.log_std_max() == std::log(0.2));
  const auto late = run(c, 4, std::log(0.2));  // binding from iteration 2 on
  CHECK(late.first != free_run.first);

  // NaN is rejected at init.
  PpoConfig bad = c;
  bad.log_std_max = std::nan("");
  PpoTrainer<float> t2;
  CHECK_FALSE(t2.init(bad, 4, 2, 32));
}

TEST_CASE("PPO driver: the learning-rate cap lowers the rate at once and bounds the schedule",
          "[learning][ppo]") {
  // Four iterations; from iteration 2 on the cap is set before each one (a schedule).
  auto run = [](double cap_from_iteration_2, std::vector<double>* lrs) {
    learning_test::ReachEnv<float> env(32);
    PpoTrainer<float> tr;
    REQUIRE(tr.init(small_config(), 4, 2, 32));
    tr.reset(env, 5);
    for (int i = 0; i < 4; ++i) {
      if (i >= 2) {
        const double before = tr.learning_rate();
        tr.set_max_learning_rate(cap_from_iteration_2);
        // Lowered at once when above the cap, untouched otherwise.
        CHECK(tr.learning_rate() ==
              (before > cap_from_iteration_2 ? cap_from_iteration_2 : before));
      }
      lrs->push_back(tr.iterate(env).lr);
    }
    return BatchVector<float>(tr.parameters());
  };
  std::vector<double> free_lr, same_lr, low_lr;
  // The schedule's own bound (rl_games' 1e-2) set again: bit for bit the run without it.
  const auto free_p = run(std::numeric_limits<double>::infinity(), &free_lr);
  const auto same_p = run(small_config().schedule.max_lr, &same_lr);
  CHECK(same_p == free_p);
  CHECK(same_lr == free_lr);
  // The KL-adaptive rate of this task climbs well above 3e-4 within two iterations, so a cap of
  // 3e-4 binds: every later iteration ends at or below it, and the weights differ.
  REQUIRE(free_lr[1] > 3e-4);
  const auto low_p = run(3e-4, &low_lr);
  CHECK(low_lr[0] == free_lr[0]);
  CHECK(low_lr[1] == free_lr[1]);
  CHECK(low_lr[2] <= 3e-4);
  CHECK(low_lr[3] <= 3e-4);
  CHECK(low_p != free_p);

  // Values that are not a bound are ignored: NaN, infinity, below the schedule's minimum.
  PpoTrainer<float> tr;
  REQUIRE(tr.init(small_config(), 4, 2, 32));
  tr.set_max_learning_rate(2e-3);
  CHECK(tr.max_learning_rate() == 2e-3);
  tr.set_max_learning_rate(std::nan(""));
  tr.set_max_learning_rate(std::numeric_limits<double>::infinity());
  tr.set_max_learning_rate(0.5 * small_config().schedule.min_lr);
  CHECK(tr.max_learning_rate() == 2e-3);
}
