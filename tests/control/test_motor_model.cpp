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
