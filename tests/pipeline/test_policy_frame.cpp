// What the policy is given beyond the paper's controller: the goal trim (integral action on the
// policy's own error), the heading frame (the world turned about the vertical), a calibrated
// kinematic arm and the goal-motion frame (the flight seen from a frame moving with the goal).
// Each is off by default; these tests check them against closed forms and
// against independent replicas, and that they change nothing while off.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/goal_motion.hpp"
#include "aeromanip/pipeline/goal_trim.hpp"
#include "aeromanip/pipeline/heading_frame.hpp"
#include "support/alloc_counter.hpp"

namespace {

using namespace aeromanip;
using aeromanip_test::tol;

// A fixed smooth map from the observation to a normalised action (a random linear layer and
// tanh): the action depends on every observation element, so equal actions mean equal inputs.
template <typename S>
struct LinearTanhPolicy {
  struct Output {
    Eigen::Matrix<S, 10, 1> action;
    bool valid;
  };
  Eigen::Matrix<S, 10, 33> W;
  Eigen::Matrix<S, 33, 1> last = Eigen::Matrix<S, 33, 1>::Zero();
  LinearTanhPolicy() {
    std::mt19937_64 g(11);
    std::normal_distribution<double> n(0.0, 0.3);
    for (int r = 0; r < 10; ++r)
      for (int c = 0; c < 33; ++c) W(r, c) = S(n(g));
  }
  Output update(const Eigen::Matrix<S, 33, 1>& o) noexcept {
    last = o;
    Eigen::Matrix<S, 10, 1> a = W * o;
    for (int i = 0; i < 10; ++i) a(i) = std::tanh(a(i));
    return {a, o.allFinite()};
  }
  void reset() noexcept {}
};

template <typename S>
FlightMeasurement<S, 3> measurement(S t) {
  FlightMeasurement<S, 3> m;
  m.p_WB = Vector3<S>(S(0.4) + S(0.1) * std::sin(t), S(-0.3), S(1.5));
  m.v_WB = Vector3<S>(S(0.2), S(-0.1) * std::cos(t), S(0.05));
  m.q_WB = Quaternion<S>(Eigen::AngleAxis<S>(S(0.7) + S(0.05) * t, Vector3<S>::UnitZ()) *
                         Eigen::AngleAxis<S>(S(0.1), Vector3<S>::UnitX()));
  m.omega_B = Vector3<S>(S(0.1), S(-0.2), S(0.3) * std::sin(t));
  m.theta_rad = Eigen::Matrix<S, 3, 1>(S(0.6), S(-0.5), S(0.2));
  m.theta_dot_rad_s = Eigen::Matrix<S, 3, 1>(S(0.1), S(0), S(-0.1));
  return m;
}

// The measurement of the same flight in a world turned by Rz(a).
template <typename S>
FlightMeasurement<S, 3> turned(const FlightMeasurement<S, 3>& m, S a) {
  const HeadingTurn<S> t = HeadingTurn<S>::by(a);
  FlightMeasurement<S, 3> r = m;
  r.p_WB = t.apply(m.p_WB);
  r.v_WB = t.apply(m.v_WB);
  r.q_WB = Quaternion<S>(t.apply(Matrix3<S>(m.q_WB.toRotationMatrix())));
  return r;
}

template <typename S>
SE3<S> goal(S t) {
  return goal_from_position_rpy(Vector3<S>(S(0.9), S(0.2) * std::cos(t), S(1.2)),
                                Vector3<S>(S(0.3), S(-0.2), S(2.5)));
}

template <typename S>
S heading_of(const Matrix3<S>& R) {
  return std::atan2(R(1, 0), R(0, 0));
}

// Flies controller a through the flight measurement(t), goal(t) and b through the same flight
// mapped by map(t, m, G) -> {m', G'} for 60 ticks: on policy ticks both policies must be given
// the same input, and on every tick both vehicles must get the same rotor thrusts and joint
// torques (within eps and 10 eps); extra() adds a test's own checks after each tick.
template <typename S, class FC, class Map, class Extra>
void fly_alike(FC& a, const LinearTanhPolicy<S>& pa, FC& b, const LinearTanhPolicy<S>& pb, Map map,
               S eps, Extra extra) {
  for (int k = 0; k < 60; ++k) {
    const S time = S(k) / S(300);
    const auto m = measurement<S>(time);
    const SE3<S> G = goal<S>(time);
    const auto mapped = map(time, m, G);
    const auto& oa = a.step(m, G);
    const auto& ob = b.step(mapped.first, mapped.second);
    if (k % 3 == 0) REQUIRE((pa.last - pb.last).cwiseAbs().maxCoeff() < eps);  // same input
    REQUIRE((oa.rotor_thrust_N - ob.rotor_thrust_N).cwiseAbs().maxCoeff() < eps * S(10));
    REQUIRE((oa.joint_torque_Nm - ob.joint_torque_Nm).cwiseAbs().maxCoeff() < eps * S(10));
    extra();
  }
}

}  // namespace

