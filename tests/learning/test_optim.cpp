// Adam against torch.optim.Adam (4 steps, gradients from 1e-2 to 10), the adaptive learning-rate
// schedule and GAE against hand-computed cases, advantage normalisation.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/learning/adam.hpp"
#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/gae.hpp"
#include "aeromanip/learning/lr_schedule.hpp"
#include "fixture.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip::learning;

TEMPLATE_TEST_CASE("Adam equals torch.optim.Adam", "[learning][adam]", float, double) {
  // Same operations in the same order on each element, the bias corrections in double on both
  // sides: the only freedom left is fused multiply-add contraction and the compiler's order of
  // the element-wise expression, a few rounding errors per step, each at most u |p| after the
  // update (|step| <= lr = 1e-2 << |p|). Over 4 steps: 4 steps * 8 operations * u * |p|.
  const auto f = learning_test::read_fixture(sizeof(TestType) == 4 ? "ppo_f32.bin" : "ppo_f64.bin");
  BatchVector<TestType> p = learning_test::vec<TestType>(f.at("adam_p0"));
  Adam<TestType> adam;
  AdamParams ap;
  ap.lr = 1e-2;
  REQUIRE(adam.init(std::size_t(p.size()), ap));
  const double u = double(std::numeric_limits<TestType>::epsilon()) / 2.0;
  for (int k = 0; k < 4; ++k) {
    const BatchVector<TestType> g =
        learning_test::vec<TestType>(f.at("adam_g" + std::to_string(k)));
    aeromanip_test::AllocationGuard guard;
    adam.step(p.data(), g.data());
    if (aeromanip_test::allocation_counting_enabled()) CHECK(guard.count() == 0);
    const Eigen::VectorXd ref = learning_test::vec<double>(f.at("adam_p" + std::to_string(k + 1)));
    const double tol = double(k + 1) * 8.0 * u * ref.cwiseAbs().maxCoeff();
    const double err = (p.template cast<double>() - ref).cwiseAbs().maxCoeff();
    INFO("step " << k + 1 << ": max error " << err << ", bound " << tol);
    CHECK(err <= tol);
  }
  CHECK(adam.step_count() == 4);
}

TEST_CASE("Adaptive learning rate: rl_games AdaptiveScheduler by hand", "[learning][schedule]") {
  AdaptiveLrParams p;  // threshold 0.008, bounds [1e-6, 1e-2]
  // kl > 2 * 0.008: divide by 1.5
  CHECK(adaptive_lr_update(p, 1e-4, 0.0161) == Approx(1e-4 / 1.5).epsilon(1e-15));
  // kl < 0.5 * 0.008: multiply by 1.5
  CHECK(adaptive_lr_update(p, 1e-4, 0.0039) == Approx(1.5e-4).epsilon(1e-15));
  // inside [0.004, 0.016]: unchanged, the boundaries included
  CHECK(adaptive_lr_update(p, 1e-4, 0.008) == 1e-4);
  CHECK(adaptive_lr_update(p, 1e-4, 0.016) == 1e-4);
  CHECK(adaptive_lr_update(p, 1e-4, 0.004) == 1e-4);
  // floors and caps
  CHECK(adaptive_lr_update(p, 1.2e-6, 1.0) == 1e-6);
  CHECK(adaptive_lr_update(p, 9e-3, 0.0) == 1e-2);
  // a run of large KLs reaches min_lr and stays there; of small ones, max_lr
  double lr = 1e-4;
  for (int i = 0; i < 30; ++i) lr = adaptive_lr_update(p, lr, 0.1);
  CHECK(lr == 1e-6);
  for (int i = 0; i < 30; ++i) lr = adaptive_lr_update(p, lr, 0.0);
  CHECK(lr == 1e-2);
  p.adaptive = false;
  CHECK(adaptive_lr_update(p, 3e-4, 1.0) == 3e-4);
}

