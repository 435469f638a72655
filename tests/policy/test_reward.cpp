// Rewards (policy/reward.hpp): the paper's Table coefficients, two-scale reward and penalty,
// every term, r_prog, r_general, r_near and r_total against values computed by hand from the
// paper's formulas (arithmetic in the comments, numbers from a calculator), the first-step and
// history rules, yaw wrap, non-finite input, termination, goal sampling, no allocation.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/policy/reward.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;

namespace {

// Relative tolerance for terms built from a few exp() and sums: float exp is within ~2 ulp and
// the aggregation of ~20 terms of size <= 700 loses a few more: 2e-5 relative in float,
// 1e-12 in double.
template <typename S>
double rtol() {
  return std::is_same<S, float>::value ? 2e-5 : 1e-12;
}

template <typename S>
DecodedAction<S, 3> physical_action(const ActionParams<S, 3>& p, std::initializer_list<double> v) {
  Eigen::Matrix<S, 10, 1> x;
  int i = 0;
  for (double e : v) x(i++) = static_cast<S>(e);
  REQUIRE(i == 10);
  const DecodedAction<S, 3> a = decode_action(p, encode_action(p, x));
  REQUIRE(a.valid);
  return a;
}

template <typename S>
Matrix3<S> rot_x(double angle) {
  return rotation_about_axis(Vector3<S>::UnitX(), static_cast<S>(angle));
}

template <typename S>
Matrix3<S> rot_z(double angle) {
  return rotation_about_axis(Vector3<S>::UnitZ(), static_cast<S>(angle));
}

// The worked example of the test "every term by hand".
template <typename S>
struct WorkedExample {
  ActionParams<S, 3> ap = default_action_params(default_arm<S>());
  RewardInput<S, 3> in;
  RewardHistory<S, 3> h;
  WorkedExample() {
    in.state.T_WB = SE3<S>(rot_x<S>(kPi<double> / 3), Vector3<S>(S(0), S(0), S(1)));
    in.state.v_WB = Vector3<S>(S(0.2), S(0), S(0));
    in.state.omega_B = Vector3<S>(S(0), S(0.3), S(0));
    in.state.theta_dot_rad_s = Vector3<S>(S(0.1), S(0.2), S(0));
    in.T_WE = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(1), S(2), S(0.5)));
    in.v_WE = Vector3<S>(S(0), S(0.5), S(0));
    in.T_WG = SE3<S>(rot_z<S>(0.2), Vector3<S>(S(1.3), S(2), S(0.9)));
    in.action = physical_action<S>(ap, {1, 0, 0, 0.2, 0, 0, 0.3, 0.1, 0.2, 0.3});
    h.previous_action = physical_action<S>(ap, {0.5, 0, 0, 0, 0, 0, 0.2, 0.1, 0.2, 0.1});
    h.previous_distance_m = S(0.6);
    h.has_previous = true;
  }
};

}  // namespace

TEMPLATE_TEST_CASE("reward: defaults are the paper's Table and equations", "[policy][reward]",
                   float, double) {
  using S = TestType;
  const RewardParams<S> p;
  REQUIRE(p.valid());
  const auto two = [](const TwoScaleCoefficients<S>& c, double r1, double r2, double r3,
                      double r4) {
    CHECK(c.r1 == S(r1));
    CHECK(c.r2 == S(r2));
    CHECK(c.r3 == S(r3));
    CHECK(c.r4 == S(r4));
  };
  const auto pen = [](const PenaltyCoefficients<S>& c, double p1, double p2) {
    CHECK(c.p1 == S(p1));
    CHECK(c.p2 == S(p2));
  };
  two(p.pos, 10, 10, 2, 2);
  two(p.ori, 20, 5, 4, 1);
  two(p.linvel, 1, 5, 0, 0);
  two(p.angvel, 1.5, 2, 0, 0);
  two(p.jvel, 2, 5, 0, 0);
  two(p.eevel, 0.5, 5, 0.5, 2);
  two(p.up, 2.5, 5, 2.5, 2);
  pen(p.accel, 4, 1);
  pen(p.body_rate, 4, 5);
  pen(p.yaw, 2, 5);
  pen(p.delta_accel, 4, 5);
  pen(p.delta_body_rate, 4, 12);
  pen(p.delta_yaw, 4, 12);
  pen(p.delta_joint, 4, 12);
  CHECK(p.progress_gain_toward == S(50));
  CHECK(p.progress_gain_away == S(100));
  CHECK(p.k_pos == S(50));
  CHECK(p.k_ori == S(3));
  CHECK(p.k_pen == S(2.5));
  CHECK(p.total_divisor == S(100));
  CHECK(p.max_episode_steps == 500);
  CHECK(p.max_ee_goal_distance_m == S(5.5));
  CHECK_FALSE(p.penalize_normalized_action);
  RewardParams<S> bad = p;
  bad.pos.r2 = S(-1);
  CHECK_FALSE(bad.valid());
  bad = p;
  bad.k_pen = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(bad.valid());
  bad = p;
  bad.total_divisor = S(0);
  CHECK_FALSE(bad.valid());
}