TEMPLATE_TEST_CASE("goal trim: the closed form of a constant offset, anti-windup, bad input",
                   "[pipeline][goal_trim]", float, double) {
  using S = TestType;
  GoalTrimParams<S> p;
  p.enabled = true;
  p.position_gain_per_s = S(1.5);
  p.attitude_gain_per_s = S(0.8);
  const S dt = S(0.01);
  const SE3<S> G = goal<S>(S(0));
  const Vector3<S> b(S(0.03), S(-0.05), S(0.02));  // where the "policy" misses in position
  const Vector3<S> c(S(0.05), S(0.02), S(-0.04));  // and in orientation ({G})

  SECTION("disabled: the goal is handed over unchanged and nothing is integrated") {
    GoalTrim<S> off;
    const SE3<S> E(G.rotation(), Vector3<S>(G.translation() - b));
    for (int k = 0; k < 10; ++k) {
      const SE3<S> out = off.update(E, G, dt);
      REQUIRE(out.translation() == G.translation());
      REQUIRE(out.rotation() == G.rotation());
    }
    REQUIRE(off.position_offset_W().isZero());
    REQUIRE(!off.active());
  }
  SECTION("a policy that settles at a constant offset: e_n = b (1 - k dt)^n, exactly") {
    GoalTrim<S> trim(p);
    SE3<S> given = G;  // what the policy was given last
    for (int n = 1; n <= 400; ++n) {
      // The policy puts the end effector at its goal minus b, turned by -c.
      const SE3<S> E(Matrix3<S>(given.rotation() * so3_exp(Vector3<S>(-c))),
                     Vector3<S>(given.translation() - b));
      given = trim.update(E, G, dt);
      REQUIRE(trim.active());
      const Vector3<S> e_p = G.translation() - (given.translation() - b);
      // The position error obeys the linear recursion exactly (round-off only).
      const S expected = S(std::pow(1.0 - 1.5 * 0.01, double(n)));
      REQUIRE((e_p - b * expected).norm() <= S(50) * std::numeric_limits<S>::epsilon());
    }
    // After 4 s the orientation error has shrunk like exp(-k_R t) (first-order accurate in c).
    const SE3<S> E(Matrix3<S>(given.rotation() * so3_exp(Vector3<S>(-c))),
                   Vector3<S>(given.translation() - b));
    const S e_R = so3_log(Matrix3<S>(E.rotation().transpose() * G.rotation())).norm();
    REQUIRE(e_R < S(1.3) * std::exp(S(-0.8) * S(4)) * c.norm());
    REQUIRE(trim.position_offset_W().isApprox(b * S(1 - std::pow(1.0 - 0.015, 400.0)), S(1e-4)));
  }
  SECTION("anti-windup: nothing is integrated far from the goal, and the shift is bounded") {
    GoalTrim<S> trim(p);
    const SE3<S> far(G.rotation(), Vector3<S>(G.translation() - Vector3<S>(S(0.3), 0, 0)));
    for (int k = 0; k < 100; ++k) trim.update(far, G, dt);
    REQUIRE(!trim.active());
    REQUIRE(trim.position_offset_W().isZero());
    const SE3<S> turned_away(Matrix3<S>(G.rotation() * so3_exp(Vector3<S>(S(0.6), 0, 0))),
                             G.translation());
    trim.update(turned_away, G, dt);  // 0.6 rad > active_angle_rad (30 degrees)
    REQUIRE(!trim.active());
    // An offset the policy never removes: the trim stops at max_offset_m.
    const SE3<S> near(G.rotation(), Vector3<S>(G.translation() - Vector3<S>(0, S(0.19), 0)));
    for (int k = 0; k < 5000; ++k) trim.update(near, G, dt);
    REQUIRE(trim.position_offset_W().norm() == Approx(double(p.max_offset_m)).epsilon(1e-5));
    REQUIRE(trim.position_offset_W().normalized().isApprox(Vector3<S>(0, 1, 0), S(1e-5)));
  }
  SECTION("non-finite input: nothing integrated, the goal returned as given") {
    GoalTrim<S> trim(p);
    const SE3<S> E(G.rotation(), Vector3<S>(G.translation() - b));
    trim.update(E, G, dt);
    const Vector3<S> z = trim.position_offset_W();
    SE3<S> bad = E;
    bad.translation()(1) = std::numeric_limits<S>::quiet_NaN();
    const SE3<S> out = trim.update(bad, G, dt);
    REQUIRE(out.translation() == G.translation());
    REQUIRE(trim.position_offset_W() == z);
    REQUIRE(trim.update(E, G, std::numeric_limits<S>::quiet_NaN()).translation() ==
            G.translation());
    REQUIRE(trim.position_offset_W() == z);
  }
  SECTION("configuration errors") {
    GoalTrimParams<S> q = p;
    q.position_gain_per_s = S(-1);
    REQUIRE(q.validate() != nullptr);
    q = p;
    q.attitude_gain_per_s = std::numeric_limits<S>::quiet_NaN();
    REQUIRE(q.validate() != nullptr);
    q = p;
    q.max_rotation_rad = S(3.2);
    REQUIRE(q.validate() != nullptr);
    q = p;
    q.active_distance_m = std::numeric_limits<S>::infinity();
    REQUIRE(q.validate() != nullptr);
    REQUIRE(p.validate() == nullptr);
  }
}