TEST_CASE("GAE with time-out bootstrap: hand-computed cases", "[learning][gae]") {
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Flags = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const double g = 0.9, l = 0.5;
  // Three environments, three steps each.
  //  env 0: no episode end; env 1: terminated after step 1; env 2: time-out after step 0.
  RowMatrix r(3, 3), v(3, 3), adv(3, 3), ret(3, 3);
  r << 1, 2, 3, 1, 2, 3, 1, 2, 3;
  v << 0.5, 0.25, 1.0, 0.5, 0.25, 1.0, 0.5, 0.25, 1.0;
  Flags done = Flags::Zero(3, 3), trunc = Flags::Zero(3, 3);
  done(1, 1) = 1;
  done(2, 0) = 1;
  trunc(2, 0) = 1;
  Eigen::VectorXd last(3);
  last << 2.0, 2.0, 2.0;
  bootstrap_and_gae(g, l, r, v, done, trunc, last, adv, ret);
  // env 0: delta_2 = 3 + 0.9*2 - 1 = 3.8; delta_1 = 2 + 0.9*1 - 0.25 = 2.65;
  //        delta_0 = 1 + 0.9*0.25 - 0.5 = 0.725
  //        A_2 = 3.8, A_1 = 2.65 + 0.45*3.8 = 4.36, A_0 = 0.725 + 0.45*4.36 = 2.687
  CHECK(adv(0, 2) == Approx(3.8).epsilon(1e-14));
  CHECK(adv(0, 1) == Approx(4.36).epsilon(1e-14));
  CHECK(adv(0, 0) == Approx(2.687).epsilon(1e-14));
  CHECK(ret(0, 0) == Approx(2.687 + 0.5).epsilon(1e-14));
  // env 1: terminal after step 1: A_1 = 2 - 0.25 = 1.75 (no bootstrap); A_2 restarts:
  //        A_2 = 3.8, A_0 = 0.725 + 0.45*1.75 = 1.5125
  CHECK(adv(1, 2) == Approx(3.8).epsilon(1e-14));
  CHECK(adv(1, 1) == Approx(1.75).epsilon(1e-14));
  CHECK(adv(1, 0) == Approx(1.5125).epsilon(1e-14));
  // env 2: time-out after step 0: r_0 becomes 1 + 0.9*V(s_0) = 1.45 and A_0 = 1.45 - 0.5 = 0.95
  //        (a time-out keeps the value of what follows; a termination would give 0.5)
  CHECK(r(2, 0) == Approx(1.45).epsilon(1e-14));
  CHECK(adv(2, 0) == Approx(0.95).epsilon(1e-14));
  CHECK(adv(2, 1) == Approx(4.36).epsilon(1e-14));
  // lambda = 1, gamma = 1, no ends: A_t + V_t is the sum of the remaining rewards + last value
  RowMatrix r1(1, 4), v1 = RowMatrix::Constant(1, 4, 0.3), a1(1, 4), R1(1, 4);
  r1 << 1, 2, 3, 4;
  Flags z = Flags::Zero(1, 4);
  Eigen::VectorXd last1 = Eigen::VectorXd::Constant(1, 10.0);
  bootstrap_and_gae(1.0, 1.0, r1, v1, z, z, last1, a1, R1);
  CHECK(R1(0, 0) == Approx(20.0).epsilon(1e-14));
  CHECK(R1(0, 3) == Approx(14.0).epsilon(1e-14));
  // value_bootstrap off: the reward is left alone
  RowMatrix r2 = RowMatrix::Constant(1, 1, 1.0), v2 = RowMatrix::Constant(1, 1, 0.5), a2(1, 1),
            R2(1, 1);
  Flags one = Flags::Ones(1, 1);
  Eigen::VectorXd last2 = Eigen::VectorXd::Zero(1);
  bootstrap_and_gae(0.9, 0.5, r2, v2, one, one, last2, a2, R2, false);
  CHECK(a2(0, 0) == Approx(0.5).epsilon(1e-14));
}

TEST_CASE("Advantage normalisation: zero mean, unit (Bessel) std", "[learning][gae]") {
  Eigen::VectorXd a(5);
  a << 1, 2, 3, 4, 10;
  const double mean = 4.0;
  const double sd = std::sqrt((9 + 4 + 1 + 0 + 36) / 4.0);
  Eigen::VectorXd expect = (a.array() - mean) / (sd + 1e-8);
  normalize_advantages(a);
  CHECK((a - expect).cwiseAbs().maxCoeff() < 1e-15);
}