TEMPLATE_TEST_CASE("reward: two-scale reward and penalty shapes", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const RewardParams<S> p;
  // r_pos at |x|^2 = 0.5: 10 e^-5 + 2 e^-1 = 0.0673795 + 0.7357589 = 0.8031384
  CHECK(static_cast<double>(two_scale_reward(S(0.5), p.pos)) ==
        Approx(0.8031383523337393).epsilon(rtol<S>()));
  // at 0: r1 + r3 = 12
  CHECK(two_scale_reward(S(0), p.pos) == S(12));
  // p_da at x^2 = 0.25: 4 (e^-1.25 - 1) = 4 (0.2865048 - 1) = -2.8539808
  CHECK(static_cast<double>(penalty(S(0.25), p.delta_accel)) ==
        Approx(-2.8539808125592394).epsilon(rtol<S>()));
  // A penalty is 0 at 0, always <= 0 and tends to -p1.
  CHECK(penalty(S(0), p.accel) == S(0));
  CHECK(penalty(S(1e6), p.accel) == S(-4));
  for (int k = 0; k <= 100; ++k) CHECK(penalty(S(k) * S(0.1), p.yaw) <= S(0));
}

TEMPLATE_TEST_CASE("reward: perfect pose at rest, first step", "[policy][reward]", float, double) {
  using S = TestType;
  const RewardParams<S> p;
  const ActionParams<S, 3> ap = default_action_params(default_arm<S>());
  RewardInput<S, 3> in;
  in.state.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(0), S(0), S(1)));
  in.T_WE = SE3<S>(rot_z<S>(0.7), Vector3<S>(S(0.3), S(0), S(0.6)));
  in.T_WG = in.T_WE;
  in.action = physical_action<S>(ap, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  const RewardTerms<S> t = compute_reward(p, in, RewardHistory<S, 3>());
  REQUIRE(t.valid);
  // Every reward at x = 0 is r1 + r3; every penalty 0; no history -> r_prog = 0.
  // pos 12, ori 24, linvel 1, angvel 1.5, jvel 2, eevel 1, up 5.
  // general = 50*12 + 3*24 + 2.5*0 + 5 + 1 + 1.5 + 1 + 2 = 682.5
  // near = 24 + 1 + 1.5 + 1 + 2 + 0 = 29.5
  // total = 0 + (12 * 29.5 + 682.5) / 100 = (354 + 682.5) / 100 = 10.365
  CHECK(t.pos == S(12));
  CHECK(t.ori == Approx(S(24)));
  CHECK(t.linvel == S(1));
  CHECK(t.angvel == S(1.5));
  CHECK(t.jvel == S(2));
  CHECK(t.eevel == S(1));
  CHECK(t.up == S(5));
  CHECK(t.penalties == S(0));
  CHECK(t.prog == S(0));
  CHECK(static_cast<double>(t.general) == Approx(682.5).epsilon(rtol<S>()));
  CHECK(static_cast<double>(t.near) == Approx(29.5).epsilon(rtol<S>()));
  CHECK(static_cast<double>(t.total) == Approx(10.365).epsilon(rtol<S>()));
}