TEMPLATE_TEST_CASE("heading frame: the turn to a heading and its inverse", "[pipeline][heading]",
                   float, double) {
  using S = TestType;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(-3.14, 3.14), v(-0.5, 0.5);
  for (int k = 0; k < 50; ++k) {
    const SE3<S> G = goal_from_position_rpy(Vector3<S>(S(v(g)), S(v(g)), S(1)),
                                            Vector3<S>(S(v(g)), S(v(g)), S(u(g))));
    const S h = S(u(g));
    bool ok = false;
    const HeadingTurn<S> t = HeadingTurn<S>::to_heading(G.rotation(), h, &ok);
    REQUIRE(ok);
    REQUIRE(std::abs(wrap_angle(heading_of(t.apply(G.rotation())) - h)) < S(10) * tol<S>());
    // A rotation about z: inverse(apply(x)) = x, z untouched, norms kept.
    const Vector3<S> x(S(v(g)), S(v(g)), S(v(g)));
    REQUIRE((t.inverse(t.apply(x)) - x).norm() < tol<S>());
    REQUIRE(t.apply(x).z() == x.z());
    REQUIRE(std::abs(t.apply(x).norm() - x.norm()) < tol<S>());
  }
  // A goal whose x axis is vertical has no heading: refused, identity returned.
  bool ok = true;
  const Matrix3<S> up = so3_exp(Vector3<S>(0, S(-kPi<double> / 2), 0));
  const HeadingTurn<S> t = HeadingTurn<S>::to_heading(up, S(1), &ok);
  REQUIRE(!ok);
  REQUIRE(t.angle_rad == S(0));
  HeadingFrameParams<S> hp;
  hp.goal_heading_rad = S(4);
  REQUIRE(hp.validate() != nullptr);
  hp.goal_heading_rad = std::numeric_limits<S>::quiet_NaN();
  REQUIRE(hp.validate() != nullptr);
  hp.goal_heading_rad = S(-3);
  REQUIRE(hp.validate() == nullptr);
}

TEMPLATE_TEST_CASE("heading frame: a flight and the same flight in a turned world fly alike",
                   "[pipeline][heading]", float, double) {
  using S = TestType;
  using Inner = DelayEstimatorController<S, 3>;
  using FC = FlightController<Inner, LinearTanhPolicy<S>>;
  auto params = FC::default_params(default_platform<S>());
  params.heading_frame.enabled = true;
  params.heading_frame.goal_heading_rad = S(2.2);
  params.goal_trim.enabled = true;            // the trim is in {W} and must turn with the world too
  params.goal_trim.active_distance_m = S(5);  // integrating at every tick of this flight
  params.goal_trim.active_angle_rad = S(3);
  LinearTanhPolicy<S> pa, pb;
  FC a(params, pa), b(params, pb);
  a.arm();
  b.arm();
  const S alpha = S(-1.9);
  const HeadingTurn<S> t = HeadingTurn<S>::by(alpha);
  // Float: the turn rounds each input to ~1e-7 relative and the policy's weights amplify it a
  // little; tol() (1.2e-4 float, 2.2e-13 double) bounds that with margin.
  const S eps = tol<S>() * S(10);
  // The vehicle does the same thing in its own frame (rotor thrusts, joint torques), and the
  // world-frame commands differ by the turn.
  const auto turn = [&](S, const FlightMeasurement<S, 3>& m, const SE3<S>& G) {
    return std::make_pair(turned(m, alpha), t.apply(G));
  };
  fly_alike(a, pa, b, pb, turn, eps, [&] {
    const auto& da = a.telemetry().action;
    const auto& db = b.telemetry().action;
    REQUIRE((t.apply(da.a_d_W_m_s2) - db.a_d_W_m_s2).norm() < eps * S(10));
    REQUIRE(std::abs(wrap_angle(da.psi_d_rad + alpha - db.psi_d_rad)) < eps * S(10));
    REQUIRE(
        (t.apply(a.goal_trim().position_offset_W()) - b.goal_trim().position_offset_W()).norm() <
        eps);
  });
}

