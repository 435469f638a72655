// The composed flight controller without a plant: rate gating, the external-action entry,
// holds, arming, failsafe, the joint reference slew, configuration checks and the PX4 setpoint
// scaling.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace aeromanip;

// A deterministic outer policy that records how often it is called and returns a fixed action.
template <typename S>
struct CountingPolicy {
  struct Output {
    Eigen::Matrix<S, 10, 1> action;
    bool valid;
  };
  int calls = 0;
  int resets = 0;
  bool return_nan = false;
  Eigen::Matrix<S, 10, 1> value = Eigen::Matrix<S, 10, 1>::Zero();
  Output update(const Eigen::Matrix<S, 33, 1>& o) noexcept {
    ++calls;
    Output out{value, o.allFinite()};
    if (return_nan) out.action(0) = std::numeric_limits<S>::quiet_NaN();
    return out;
  }
  void reset() noexcept { ++resets; }
};

template <typename S>
FlightMeasurement<S, 3> hover_measurement() {
  FlightMeasurement<S, 3> m;
  m.p_WB = Vector3<S>(0, 0, S(1.5));
  m.theta_rad = Eigen::Matrix<S, 3, 1>(S(0.6), S(-0.6), S(0));
  return m;
}

template <typename S>
SE3<S> goal() {
  return goal_from_position_rpy(Vector3<S>(S(0.3), S(0), S(1.3)), Vector3<S>(Vector3<S>::Zero()));
}

template <typename S, typename Inner>
using Pipe = FlightController<Inner, CountingPolicy<S>>;

}  // namespace

TEMPLATE_TEST_CASE("Flight controller gates the policy by tick count", "[pipeline]", float,
                   double) {
  using S = TestType;
  using P = Pipe<S, DelayEstimatorController<S, 3>>;
  const auto plat = default_platform<S>();
  CountingPolicy<S> pol;
  SECTION("100 Hz over 300 Hz: every third tick, the first one included") {
    P fc(P::default_params(plat), pol);
    fc.arm();
    for (int k = 0; k < 30; ++k) {
      REQUIRE(fc.policy_due() == (k % 3 == 0));
      const auto& out = fc.step(hover_measurement<S>(), goal<S>());
      REQUIRE(out.status.has(FlightFlag::kPolicyEvaluated) == (k % 3 == 0));
    }
    REQUIRE(pol.calls == 10);
  }
  SECTION("the paper's hardware setting: policy and estimator both at 100 Hz") {
    const auto p = P::default_params(plat, S(100), S(100));
    REQUIRE(p.validate() == nullptr);
    REQUIRE(p.inner.dt_nominal_s == Approx(0.01));
    P fc(p, pol);
    fc.arm();
    for (int k = 0; k < 10; ++k) fc.step(hover_measurement<S>(), goal<S>());
    REQUIRE(pol.calls == 10);
  }
  SECTION("disarmed: the policy is never called and every output is zero") {
    P fc(P::default_params(plat), pol);
    for (int k = 0; k < 6; ++k) {
      const auto& out = fc.step(hover_measurement<S>(), goal<S>());
      REQUIRE(out.status.has(FlightFlag::kDisarmed));
      REQUIRE(out.rotor_thrust_N.isZero());
      REQUIRE(out.motor_command.isZero());
      REQUIRE(out.joint_torque_Nm.isZero());
    }
    REQUIRE(pol.calls == 0);
  }
}

TEMPLATE_TEST_CASE("step() is step_with_action() after the policy", "[pipeline]", float, double) {
  using S = TestType;
  using P = Pipe<S, DelayEstimatorController<S, 3>>;
  const auto plat = default_platform<S>();
  CountingPolicy<S> pol;
  pol.value << S(0.2), S(-0.1), S(0.05), S(0.1), S(0), S(-0.1), S(0.3), S(0.2), S(-0.4), S(0.1);
  P a(P::default_params(plat), pol);
  FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>> b(P::default_params(plat));
  a.arm();
  b.arm();
  FlightMeasurement<S, 3> m = hover_measurement<S>();
  for (int k = 0; k < 60; ++k) {
    m.omega_B = Vector3<S>(S(0.01) * S(k % 7), S(-0.02), S(0.005) * S(k % 3));
    m.theta_dot_rad_s(0) = S(0.01) * S(k % 5);
    REQUIRE(a.policy_due() == b.policy_due());
    typename P::RawAction raw = P::RawAction::Constant(std::numeric_limits<S>::quiet_NaN());
    if (b.policy_due()) {
      const auto o = b.observe(m, goal<S>());
      REQUIRE(o.valid);
      raw = pol.value;  // what the policy returns for it
    }
    const auto oa = a.step(m, goal<S>());
    const auto ob = b.step_with_action(m, raw);
    // Bit-identical: the same code runs after the policy.
    REQUIRE(oa.rotor_thrust_N == ob.rotor_thrust_N);
    REQUIRE(oa.joint_torque_Nm == ob.joint_torque_Nm);
    REQUIRE(oa.status.bits == ob.status.bits);
  }
}