TEMPLATE_TEST_CASE("reward: every term of a worked example by hand", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const RewardParams<S> p;
  const WorkedExample<S> ex;
  const RewardTerms<S> t = compute_reward(p, ex.in, ex.h);
  REQUIRE(t.valid);
  const double r = rtol<S>();
  // e = p_g - p_e = (0.3, 0, 0.4): |e| = 0.5, |e|^2 = 0.25
  CHECK(static_cast<double>(t.distance_m) == Approx(0.5).epsilon(r));
  // r_pos = 10 e^(-10*0.25) + 2 e^(-2*0.25) = 0.8208500 + 1.2130613 = 2.0339113
  CHECK(static_cast<double>(t.pos) == Approx(2.0339113056642546).epsilon(r));
  // R_WE = I, R_WG = Rz(0.2): angle 0.2, x^2 = 0.04
  // r_ori = 20 e^(-5*0.04) + 4 e^(-0.04) = 16.3746150 + 3.8431578 = 20.2177728
  CHECK(static_cast<double>(t.angle_rad) ==
        Approx(0.2).epsilon(std::is_same<S, float>::value ? 1e-5 : 1e-12));
  CHECK(static_cast<double>(t.ori) == Approx(20.217772818168932).epsilon(r));
  // r_linvel: |v_WB|^2 = 0.04 -> e^(-0.2) = 0.8187308
  CHECK(static_cast<double>(t.linvel) == Approx(0.8187307530779818).epsilon(r));
  // r_angvel: |omega_B|^2 = 0.09 -> 1.5 e^(-0.18) = 1.2529053
  CHECK(static_cast<double>(t.angvel) == Approx(1.252905317116908).epsilon(r));
  // r_jvel: |theta_dot|^2 = 0.01 + 0.04 = 0.05 -> 2 e^(-0.25) = 1.5576016
  CHECK(static_cast<double>(t.jvel) == Approx(1.5576015661428098).epsilon(r));
  // r_eevel: |v_WE|^2 = 0.25 -> 0.5 e^(-1.25) + 0.5 e^(-0.5) = 0.1432524 + 0.3032653 = 0.4465177
  CHECK(static_cast<double>(t.eevel) == Approx(0.4465177282864118).epsilon(r));
  // r_up: R_WB = Rx(60 deg), e3^T R e3 = cos 60 = 0.5, x = 0.5, x^2 = 0.25
  //   2.5 e^(-1.25) + 2.5 e^(-0.5) = 0.7162620 + 1.5163266 = 2.2325886
  CHECK(static_cast<double>(t.up) == Approx(2.232588641432059).epsilon(r));
  // p_|a|: |a_d|^2 = 1 -> 4 (e^-1 - 1) = -2.5284822
  CHECK(static_cast<double>(t.pen_accel) == Approx(-2.5284822353142307).epsilon(r));
  // p_|w|: |omega_d|^2 = 0.04 -> 4 (e^-0.2 - 1) = -0.7250770
  CHECK(static_cast<double>(t.pen_body_rate) == Approx(-0.7250769876880727).epsilon(r));
  // p_|psi|: psi_d^2 = 0.09 -> 2 (e^-0.45 - 1) = -0.7247437
  CHECK(static_cast<double>(t.pen_yaw) == Approx(-0.7247436967564533).epsilon(r));
  // p_da: |(1,0,0) - (0.5,0,0)|^2 = 0.25 -> 4 (e^-1.25 - 1) = -2.8539808
  CHECK(static_cast<double>(t.pen_delta_accel) == Approx(-2.8539808125592394).epsilon(r));
  // p_dw: |(0.2,0,0) - 0|^2 = 0.04 -> 4 (e^-0.48 - 1) = -1.5248664
  CHECK(static_cast<double>(t.pen_delta_body_rate) == Approx(-1.5248664327754367).epsilon(r));
  // p_dpsi: (0.3 - 0.2)^2 = 0.01 -> 4 (e^-0.12 - 1) = -0.4523183
  // (float: 0.3f - 0.2f carries the encode/decode round-off of ~1e-7 on a 0.1 difference,
  //  1e-6 relative, x^2 -> 2e-6, a 4e-7 relative change of the term: still inside rtol)
  CHECK(static_cast<double>(t.pen_delta_yaw) == Approx(-0.4523182531313701).epsilon(r * 5));
  // p_dth: |(0.1,0.2,0.3) - (0.1,0.2,0.1)|^2 = 0.04 -> 4 (e^-0.48 - 1) = -1.5248664
  CHECK(static_cast<double>(t.pen_delta_joint) == Approx(-1.5248664327754367).epsilon(r * 5));
  // sum of penalties = -10.3343349
  CHECK(static_cast<double>(t.penalties) == Approx(-10.33433485100024).epsilon(r * 5));
  // dE = 0.6 - 0.5 = 0.1 > 0: r_prog = 50 * 0.1 = 5
  CHECK(static_cast<double>(t.progress_m) == Approx(0.1).epsilon(r * 10));
  CHECK(static_cast<double>(t.prog) == Approx(5.0).epsilon(r * 10));
  // general = 50*2.0339113 + 3*20.2177728 + 2.5*(-10.3343349) + 2.2325886
  //           + (0.8187308 + 1.2529053 + 0.4465177 + 1.5576016) = 142.8213906
  CHECK(static_cast<double>(t.general) == Approx(142.82139061627507).epsilon(r * 5));
  // near = 20.2177728 + 4.0757554 - 10.3343349 = 13.9591933
  CHECK(static_cast<double>(t.near) == Approx(13.959193331792804).epsilon(r * 5));
  // total = 5 + (2.0339113 * 13.9591933 + 142.8213906) / 100 = 5 + 1.7121315 = 6.7121315
  CHECK(static_cast<double>(t.total) == Approx(6.712131517517616).epsilon(r * 5));

  SECTION("moving away: dE = 0.4 - 0.5 = -0.1 -> r_prog = 100 * -0.1 = -10") {
    RewardHistory<S, 3> h = ex.h;
    h.previous_distance_m = S(0.4);
    const RewardTerms<S> a = compute_reward(p, ex.in, h);
    CHECK(static_cast<double>(a.prog) == Approx(-10.0).epsilon(r * 10));
    // total = -10 + 1.7121315 = -8.2878685
    CHECK(static_cast<double>(a.total) == Approx(-8.287868482482384).epsilon(r * 10));
  }
  SECTION("no progress: dE = 0 -> r_prog = 0") {
    RewardHistory<S, 3> h = ex.h;
    h.previous_distance_m = t.distance_m;
    CHECK(compute_reward(p, ex.in, h).prog == S(0));
  }
  SECTION("coefficients come from the params struct") {
    RewardParams<S> q = p;
    q.k_pos = S(0);
    q.k_ori = S(0);
    q.k_pen = S(0);
    // general = up + velocity terms = 2.2325886 + 4.0757554 = 6.3083440
    CHECK(static_cast<double>(compute_reward(q, ex.in, ex.h).general) ==
          Approx(2.232588641432059 + 4.0757553646241135).epsilon(r * 5));
  }
}