TEMPLATE_TEST_CASE("heading frame: the observation is the world-frame one of the turned flight",
                   "[pipeline][heading]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  auto params = FC::default_params(default_platform<S>());
  params.heading_frame.enabled = true;
  params.heading_frame.goal_heading_rad = S(-0.4);
  FC fc(params);
  fc.arm();
  const auto m = measurement<S>(S(0.3));
  const SE3<S> G = goal<S>(S(0.3));
  const auto o = fc.policy_observation(m, G);
  REQUIRE(o.valid);
  // Independent replica: turn the measurement and the goal by hand, take the paper's observation.
  const S d = S(-0.4) - heading_of(G.rotation());
  const HeadingTurn<S> t = HeadingTurn<S>::by(d);
  const auto ref = fc.observe(turned(m, d), t.apply(G));
  REQUIRE(ref.valid);
  REQUIRE((o.o - ref.o).cwiseAbs().maxCoeff() < tol<S>());
  REQUIRE(std::abs(wrap_angle(fc.heading_turn().angle_rad - d)) < tol<S>());
  // The action is turned back: a_d = Rz(d)^T a_d', psi_d = psi_d' - d.
  typename FC::RawAction raw;
  raw << S(0.4), S(-0.2), S(0.1), S(0), S(0), S(0), S(0.25), S(0.1), S(-0.1), S(0);
  fc.step_with_action(m, raw);
  const auto plain = decode_action(params.action, raw);
  REQUIRE((fc.telemetry().action.a_d_W_m_s2 - t.inverse(plain.a_d_W_m_s2)).norm() < tol<S>());
  REQUIRE(std::abs(wrap_angle(fc.telemetry().action.psi_d_rad - (plain.psi_d_rad - d))) < tol<S>());
  REQUIRE(fc.telemetry().action.theta_d_rad == plain.theta_d_rad);
}

TEMPLATE_TEST_CASE("policy frame options off: policy_observation is observe, bit for bit",
                   "[pipeline]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  const auto params = FC::default_params(default_platform<S>());
  REQUIRE(!params.goal_trim.enabled);
  REQUIRE(!params.heading_frame.enabled);
  FC fc(params);
  fc.arm();
  for (int k = 0; k < 5; ++k) {
    const auto m = measurement<S>(S(k));
    const auto a = fc.policy_observation(m, goal<S>(S(k)));
    const auto b = fc.observe(m, goal<S>(S(k)));
    REQUIRE(a.valid);
    REQUIRE(a.o == b.o);
  }
}

TEMPLATE_TEST_CASE("goal trim in the controller: the policy is given the shifted goal",
                   "[pipeline][goal_trim]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, LinearTanhPolicy<S>>;
  auto params = FC::default_params(default_platform<S>());
  params.goal_trim.enabled = true;
  LinearTanhPolicy<S> pol;
  FC fc(params, pol);
  fc.arm();
  const auto m = measurement<S>(S(0));
  // A goal 5 cm from the end effector of the controller's kinematics: inside the active region.
  const PolicyState<S, 3> s = m.policy_state();
  const SE3<S> T_WE = forward_kinematics(params.platform.arm, s.T_WB, s.theta_rad).T_WE;
  const SE3<S> G(T_WE.rotation(), Vector3<S>(T_WE.translation() + Vector3<S>(S(0.05), 0, 0)));
  GoalTrim<S> replica(params.goal_trim);
  aeromanip_test::AllocationGuard guard;
  for (int k = 0; k < 30; ++k) {
    const bool due = fc.policy_due();
    fc.step(m, G);
    if (!due) continue;
    const SE3<S> shifted = replica.update(T_WE, G, S(0.01));
    REQUIRE((fc.telemetry().policy_goal.translation() - shifted.translation()).norm() < tol<S>());
    REQUIRE((pol.last - fc.observe(m, shifted).o).cwiseAbs().maxCoeff() < tol<S>());
  }
  if (aeromanip_test::allocation_counting_enabled()) REQUIRE(guard.count() == 0);
  REQUIRE(fc.goal_trim().position_offset_W().x() > S(0.004));  // 10 periods x 0.05 m x 0.01
  // reset_goal_trim() and arm() start the trim from zero.
  fc.reset_goal_trim();
  REQUIRE(fc.goal_trim().position_offset_W().isZero());
  fc.step(m, G);
  fc.step(m, G);
  fc.step(m, G);
  REQUIRE(fc.goal_trim().position_offset_W().x() > S(0));
  fc.arm();
  REQUIRE(fc.goal_trim().position_offset_W().isZero());
  // A bad goal setting is caught at configuration time.
  auto bad = params;
  bad.goal_trim.position_gain_per_s = S(-1);
  REQUIRE(bad.validate() != nullptr);
  bad = params;
  bad.heading_frame.goal_heading_rad = S(7);
  REQUIRE(bad.validate() != nullptr);
}

