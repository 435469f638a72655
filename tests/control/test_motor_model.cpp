// Tests for control/motor_model.hpp: exact ZOH against the closed-form step response,
// asymmetric time constants, saturation, bad-input hold.
#include <catch2/catch.hpp>
#include <cmath>

#include "aeromanip/control/motor_model.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("FirstOrderMotors matches the closed-form step response", "[motor]", float,
                   double) {
  using S = TestType;
  const auto p = motor_params_from_platform(default_platform<S>());
  REQUIRE(p.valid());
  FirstOrderMotors<S, 4> m(p);
  REQUIRE(m.thrust_N()(0) == p.thrust_min_N);
  using V = typename FirstOrderMotors<S, 4>::Vector;
  const V cmd = V::Constant(S(10));
  const S dt = S(1) / S(300);
  aeromanip_test::AllocationGuard guard;
  for (int k = 1; k <= 60; ++k) {
    m.step(cmd, dt);
    // Closed form of a first-order rise from thrust_min: exact for ZOH at any dt.
    const double t = k * static_cast<double>(dt);
    const double ref = 10.0 + (0.5 - 10.0) * std::exp(-t / static_cast<double>(p.tau_up_s));
    // float: 60 steps of ~1 ulp of 10 N each -> 60 * 1e-6 * 10 ~ 6e-4 worst case, use 1e-3.
    REQUIRE(static_cast<double>(m.thrust_N()(0)) ==
            Approx(ref).margin(std::is_same<S, float>::value ? 1e-3 : 1e-11));
  }
  REQUIRE(guard.count() == 0);
  SECTION("falling uses tau_down") {
    m.reset(V::Constant(S(10)));
    m.step(V::Constant(S(2)), dt);
    const double a = 1.0 - std::exp(-static_cast<double>(dt) / static_cast<double>(p.tau_down_s));
    REQUIRE(static_cast<double>(m.thrust_N()(1)) == Approx(10.0 - 8.0 * a).epsilon(1e-5));
  }
  SECTION("saturation, NaN and bad dt hold") {
    V c = V::Constant(S(100));
    c(2) = std::numeric_limits<S>::quiet_NaN();
    const S held = m.thrust_N()(2);
    for (int k = 0; k < 2000; ++k) m.step(c, dt);
    REQUIRE(m.thrust_N()(0) == Approx(p.thrust_max_N));
    REQUIRE(m.thrust_N()(2) == held);
    REQUIRE_FALSE(m.last_step_valid());
    const V before = m.thrust_N();
    m.step(V::Constant(S(1)), S(0));
    REQUIRE_FALSE(m.last_step_valid());
    REQUIRE(m.thrust_N() == before);
    m.step(V::Constant(S(1)), dt);
    REQUIRE(m.last_step_valid());
    m.reset(V::Constant(S(-3)));
    REQUIRE(m.thrust_N()(3) == p.thrust_min_N);
  }
}

TEMPLATE_TEST_CASE("FirstOrderLagModel: exact end state and period mean, pass-through at tau = 0",
                   "[motor]", float, double) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  FirstOrderLagModel<S, 3> m;
  m.set_time_constants(V(S(0.035), S(0.01), S(0)));
  m.reset(V(S(1), S(-2), S(5)));
  const V u(S(3), S(1), S(-4));
  const S dt = S(1) / S(300);
  const V mean = m.step(u, dt);
  // Reference: the closed-form solution x(t) = u + (x0 - u) e^{-t/tau}, its mean over [0, dt]
  // integrated numerically (Simpson, 2000 intervals: error ~1e-16 relative) in double.
  const double x0[3] = {1, -2, 5}, ud[3] = {3, 1, -4}, tau[2] = {0.035, 0.01};
  for (int i = 0; i < 2; ++i) {
    const double T = 1.0 / 300.0;
    const auto x = [&](double t) { return ud[i] + (x0[i] - ud[i]) * std::exp(-t / tau[i]); };
    const int n = 2000;
    double acc = x(0) + x(T);
    for (int k = 1; k < n; ++k) acc += (k % 2 ? 4.0 : 2.0) * x(T * k / n);
    const double mean_ref = acc * (T / n) / 3.0 / T;
    // float: a handful of ulps of O(5) values
    CHECK(static_cast<double>(mean(i)) ==
          Approx(mean_ref).epsilon(64 * std::numeric_limits<S>::epsilon()));
    CHECK(static_cast<double>(m.state()(i)) ==
          Approx(x(T)).epsilon(64 * std::numeric_limits<S>::epsilon()));
  }
  CHECK(mean(2) == u(2));  // tau = 0: pass-through
  CHECK(m.state()(2) == u(2));
  // the state converges to a held command; changing dt recomputes the gains
  for (int k = 0; k < 3000; ++k) m.step(u, k % 2 ? dt : S(2) * dt);
  CHECK(m.state()(0) == Approx(u(0)));
  CHECK(m.mean()(1) == Approx(u(1)));
}