TEMPLATE_TEST_CASE("Bad input never reaches an actuator", "[pipeline][safety]", float, double) {
  using S = TestType;
  using P = Pipe<S, IndiController<S, 3>>;
  const auto plat = default_platform<S>();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  CountingPolicy<S> pol;
  pol.value(0) = S(0.5);
  typename P::Params params = P::default_params(plat);
  P fc(params, pol);
  fc.arm();
  for (int k = 0; k < 9; ++k) fc.step(hover_measurement<S>(), goal<S>());
  const auto good = fc.output();
  const auto good_action = fc.telemetry().action.physical;

  SECTION("a non-finite policy output: the last valid action is held") {
    pol.return_nan = true;
    for (int k = 0; k < 6; ++k) {
      aeromanip_test::AllocationGuard guard;
      const auto& out = fc.step(hover_measurement<S>(), goal<S>());
      REQUIRE(guard.count() == 0);
      REQUIRE(out.rotor_thrust_N.allFinite());
      if (k % 3 == 0) REQUIRE(out.status.has(FlightFlag::kPolicyRejected));
      REQUIRE(fc.telemetry().action.physical == good_action);
    }
  }
  SECTION("a non-finite goal: flagged, the policy not fed") {
    const int before = pol.calls;
    SE3<S> bad = goal<S>();
    bad.translation()(0) = nan;
    const auto& out = fc.step(hover_measurement<S>(), bad);
    REQUIRE(out.status.has(FlightFlag::kBadGoal));
    REQUIRE(out.status.has(FlightFlag::kPolicyRejected));
    REQUIRE(pol.calls == before);
    REQUIRE(out.rotor_thrust_N.allFinite());
  }
  SECTION("unusable measurements: held, then the failsafe after failsafe_ticks") {
    FlightMeasurement<S, 3> m = hover_measurement<S>();
    m.omega_B(1) = nan;
    for (int k = 1; k <= params.failsafe_ticks + 5; ++k) {
      aeromanip_test::AllocationGuard guard;
      const auto& out = fc.step(m, goal<S>());
      REQUIRE(guard.count() == 0);
      REQUIRE(out.status.has(FlightFlag::kBadMeasurement));
      REQUIRE(out.rotor_thrust_N.allFinite());
      REQUIRE(out.joint_torque_Nm.allFinite());
      if (k <= params.failsafe_ticks) {
        REQUIRE_FALSE(out.status.has(FlightFlag::kFailsafe));
        REQUIRE(out.rotor_thrust_N == good.rotor_thrust_N);  // inner command and collective held
      } else {
        REQUIRE(out.status.has(FlightFlag::kFailsafe));
        const S hover = params.mellinger.mass_kg * kGravity<S> / S(4);
        for (int i = 0; i < 4; ++i) REQUIRE(out.rotor_thrust_N(i) == Approx(hover).epsilon(1e-5));
        REQUIRE(out.joint_torque_Nm.isZero());
      }
    }
    // Recovery: the next usable measurement leaves the failsafe.
    const auto& out = fc.step(hover_measurement<S>(), goal<S>());
    REQUIRE_FALSE(out.status.has(FlightFlag::kFailsafe));
  }
  SECTION("a quaternion that cannot be normalised is an unusable measurement") {
    FlightMeasurement<S, 3> m = hover_measurement<S>();
    m.q_WB.coeffs().setZero();
    REQUIRE_FALSE(m.usable());
    REQUIRE(fc.step(m, goal<S>()).status.has(FlightFlag::kBadMeasurement));
  }
}