TEMPLATE_TEST_CASE("calibrated arm: the observation's end effector follows the given model",
                   "[pipeline]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  const auto params = FC::default_params(default_platform<S>());
  FC fc(params);
  fc.arm();
  const auto m = measurement<S>(S(0.1));
  const SE3<S> G = goal<S>(S(0.1));
  const ArmModel<S, 3> longer = params.platform.arm.scaled(S(1.15));
  REQUIRE(fc.set_kinematic_arm(longer));
  fc.arm();  // kept across arming
  const auto o = fc.observe(m, G);
  const PolicyState<S, 3> s = m.policy_state();
  const auto ref = build_observation(s, forward_kinematics(longer, s.T_WB, s.theta_rad).T_WE, G);
  REQUIRE(o.o == ref.o);
  const auto nominal = build_observation(params.platform.arm, s, G);
  REQUIRE((o.o - nominal.o).cwiseAbs().maxCoeff() > S(1e-3));  // the gripper block moved
  // An invalid model is refused and changes nothing.
  ArmModel<S, 3> broken = longer;
  broken.joints[0].axis = Vector3<S>(S(2), 0, 0);
  REQUIRE(!fc.set_kinematic_arm(broken));
  REQUIRE(fc.observe(m, G).o == ref.o);
}

TEMPLATE_TEST_CASE("goal motion: a goal at constant velocity is a goal at rest in its frame",
                   "[pipeline][goal_motion]", float, double) {
  using S = TestType;
  using Inner = DelayEstimatorController<S, 3>;
  using FC = FlightController<Inner, LinearTanhPolicy<S>>;
  // Both controllers in the heading frame (the velocity is turned after it is made relative);
  // only `b` moves with its goal.
  auto rest = FC::default_params(default_platform<S>());
  rest.heading_frame.enabled = true;
  rest.heading_frame.goal_heading_rad = S(0.8);
  auto moving = rest;
  moving.goal_motion.relative_velocity = true;
  LinearTanhPolicy<S> pa, pb;
  FC a(rest, pa), b(moving, pb);
  a.arm();
  b.arm();
  // The same flight carried along at velocity u: every position shifted by u t, the base
  // velocity by u, the goal moving with them.
  const Vector3<S> u(S(0.7), S(-0.4), S(0.2));
  REQUIRE(b.set_goal_motion(u, Vector3<S>::Zero()));
  REQUIRE(a.set_goal_motion(u, Vector3<S>(S(3), S(1), S(0))));  // ignored: a's option is off
  const auto shift = [&](S time, const FlightMeasurement<S, 3>& m, const SE3<S>& G) {
    FlightMeasurement<S, 3> mm = m;
    mm.p_WB += u * time;
    mm.v_WB += u;
    return std::make_pair(mm, SE3<S>(G.rotation(), Vector3<S>(G.translation() + u * time)));
  };
  // Float: positions up to ~1.6 m carry 1e-7 relative rounding into the differences; tol()
  // (1.2e-4 float, 2.2e-13 double) bounds that and the policy's amplification with margin.
  const S eps = tol<S>() * S(10);
  aeromanip_test::AllocationGuard guard;
  fly_alike(a, pa, b, pb, shift, eps,
            [&] { REQUIRE(b.telemetry().acceleration_feedforward_W.isZero()); });  // gain 0
  if (aeromanip_test::allocation_counting_enabled()) REQUIRE(guard.count() == 0);
  // The velocity block is (v_WB - u) turned into the heading frame, / 10.
  const auto m = measurement<S>(S(0.2));
  const auto o = b.policy_observation(m, goal<S>(S(0.2)));
  REQUIRE(o.valid);
  using L = ObservationLayout<3>;
  const Vector3<S> expect = b.heading_turn().apply(Vector3<S>(m.v_WB - u)) / S(10);
  REQUIRE((o.o.template segment<3>(L::kBaseVelocity) - expect).norm() < tol<S>());
}