TEMPLATE_TEST_CASE("reward: first step takes previous = current", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const RewardParams<S> p;
  const WorkedExample<S> ex;
  RewardHistory<S, 3> none;  // has_previous = false; its stale fields must be ignored
  none.previous_distance_m = S(100);
  none.previous_action = ex.h.previous_action;
  const RewardTerms<S> t = compute_reward(p, ex.in, none);
  REQUIRE(t.valid);
  CHECK(t.pen_delta_accel == S(0));
  CHECK(t.pen_delta_body_rate == S(0));
  CHECK(t.pen_delta_yaw == S(0));
  CHECK(t.pen_delta_joint == S(0));
  CHECK(t.progress_m == S(0));
  CHECK(t.prog == S(0));
  // Magnitude penalties still apply: -2.5284822 - 0.7250770 - 0.7247437 = -3.9783029
  CHECK(
      static_cast<double>(t.penalties) ==
      Approx(-2.5284822353142307 - 0.7250769876880727 - 0.7247436967564533).epsilon(rtol<S>() * 5));
}

TEMPLATE_TEST_CASE("reward: yaw difference wraps, and the normalised-action mode",
                   "[policy][reward]", float, double) {
  using S = TestType;
  RewardParams<S> p;
  WorkedExample<S> ex;
  SECTION("psi_d from 3.1 to -3.1 is a change of 2 pi - 6.2 = 0.0831853, not -6.2") {
    ex.in.action = physical_action<S>(ex.ap, {1, 0, 0, 0.2, 0, 0, -3.1, 0.1, 0.2, 0.3});
    ex.h.previous_action = physical_action<S>(ex.ap, {1, 0, 0, 0.2, 0, 0, 3.1, 0.1, 0.2, 0.3});
    const RewardTerms<S> t = compute_reward(p, ex.in, ex.h);
    // x^2 = 0.0069198: 4 (e^(-12 * 0.0069198) - 1) = -0.3187336 (unwrapped: about -4)
    CHECK(static_cast<double>(t.pen_delta_yaw) ==
          Approx(-0.31873362305643305).epsilon(std::is_same<S, float>::value ? 1e-4 : 1e-10));
  }
  SECTION("normalised mode: penalties see the clipped network output") {
    p.penalize_normalized_action = true;
    const RewardTerms<S> t = compute_reward(p, ex.in, ex.h);
    REQUIRE(t.valid);
    // a_d = (1, 0, 0) m/s^2 is n = (0.25, 0, 0): x^2 = 0.0625 -> 4 (e^-0.0625 - 1) = -0.2423477
    CHECK(static_cast<double>(t.pen_accel) == Approx(-0.24234774874609677).epsilon(rtol<S>() * 10));
    // psi_d = 0.3 rad is n = 0.3/pi: x^2 = 0.0091189 -> 2 (e^(-5 x^2) - 1)
    const double n = 0.3 / 3.141592653589793;
    CHECK(static_cast<double>(t.pen_yaw) ==
          Approx(2 * (std::exp(-5 * n * n) - 1)).epsilon(rtol<S>() * 10));
  }
}