TEMPLATE_TEST_CASE("Arming restarts every history: replays are bit-identical", "[pipeline]", float,
                   double) {
  using S = TestType;
  using P = Pipe<S, CascadedPidController<S, 3>>;
  CountingPolicy<S> pol;
  pol.value << S(0.1), S(0.2), S(-0.3), S(0), S(0.1), S(0), S(0.2), S(0.5), S(-0.2), S(0.3);
  P fc(P::default_params(default_platform<S>()), pol);
  const auto fly = [&](Eigen::Matrix<S, 4, Eigen::Dynamic>* log) {
    fc.arm();
    FlightMeasurement<S, 3> m = hover_measurement<S>();
    for (int k = 0; k < 40; ++k) {
      m.theta_rad(1) = S(-0.6) + S(0.01) * S(k);
      log->col(k) = fc.step(m, goal<S>()).rotor_thrust_N;
    }
    fc.disarm();
  };
  Eigen::Matrix<S, 4, Eigen::Dynamic> a(4, 40), b(4, 40);
  fly(&a);
  REQUIRE(fc.step(hover_measurement<S>(), goal<S>()).status.has(FlightFlag::kDisarmed));
  fly(&b);
  REQUIRE(a == b);
  REQUIRE(pol.resets >= 2);
}

TEMPLATE_TEST_CASE("The joint reference slews toward the policy's joint angles at its rate",
                   "[pipeline]", float, double) {
  using S = TestType;
  using P = Pipe<S, DelayEstimatorController<S, 3>>;
  CountingPolicy<S> pol;
  pol.value.setZero();
  pol.value.template tail<3>() << S(1), S(-1), S(0.5);  // upper, lower, 3/4 of each range
  auto params = P::default_params(default_platform<S>());
  const auto target = decode_action(params.action, pol.value).theta_d_rad;
  const FlightMeasurement<S, 3> m = hover_measurement<S>();  // joints at (0.6, -0.6, 0)
  SECTION("off (the default): the inner loop tracks theta_d from the first tick") {
    REQUIRE(params.joint_slew_rate_rad_s == S(0));
    P fc(params, pol);
    fc.arm();
    fc.step(m, goal<S>());
    REQUIRE(fc.telemetry().reference.theta_d == target);
  }
  SECTION("on: from the measured angles, at most rate / inner rate per tick, then the target") {
    const S rate = S(6);
    params.joint_slew_rate_rad_s = rate;
    REQUIRE(params.validate() == nullptr);
    P fc(params, pol);
    const S step = rate / params.inner_rate_Hz;
    for (int flight = 0; flight < 2; ++flight) {  // arm() starts again from the measurement
      fc.arm();
      for (int k = 0; k < 200; ++k) {
        fc.step(m, goal<S>());
        const auto& ref = fc.telemetry().reference.theta_d;
        REQUIRE(fc.telemetry().action.theta_d_rad == target);  // the policy's, unchanged
        // Closed form: after k + 1 ticks the reference has moved min((k + 1) step, |d|) toward
        // the target, d = target - measured. The controller sums k + 1 steps instead: at most
        // 70 float roundings of values below 2 during the ramps (< 1e-5), exact once there.
        for (int j = 0; j < 3; ++j) {
          const S d = target(j) - m.theta_rad(j);
          const S moved = std::min(S(k + 1) * step, std::abs(d));
          REQUIRE(ref(j) == Approx(m.theta_rad(j) + (d < 0 ? -moved : moved)).margin(1e-5));
        }
      }
      // (1.57 - 0.6) / 0.02 = 49 ticks for the shoulder, 70 for the elbow: all there by now.
      REQUIRE((fc.telemetry().reference.theta_d - target).cwiseAbs().maxCoeff() <= S(1e-5));
    }
  }
  SECTION("refused when negative or NaN") {
    params.joint_slew_rate_rad_s = S(-1);
    REQUIRE(std::string(params.validate()).find("joint_slew_rate_rad_s") != std::string::npos);
    params.joint_slew_rate_rad_s = std::numeric_limits<S>::quiet_NaN();
    REQUIRE(params.validate() != nullptr);
  }
}