TEMPLATE_TEST_CASE("goal motion: the goal's acceleration is added before Mellinger",
                   "[pipeline][goal_motion]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  auto params = FC::default_params(default_platform<S>());
  params.heading_frame.enabled = true;  // the policy's acceleration is turned back first
  params.heading_frame.goal_heading_rad = S(-1.1);
  params.goal_motion.acceleration_gain = S(0.7);
  FC fc(params);
  fc.arm();
  const Vector3<S> a_G(S(1.2), S(-2.0), S(0.5));
  REQUIRE(fc.set_goal_motion(Vector3<S>(S(0.3), 0, 0), a_G));
  const auto m = measurement<S>(S(0.4));
  const SE3<S> G = goal<S>(S(0.4));
  typename FC::RawAction raw;
  raw << S(0.4), S(-0.2), S(0.1), S(0.1), S(0), S(-0.1), S(0.25), S(0.1), S(-0.1), S(0);
  REQUIRE(fc.policy_observation(m, G).valid);
  fc.step_with_action(m, raw);
  const auto& tel = fc.telemetry();
  // The action stays the policy's (turned back to {W}); what Mellinger decomposed is it plus
  // k a_G, computed here independently.
  const HeadingTurn<S> t = fc.heading_turn();
  const Vector3<S> a_policy = t.inverse(decode_action(params.action, raw).a_d_W_m_s2);
  REQUIRE((tel.action.a_d_W_m_s2 - a_policy).norm() < tol<S>());
  REQUIRE((tel.acceleration_feedforward_W - S(0.7) * a_G).norm() < tol<S>());
  const auto ref = mellinger_decompose(Vector3<S>(a_policy + S(0.7) * a_G), tel.action.psi_d_rad,
                                       params.mellinger);
  REQUIRE((tel.thrust.R_WB_d - ref.R_WB_d).cwiseAbs().maxCoeff() < tol<S>());
  REQUIRE(std::abs(tel.thrust.thrust_N - ref.thrust_N) < tol<S>() * ref.thrust_N);
  // The observation's velocity is the paper's: relative_velocity is off.
  using L = ObservationLayout<3>;
  const auto o = fc.policy_observation(m, G);
  REQUIRE((o.o.template segment<3>(L::kBaseVelocity) - t.apply(m.v_WB) / S(10)).norm() < tol<S>());
}

TEMPLATE_TEST_CASE("goal motion: off changes nothing, and bad input is refused", "[pipeline]",
                   float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, LinearTanhPolicy<S>>;
  const auto params = FC::default_params(default_platform<S>());
  REQUIRE(!params.goal_motion.enabled());
  LinearTanhPolicy<S> pa, pb;
  FC a(params, pa), b(params, pb);
  a.arm();
  b.arm();
  REQUIRE(a.set_goal_motion(Vector3<S>(S(1), S(2), S(3)), Vector3<S>(S(-4), S(5), S(6))));
  for (int k = 0; k < 30; ++k) {
    const auto m = measurement<S>(S(k) / S(300));
    const SE3<S> G = goal<S>(S(k) / S(300));
    const auto& oa = a.step(m, G);
    const auto& ob = b.step(m, G);
    REQUIRE(oa.rotor_thrust_N == ob.rotor_thrust_N);
    REQUIRE(oa.joint_torque_Nm == ob.joint_torque_Nm);
    REQUIRE(pa.last == pb.last);
  }
  // Non-finite motion: refused, and the goal is then at rest (the paper's observation).
  const S nan = std::numeric_limits<S>::quiet_NaN();
  REQUIRE(!a.set_goal_motion(Vector3<S>(nan, 0, 0), Vector3<S>::Zero()));
  REQUIRE(a.goal_motion().v_WG.isZero());
  REQUIRE(a.goal_motion().a_WG.isZero());
  REQUIRE(!a.set_goal_motion(Vector3<S>::Zero(), Vector3<S>(0, S(INFINITY), 0)));
  REQUIRE(a.goal_motion().is_finite());
  // A bad gain is caught at configuration time.
  for (const S g : {S(-0.1), S(2.5), nan}) {
    auto bad = params;
    bad.goal_motion.acceleration_gain = g;
    REQUIRE(bad.validate() != nullptr);
  }
  auto ok = params;
  ok.goal_motion.relative_velocity = true;
  ok.goal_motion.acceleration_gain = S(1);
  REQUIRE(ok.validate() == nullptr);
}