TEMPLATE_TEST_CASE("reward: make_reward_input uses the kinematics", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> ap = default_action_params(arm);
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(0), S(0), S(1)));
  s.theta_dot_rad_s = Vector3<S>(S(0), S(1), S(0));  // elbow pitch rate 1 rad/s
  const SE3<S> T_WG(Matrix3<S>::Identity(), Vector3<S>(S(0.36), S(0), S(0.92)));
  const RewardInput<S, 3> in =
      make_reward_input(arm, s, T_WG, physical_action<S>(ap, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
  // At q = 0 the gripper is at (0.36, 0, 0.92) = the goal: distance 0, r_pos = 12.
  // The elbow (at x = 0.13 from the mount) turning at +1 rad/s about +y moves the gripper, 0.23 m
  // further along +x, at omega x r = (0, 1, 0) x (0.23, 0, 0) = (0, 0, -0.23) m/s.
  CHECK(std::abs(static_cast<double>(in.v_WE(2)) + 0.23) <= 1e-6);
  const RewardTerms<S> t = compute_reward(RewardParams<S>(), in, RewardHistory<S, 3>());
  REQUIRE(t.valid);
  CHECK(static_cast<double>(t.distance_m) <= 1e-6);
  // r_eevel = 0.5 e^(-5 * 0.0529) + 0.5 e^(-2 * 0.0529) = 0.3837588 + 0.4497947
  CHECK(static_cast<double>(t.eevel) ==
        Approx(0.5 * std::exp(-5 * 0.0529) + 0.5 * std::exp(-2 * 0.0529)).epsilon(1e-5));
  // A non-finite state makes the input invalid.
  s.theta_rad(0) = std::numeric_limits<S>::quiet_NaN();
  const RewardInput<S, 3> bad = make_reward_input(arm, s, T_WG, in.action);
  CHECK_FALSE(compute_reward(RewardParams<S>(), bad, RewardHistory<S, 3>()).valid);
}

TEMPLATE_TEST_CASE("reward: non-finite input gives zeros and valid = false", "[policy][reward]",
                   float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const RewardParams<S> p;
  const WorkedExample<S> ex;
  REQUIRE(compute_reward(p, ex.in, ex.h).valid);
  const auto check_bad = [&](const RewardInput<S, 3>& in, const RewardHistory<S, 3>& h) {
    const RewardTerms<S> t = compute_reward(p, in, h);
    CHECK_FALSE(t.valid);
    CHECK(t.total == S(0));
    CHECK(t.pos == S(0));
    CHECK(t.prog == S(0));
  };
  RewardInput<S, 3> in = ex.in;
  in.v_WE(1) = nan;
  check_bad(in, ex.h);
  in = ex.in;
  in.state.omega_B(0) = nan;
  check_bad(in, ex.h);
  in = ex.in;
  in.T_WG.translation()(2) = nan;
  check_bad(in, ex.h);
  in = ex.in;
  in.T_WE.rotation()(0, 0) = nan;
  check_bad(in, ex.h);
  in = ex.in;
  in.action.physical(3) = nan;
  check_bad(in, ex.h);
  RewardHistory<S, 3> h = ex.h;
  h.previous_distance_m = nan;
  check_bad(ex.in, h);
  // The same stale NaN is ignored on a first step.
  h.has_previous = false;
  CHECK(compute_reward(p, ex.in, h).valid);
}

TEMPLATE_TEST_CASE("reward: the tracker carries the history and resets", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const WorkedExample<S> ex;
  RewardTracker<S, 3> tr;
  const RewardTerms<S> first = tr.update(ex.in);
  REQUIRE(first.valid);
  CHECK(first.prog == S(0));
  CHECK(first.pen_delta_accel == S(0));
  REQUIRE(tr.history().has_previous);
  CHECK(tr.history().previous_distance_m == first.distance_m);
  // Second step: gripper 0.1 m closer along e (0.5 -> 0.4), new acceleration command.
  RewardInput<S, 3> in2 = ex.in;
  in2.T_WE.translation() += Vector3<S>(S(0.06), S(0), S(0.08));
  in2.action = physical_action<S>(ex.ap, {0.5, 0, 0, 0.2, 0, 0, 0.3, 0.1, 0.2, 0.3});
  const RewardTerms<S> second = tr.update(in2);
  REQUIRE(second.valid);
  // dE = 0.5 - 0.4 = 0.1 -> 5; delta a = (0.5 - 1)^2 = 0.25 -> 4 (e^-1.25 - 1) = -2.8539808
  CHECK(static_cast<double>(second.prog) == Approx(5.0).epsilon(1e-4));
  CHECK(static_cast<double>(second.pen_delta_accel) ==
        Approx(-2.8539808125592394).epsilon(rtol<S>() * 5));
  // An invalid step leaves the history untouched.
  RewardInput<S, 3> bad = in2;
  bad.v_WE(0) = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(tr.update(bad).valid);
  CHECK(tr.history().previous_distance_m == second.distance_m);
  // reset(): next step is a first step again, and the replay is bit-identical.
  tr.reset();
  CHECK_FALSE(tr.history().has_previous);
  const RewardTerms<S> replay = tr.update(ex.in);
  CHECK(replay.total == first.total);
  CHECK(tr.update(in2).total == second.total);
}

TEMPLATE_TEST_CASE("termination: 500 steps or more than 5.5 m", "[policy][reward]", float, double) {
  using S = TestType;
  const RewardParams<S> p;
  CHECK_FALSE(check_termination(1, S(0.5), p).done);
  CHECK_FALSE(check_termination(499, S(5.5), p).done);  // 5.5 m is not "exceeds"
  const Termination t500 = check_termination(500, S(1), p);
  CHECK(t500.done);
  CHECK(t500.time_limit);
  CHECK_FALSE(t500.too_far);
  const Termination far = check_termination(10, S(5.51), p);
  CHECK(far.done);
  CHECK(far.too_far);
  CHECK_FALSE(far.time_limit);
  const Termination nan = check_termination(10, std::numeric_limits<S>::quiet_NaN(), p);
  CHECK(nan.done);
  CHECK(nan.invalid);
  CHECK_FALSE(nan.too_far);
  const Termination inf = check_termination(10, std::numeric_limits<S>::infinity(), p);
  CHECK(inf.done);
  CHECK(inf.invalid);
}

TEMPLATE_TEST_CASE("goal sampling: the paper's orientation ranges", "[policy][reward]", float,
                   double) {
  using S = TestType;
  const GoalSamplingParams<S> gp;
  REQUIRE(gp.valid());
  std::mt19937_64 urng(1234);
  const double lim_rp = 3.141592653589793 / 6;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo, plo = lo, phi = -lo;
  for (int k = 0; k < 4000; ++k) {
    const SampledGoal<S> g = sample_goal(gp, urng);
    const Eigen::Vector3d rpy = g.rpy_rad.template cast<double>();
    REQUIRE(std::abs(rpy(0)) <= lim_rp);
    REQUIRE(std::abs(rpy(1)) <= lim_rp);
    REQUIRE(std::abs(rpy(2)) <= 3.141592653589794);
    REQUIRE(((g.p_WG.array() >= gp.position_min_m.array()) &&
             (g.p_WG.array() <= gp.position_max_m.array()))
                .all());
    // T_WG is the paper's G through the ZYX convention.
    REQUIRE((g.T_WG.rotation() - rotation_from_euler_zyx(g.rpy_rad)).cwiseAbs().maxCoeff() == S(0));
    REQUIRE(g.T_WG.translation() == g.p_WG);
    lo = lo.cwiseMin(rpy);
    hi = hi.cwiseMax(rpy);
    plo = plo.cwiseMin(g.p_WG.template cast<double>());
    phi = phi.cwiseMax(g.p_WG.template cast<double>());
  }
  // The samples cover the ranges (4000 uniform draws leave gaps of ~1/4000 of the range).
  CHECK(lo(0) < -0.99 * lim_rp);
  CHECK(hi(1) > 0.99 * lim_rp);
  CHECK(lo(2) < -0.99 * 3.141592653589793);
  CHECK(hi(2) > 0.99 * 3.141592653589793);
  CHECK(plo(2) < 0.52);
  CHECK(phi(0) > 1.98);
  // Deterministic for a fixed seed.
  std::mt19937_64 a(99), b(99);
  CHECK(sample_goal(gp, a).rpy_rad == sample_goal(gp, b).rpy_rad);
}

TEMPLATE_TEST_CASE("reward: no heap allocation", "[policy][reward]", float, double) {
  using S = TestType;
  const WorkedExample<S> ex;
  const RewardParams<S> p;
  const GoalSamplingParams<S> gp;
  RewardTracker<S, 3> tr(p);
  std::mt19937_64 urng(5);
  const ArmModel<S, 3> arm = default_arm<S>();
  S sink = S(0);
  aeromanip_test::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) {
    sink += compute_reward(p, ex.in, ex.h).total + tr.update(ex.in).total;
    sink += sample_goal(gp, urng).p_WG.sum();
    sink += make_reward_input(arm, ex.in.state, ex.in.T_WG, ex.in.action).v_WE.sum();
    sink += check_termination(k, S(1), p).done ? S(1) : S(0);
  }
  CHECK(guard.count() == 0);
  CHECK(std::isfinite(sink));
  STATIC_REQUIRE(noexcept(compute_reward(p, ex.in, ex.h)));
  STATIC_REQUIRE(noexcept(tr.update(ex.in)));
}