TEMPLATE_TEST_CASE("Configuration errors are caught at init with a message", "[pipeline]", float,
                   double) {
  using S = TestType;
  using P = Pipe<S, DelayEstimatorController<S, 3>>;
  const auto plat = default_platform<S>();
  const auto ok = P::default_params(plat);
  REQUIRE(ok.validate() == nullptr);
  SECTION("inner rate not a multiple of the policy rate") {
    auto p = ok;
    p.policy_rate_Hz = S(70);
    REQUIRE(p.validate() != nullptr);
  }
  SECTION("the inner loop's filters designed for another period") {
    auto p = ok;
    p.inner_rate_Hz = S(200);  // inner.dt_nominal_s still 1/300
    p.policy_rate_Hz = S(100);
    REQUIRE(std::string(p.validate()).find("dt_nominal_s") != std::string::npos);
  }
  SECTION("default-constructed controller parameters are not a silent trap") {
    REQUIRE(typename DelayEstimatorController<S, 3>::Params{}.validate() != nullptr);
    REQUIRE(typename IndiController<S, 3>::Params{}.validate() != nullptr);
    REQUIRE(typename CascadedPidController<S, 3>::Params{}.validate() != nullptr);
    REQUIRE(QuadXAllocatorParams<S>{}.validate() != nullptr);
    auto p = ok;
    p.inner = typename DelayEstimatorController<S, 3>::Params{};
    REQUIRE(std::string(p.validate()).find("Mbar") != std::string::npos);
  }
  SECTION("action joint ranges beyond the arm's limits") {
    auto p = ok;
    p.action.high(ActionLayout<3>::kJoints) = S(3);
    REQUIRE(p.validate() != nullptr);
  }
  SECTION("Mellinger from the platform: collective range of four rotors, nominal mass") {
    const auto m = mellinger_params_from_platform(plat);
    REQUIRE(m.thrust_min_N == Approx(4 * plat.rotor.thrust_min_N));
    REQUIRE(m.thrust_max_N == Approx(4 * plat.rotor.thrust_max_N));
    REQUIRE(m.mass_kg == Approx(plat.total_mass_kg()));
  }
}

TEMPLATE_TEST_CASE("The paper-literal estimator: raw tau(t - L) fed back, no actuator model",
                   "[pipeline]", float, double) {
  using S = TestType;
  using Tde = DelayEstimatorController<S, 3>;
  const auto plat = default_platform<S>();
  const auto ours = Pipe<S, Tde>::default_params(plat);
  // The project's default form: the rotor lag models the base torque, the mixer's achieved
  // torque is fed back.
  REQUIRE(ours.feed_back_achieved_torque);
  REQUIRE(ours.inner.base_actuator_tau_s == plat.rotor.tau_up_s);
  REQUIRE(ours.inner.base_actuator_tau_s > S(0));
  auto lit = ours;
  REQUIRE(set_paper_literal_estimator(lit));
  CHECK_FALSE(lit.feed_back_achieved_torque);
  CHECK(lit.inner.base_actuator_tau_s == S(0));
  CHECK(lit.inner.joint_actuator_tau_s == S(0));
  CHECK(lit.validate() == nullptr);
  // Everything else is left as it was.
  CHECK(lit.inner.kp == ours.inner.kp);
  CHECK(lit.inner.Mbar == ours.inner.Mbar);
  CHECK(lit.inner.accel_cutoff_Hz == ours.inner.accel_cutoff_Hz);

  // Baselines have no actuator model: refused, nothing changed.
  auto pid = Pipe<S, CascadedPidController<S, 3>>::default_params(plat);
  auto indi = Pipe<S, IndiController<S, 3>>::default_params(plat);
  CHECK_FALSE(set_paper_literal_estimator(pid));
  CHECK_FALSE(set_paper_literal_estimator(indi));
  CHECK(pid.feed_back_achieved_torque);
  CHECK(indi.feed_back_achieved_torque);

  // Flown on the same measurements and action the two forms command different base torques once
  // the first commands are in the delay line (the literal H-hat holds the raw command, ours its
  // lagged response), and both stay finite.
  CountingPolicy<S> pa, pb;
  pa.value(0) = pb.value(0) = S(0.4);  // a lateral acceleration: a tilt, so a torque
  Pipe<S, Tde> a(ours, pa), b(lit, pb);
  a.arm();
  b.arm();
  const auto m = hover_measurement<S>();
  S max_diff = 0;
  for (int k = 0; k < 30; ++k) {
    const auto& oa = a.step(m, goal<S>());
    const auto ta = oa.rotor_thrust_N;
    const auto& ob = b.step(m, goal<S>());
    REQUIRE(ta.allFinite());
    REQUIRE(ob.rotor_thrust_N.allFinite());
    max_diff = std::max(max_diff, (ta - ob.rotor_thrust_N).cwiseAbs().maxCoeff());
  }
  CHECK(max_diff > S(1e-3));
}