TEMPLATE_TEST_CASE("apparent gravity: the tilt takes the specific force to the vertical",
                   "[pipeline][goal_motion]", float, double) {
  using S = TestType;
  const Vector3<S> ez = Vector3<S>::UnitZ();
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  for (int i = 0; i < 200; ++i) {
    const Vector3<S> a(S(u(g)), S(u(g)), S(0.5 * u(g)));  // a_z >= -3 > -g
    const GravityTilt<S> t = GravityTilt<S>::from_acceleration(a);
    const Vector3<S> f = a + kGravity<S> * ez;
    INFO("a " << a.transpose());
    // A rotation (orthonormal, det +1) taking the specific force's direction to e_z ...
    REQUIRE((t.R * t.R.transpose() - Matrix3<S>::Identity()).cwiseAbs().maxCoeff() < tol<S>());
    REQUIRE(std::abs(t.R.determinant() - S(1)) < tol<S>());
    REQUIRE((t.apply(f.normalized()) - ez).norm() < tol<S>());
    // ... the smallest one: Eigen's two-vector quaternion as the independent reference.
    const Matrix3<S> ref =
        Eigen::Quaternion<S>::FromTwoVectors(f.normalized(), ez).toRotationMatrix();
    REQUIRE((t.R - ref).cwiseAbs().maxCoeff() < tol<S>());
    // apply / inverse on vectors and poses
    const Vector3<S> v(S(0.3), S(-1.2), S(0.7));
    REQUIRE((t.inverse(t.apply(v)) - v).norm() < tol<S>());
    const SE3<S> T(Matrix3<S>(Eigen::AngleAxis<S>(S(0.9), Vector3<S>(1, 2, 3).normalized())),
                   Vector3<S>(S(0.4), S(0.1), S(1.5)));
    const SE3<S> Tt = t.apply(T);
    REQUIRE((Tt.rotation() - t.R * T.rotation()).cwiseAbs().maxCoeff() < tol<S>());
    REQUIRE((Tt.translation() - t.R * T.translation()).norm() < tol<S>());
  }
  // The identity at rest, for non-finite input and where the specific force does not point up.
  const S nan = std::numeric_limits<S>::quiet_NaN();
  for (const Vector3<S>& a : {Vector3<S>::Zero().eval(), Vector3<S>(nan, 0, 0),
                              Vector3<S>(S(1), S(0), -kGravity<S>), Vector3<S>(0, 0, S(-20))})
    REQUIRE(GravityTilt<S>::from_acceleration(a).R == Matrix3<S>::Identity());
}

TEMPLATE_TEST_CASE(
    "apparent gravity: the policy sees the flight turned upright, its action is turned back",
    "[pipeline][goal_motion]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  auto params = FC::default_params(default_platform<S>());
  params.heading_frame.enabled = true;  // composed: tilted first, then turned to the heading
  params.heading_frame.goal_heading_rad = S(0.6);
  params.goal_motion.relative_velocity = true;
  params.goal_motion.acceleration_gain = S(0.8);
  params.goal_motion.apparent_gravity = true;
  FC fc(params);
  fc.arm();
  const Vector3<S> v_G(S(0.5), S(-0.3), S(0)), a_G(S(3.0), S(-4.0), S(0.6));
  REQUIRE(fc.set_goal_motion(v_G, a_G));
  const auto m = measurement<S>(S(0.3));
  const SE3<S> G = goal<S>(S(0.3));
  const auto o = fc.policy_observation(m, G);
  REQUIRE(o.valid);
  // Independent replica: R_t from Eigen's two-vector rotation of k a_G + g e_z onto e_z, the
  // measurement (velocity made relative) and the goal turned by it by hand, then the heading
  // frame alone (a controller without the goal-motion options).
  const Vector3<S> f = S(0.8) * a_G + kGravity<S> * Vector3<S>::UnitZ();
  const Matrix3<S> Rt =
      Eigen::Quaternion<S>::FromTwoVectors(f.normalized(), Vector3<S>::UnitZ()).toRotationMatrix();
  FlightMeasurement<S, 3> mt = m;
  mt.p_WB = Rt * m.p_WB;
  mt.v_WB = Rt * (m.v_WB - v_G);
  mt.q_WB = Quaternion<S>(Matrix3<S>(Rt * m.q_WB.toRotationMatrix()));
  const SE3<S> Gt(Matrix3<S>(Rt * G.rotation()), Vector3<S>(Rt * G.translation()));
  auto heading_only = params;
  heading_only.goal_motion = GoalMotionParams<S>{};
  FC ref(heading_only);
  ref.arm();
  const auto o_ref = ref.policy_observation(mt, Gt);
  REQUIRE(o_ref.valid);
  REQUIRE((o.o - o_ref.o).cwiseAbs().maxCoeff() < tol<S>() * S(10));
  // The action: heading turn back first, then R_t^T; the yaw is the heading of R_t^T h'; k a_G
  // is added before Mellinger as without the tilt.
  typename FC::RawAction raw;
  raw << S(0.4), S(-0.2), S(0.1), S(0), S(0), S(0), S(0.25), S(0.1), S(-0.1), S(0);
  fc.step_with_action(m, raw);
  const auto plain = decode_action(params.action, raw);
  const HeadingTurn<S> turn = ref.heading_turn();
  const Vector3<S> a_world = Rt.transpose() * turn.inverse(plain.a_d_W_m_s2);
  const S psi1 = plain.psi_d_rad - turn.angle_rad;
  const Vector3<S> h = Rt.transpose() * Vector3<S>(std::cos(psi1), std::sin(psi1), S(0));
  const auto& tel = fc.telemetry();
  REQUIRE((tel.action.a_d_W_m_s2 - a_world).norm() < tol<S>() * S(10));
  REQUIRE(std::abs(wrap_angle(tel.action.psi_d_rad - std::atan2(h.y(), h.x()))) < tol<S>());
  REQUIRE((tel.acceleration_feedforward_W - S(0.8) * a_G).norm() < tol<S>());
  REQUIRE(tel.action.theta_d_rad == plain.theta_d_rad);

  // Following the goal exactly looks like hovering: a vehicle moving with the goal, tilted along
  // the frame's specific force (yaw 0, heading frame off), is observed level and at rest.
  auto no_heading = params;
  no_heading.heading_frame.enabled = false;
  FC fl(no_heading);
  fl.arm();
  REQUIRE(fl.set_goal_motion(v_G, a_G));
  FlightMeasurement<S, 3> follow = m;
  follow.q_WB = Quaternion<S>(Matrix3<S>(Rt.transpose()));
  follow.v_WB = v_G;
  const auto of = fl.policy_observation(follow, G);
  REQUIRE(of.valid);
  using L = ObservationLayout<3>;
  const Eigen::Matrix<S, 6, 1> level = rotation_to_6d(Matrix3<S>::Identity().eval());
  REQUIRE((of.o.template segment<6>(L::kBaseRotation6d) - level).cwiseAbs().maxCoeff() < tol<S>());
  REQUIRE(of.o.template segment<3>(L::kBaseVelocity).norm() < tol<S>());
}

TEMPLATE_TEST_CASE("apparent gravity: no change while the frame does not accelerate",
                   "[pipeline][goal_motion]", float, double) {
  using S = TestType;
  using FC = FlightController<DelayEstimatorController<S, 3>, LinearTanhPolicy<S>>;
  auto params = FC::default_params(default_platform<S>());
  params.goal_motion.relative_velocity = true;
  params.goal_motion.acceleration_gain = S(1);
  auto tilted = params;
  tilted.goal_motion.apparent_gravity = true;
  REQUIRE(tilted.validate() == nullptr);
  LinearTanhPolicy<S> pa, pb;
  FC a(params, pa), b(tilted, pb);
  a.arm();
  b.arm();
  const Vector3<S> v_G(S(0.4), S(0.1), S(0));
  REQUIRE(a.set_goal_motion(v_G, Vector3<S>::Zero()));
  REQUIRE(b.set_goal_motion(v_G, Vector3<S>::Zero()));
  for (int k = 0; k < 30; ++k) {
    const auto m = measurement<S>(S(k) / S(300));
    const SE3<S> G = goal<S>(S(k) / S(300));
    const auto& oa = a.step(m, G);
    const auto& ob = b.step(m, G);
    REQUIRE(pa.last == pb.last);  // R_t = I exactly: the same observation, bit for bit
    // the yaw goes through atan2(sin, cos): equal to rounding
    REQUIRE((oa.rotor_thrust_N - ob.rotor_thrust_N).cwiseAbs().maxCoeff() < tol<S>() * S(10));
    REQUIRE((oa.joint_torque_Nm - ob.joint_torque_Nm).cwiseAbs().maxCoeff() < tol<S>() * S(10));
  }
}