TEMPLATE_TEST_CASE("PX4 setpoints: the quad-X closed form", "[pipeline][px4]", float, double) {
  using S = TestType;
  const auto plat = default_platform<S>();
  const QuadXAllocator<S> alloc(allocator_params_from_platform(plat));
  const Px4SetpointScaling<S> px4(alloc.effectiveness(), plat.rotor.thrust_max_N);
  REQUIRE(px4.valid());
  // Symmetric quad-X, rotors at +-d on both axes, thrust_max T per rotor: the inverse's roll
  // column is +-1/(4 d T) on all four rotors, so s_rp = sqrt(4/(4dT)^2 / 2) = 1/(2 sqrt(2) d T);
  // yaw column +-1/(4 kappa T): s_y = 1/(4 kappa T); thrust column 1/(4 T): s_T = 1/(4 T).
  using std::sqrt;
  const S T = plat.rotor.thrust_max_N;
  const S d = plat.base.arm_length_m / sqrt(S(2));
  const S tol = S(100) * std::numeric_limits<S>::epsilon();
  REQUIRE(px4.scale()(0) == Approx(S(1) / (S(2) * sqrt(S(2)) * d * T)).epsilon(tol));
  REQUIRE(px4.scale()(1) == Approx(px4.scale()(0)).epsilon(tol));
  REQUIRE(px4.scale()(2) == Approx(S(1) / (S(4) * plat.rotor.kappa_m * T)).epsilon(tol));
  REQUIRE(px4.scale()(3) == Approx(S(1) / (S(4) * T)).epsilon(tol));
  // Full collective maps to -1 (FRD z), a positive FLU roll torque to positive FRD roll, a
  // positive FLU pitch torque (nose down in FLU = y left) to negative FRD pitch.
  Eigen::Matrix<S, 4, 1> w;
  w << S(4) * T, S(0.1), S(0.2), S(0.05);
  const auto sp = px4.from_wrench(w);
  REQUIRE(sp.thrust_FRD.z() == Approx(-1).epsilon(tol));
  REQUIRE(sp.thrust_FRD.template head<2>().isZero());
  REQUIRE(sp.torque_FRD(0) > S(0));
  REQUIRE(sp.torque_FRD(1) < S(0));
  REQUIRE(sp.torque_FRD(2) < S(0));
  // PX4's mixer (inverse columns divided by the scales) applied to the normalised setpoint gives
  // back the allocator's rotor thrusts, normalised by thrust_max.
  const Eigen::Matrix<S, 4, 1> t = alloc.thrusts_from_wrench(w);
  Eigen::Matrix<S, 4, 4> B;  // rows tau_x, tau_y, tau_z, F_z in FRD, per normalised actuator
  B.row(0) = T * alloc.effectiveness().row(1);
  B.row(1) = -T * alloc.effectiveness().row(2);
  B.row(2) = -T * alloc.effectiveness().row(3);
  B.row(3) = -T * alloc.effectiveness().row(0);
  Eigen::Matrix<S, 4, 4> mix = B.inverse();
  for (int c = 0; c < 4; ++c) mix.col(c) /= px4.scale()(c);
  Eigen::Matrix<S, 4, 1> sp4;
  sp4 << sp.torque_FRD, sp.thrust_FRD.z();
  const Eigen::Matrix<S, 4, 1> u = mix * sp4;
  for (int i = 0; i < 4; ++i) REQUIRE(u(i) == Approx(t(i) / T).epsilon(S(10) * tol));
}

TEST_CASE("FlightMeasurement::cast converts every field and keeps the flag", "[pipeline]") {
  FlightMeasurement<double, 3> d;
  d.p_WB << 0.1, -0.2, 1.3;
  d.q_WB = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2);
  d.v_WB << 1.0 / 3.0, 2.0, -0.5;
  d.omega_B << 0.01, -0.02, 0.03;
  d.theta_rad << 0.4, -0.6, 0.7;
  d.theta_dot_rad_s << -1.0, 0.25, 2.0 / 3.0;
  d.valid = false;
  const FlightMeasurement<float, 3> f = d.cast<float>();
  CHECK(f.p_WB == d.p_WB.cast<float>());
  CHECK(f.q_WB.coeffs() == d.q_WB.coeffs().cast<float>());
  CHECK(f.v_WB == d.v_WB.cast<float>());
  CHECK(f.omega_B == d.omega_B.cast<float>());
  CHECK(f.theta_rad == d.theta_rad.cast<float>());
  CHECK(f.theta_dot_rad_s == d.theta_dot_rad_s.cast<float>());
  CHECK_FALSE(f.valid);
  d.valid = true;
  CHECK(d.cast<float>().valid);
}
