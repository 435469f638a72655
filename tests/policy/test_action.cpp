// Action decoding (policy/action.hpp): hand-computed rescaling, clipping and the non-finite rule,
// joint limits honoured, encode/decode round trip, parameter validation, no allocation.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/policy/action.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

namespace {

template <typename S>
using RawAction = Eigen::Matrix<S, 10, 1>;

template <typename S>
RawAction<S> act_vector(std::initializer_list<double> v) {
  RawAction<S> a;
  int i = 0;
  for (double x : v) a(i++) = static_cast<S>(x);
  REQUIRE(i == 10);
  return a;
}

template <typename A, typename B>
double act_max_abs_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
}

template <typename A>
std::string act_str(const Eigen::MatrixBase<A>& a) {
  std::ostringstream s;
  s << a.transpose();
  return s.str();
}

}  // namespace

TEST_CASE("action layout: the paper's 10 numbers in order", "[policy][action]") {
  using L = ActionLayout<3>;
  STATIC_REQUIRE(L::kSize == 10);
  STATIC_REQUIRE(L::kAccel == 0);
  STATIC_REQUIRE(L::kBodyRate == 3);
  STATIC_REQUIRE(L::kYaw == 6);
  STATIC_REQUIRE(L::kJoints == 7);
  STATIC_REQUIRE(ActionLayout<5>::kSize == 12);
}

TEMPLATE_TEST_CASE("action: default ranges and hand-computed decoding", "[policy][action]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> p = default_action_params(arm);
  REQUIRE(p.valid());
  REQUIRE(p.valid_for(arm));
  // Documented defaults: |a| <= 4 m/s^2 per axis, |omega| <= (3, 3, 2) rad/s, yaw [-pi, pi],
  // joints = the arm's limits (shoulder +-1.57, elbow +-2, wrist +-2).
  CHECK(act_max_abs_diff(p.low, act_vector<S>({-4, -4, -4, -3, -3, -2, -3.14159265358979, -1.57, -2,
                                               -2})) <= 1e-6);
  CHECK(act_max_abs_diff(p.high, act_vector<S>({4, 4, 4, 3, 3, 2, 3.14159265358979, 1.57, 2, 2})) <=
        1e-6);
  const RawAction<S> raw = act_vector<S>({0.5, -0.25, 1, 0.1, -0.2, 0.3, 0.5, 0, 1, -1});
  const DecodedAction<S, 3> a = decode_action(p, raw);
  CHECK(a.valid);
  CHECK_FALSE(a.clipped);
  // x = n (high - low)/2 + (high + low)/2:
  // a_d = 4 * (0.5, -0.25, 1) = (2, -1, 4)
  // omega_d = (3 * 0.1, 3 * -0.2, 2 * 0.3) = (0.3, -0.6, 0.6)
  // psi_d = pi * 0.5 = pi/2
  // theta_d = (1.57 * 0, 2 * 1, 2 * -1) = (0, 2, -2)
  const double t = 4 * static_cast<double>(std::numeric_limits<S>::epsilon()) * 4;
  CHECK(act_max_abs_diff(a.a_d_W_m_s2, Vector3<S>(S(2), S(-1), S(4))) <= t);
  CHECK(act_max_abs_diff(a.omega_d_B_rad_s, Vector3<S>(S(0.3), S(-0.6), S(0.6))) <= t);
  CHECK(std::abs(static_cast<double>(a.psi_d_rad) - 1.5707963267948966) <= t);
  CHECK(act_max_abs_diff(a.theta_d_rad, Vector3<S>(S(0), S(2), S(-2))) <= t);
  CHECK(a.normalized == raw);
  // The one-vector view and the named fields agree.
  CHECK(a.physical.template head<3>() == a.a_d_W_m_s2);
  CHECK(a.physical.template segment<3>(3) == a.omega_d_B_rad_s);
  CHECK(a.physical(6) == a.psi_d_rad);
  CHECK(a.physical.template tail<3>() == a.theta_d_rad);
}

TEMPLATE_TEST_CASE("action: asymmetric joint range maps -1/0/+1 to low/mid/high",
                   "[policy][action]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  ActionParams<S, 3> p = default_action_params(arm);
  p.low(7) = S(0.2);
  p.high(7) = S(1.0);
  REQUIRE(p.valid_for(arm));
  // d = 0.4, m = 0.6: n = -1 -> 0.2, 0 -> 0.6, 0.5 -> 0.8, 1 -> 1.0.
  const double t = 8 * static_cast<double>(std::numeric_limits<S>::epsilon());
  const S ns[4] = {S(-1), S(0), S(0.5), S(1)};
  const double xs[4] = {0.2, 0.6, 0.8, 1.0};
  for (int k = 0; k < 4; ++k) {
    RawAction<S> raw = RawAction<S>::Zero();
    raw(7) = ns[k];
    CHECK(std::abs(static_cast<double>(decode_action(p, raw).theta_d_rad(0)) - xs[k]) <= t);
  }
  SECTION("margin: default_action_params(arm, 0.1) shrinks every joint range by 0.1 each side") {
    const ActionParams<S, 3> pm = default_action_params(arm, S(0.1));
    REQUIRE(pm.valid_for(arm));
    CHECK(pm.low(7) == Approx(S(-1.47)));
    CHECK(pm.high(7) == Approx(S(1.47)));
    CHECK(pm.low(9) == Approx(S(-1.9)));
    // An absurd margin keeps a non-empty range.
    const ActionParams<S, 3> big = default_action_params(arm, S(100));
    CHECK(big.valid_for(arm));
  }
}

TEMPLATE_TEST_CASE("action: clipping, NaN and Inf", "[policy][action]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> p = default_action_params(arm);
  SECTION("out of range: clipped to [-1, 1], still valid") {
    RawAction<S> raw = RawAction<S>::Zero();
    raw(0) = S(1.5);
    raw(6) = S(-7);
    raw(9) = S(1.0000001);
    const DecodedAction<S, 3> a = decode_action(p, raw);
    CHECK(a.clipped);
    CHECK(a.valid);
    CHECK(a.normalized(0) == S(1));
    CHECK(a.normalized(6) == S(-1));
    CHECK(a.a_d_W_m_s2(0) == S(4));
    CHECK(a.psi_d_rad == -kPi<S>);
    CHECK(a.theta_d_rad(2) == S(2));
  }
  SECTION("exactly +-1 is not clipping") {
    RawAction<S> raw = RawAction<S>::Ones();
    raw(3) = S(-1);
    const DecodedAction<S, 3> a = decode_action(p, raw);
    CHECK_FALSE(a.clipped);
    CHECK(a.valid);
    CHECK(a.physical == (raw.array() > S(0)).select(p.high, p.low));
  }
  SECTION("NaN anywhere: the whole vector is refused, centre of every range, valid = false") {
    RawAction<S> raw = act_vector<S>({0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5});
    raw(4) = nan;
    const DecodedAction<S, 3> a = decode_action(p, raw);
    CHECK_FALSE(a.valid);
    CHECK_FALSE(a.clipped);
    CHECK(a.normalized.isZero(0));
    CHECK(a.omega_d_B_rad_s(1) == S(0));
    CHECK(a.theta_d_rad(0) == S(0));  // mid of [-1.57, 1.57]
    CHECK(a.a_d_W_m_s2(0) == S(0));   // finite neighbours are not flown either
    CHECK(a.physical == S(0.5) * (p.low + p.high));
  }
  SECTION("+-Inf: refused like NaN (not saturated to +-1)") {
    RawAction<S> raw = RawAction<S>::Zero();
    raw(2) = inf;
    raw(8) = -inf;
    const DecodedAction<S, 3> a = decode_action(p, raw);
    CHECK_FALSE(a.valid);
    CHECK_FALSE(a.clipped);
    CHECK(a.a_d_W_m_s2(2) == S(0));
    CHECK(a.theta_d_rad(1) == S(0));
  }
  SECTION("stateful form: a refused vector returns the held action, flagged") {
    const DecodedAction<S, 3> last =
        decode_action(p, act_vector<S>({0.5, -0.5, 0.25, 0.1, 0.2, 0.3, -0.4, 0.9, -0.9, 0.0}));
    REQUIRE(last.valid);
    RawAction<S> raw = RawAction<S>::Constant(S(0.1));
    raw(7) = nan;
    const DecodedAction<S, 3> a = decode_action(p, raw, last);
    CHECK_FALSE(a.valid);
    CHECK_FALSE(a.clipped);
    CHECK(a.physical == last.physical);
    CHECK(a.normalized == last.normalized);
    CHECK(a.theta_d_rad == last.theta_d_rad);
    // A finite vector ignores the held one.
    raw(7) = S(0.1);
    const DecodedAction<S, 3> b = decode_action(p, raw, last);
    CHECK(b.valid);
    CHECK(b.physical == decode_action(p, raw).physical);
  }
  SECTION("recovery: sane data after bad data decodes normally (no latched state)") {
    RawAction<S> raw = RawAction<S>::Constant(nan);
    CHECK_FALSE(decode_action(p, raw).valid);
    raw.setZero();
    CHECK(decode_action(p, raw).valid);
  }
}

TEMPLATE_TEST_CASE("action: any input gives a finite command inside the ranges and joint limits",
                   "[policy][action]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> p = default_action_params(arm);
  const S specials[5] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                         -std::numeric_limits<S>::infinity(), std::numeric_limits<S>::max(),
                         -std::numeric_limits<S>::denorm_min()};
  aeromanip_test::rng(3);
  for (int k = 0; k < 2000; ++k) {
    RawAction<S> raw = aeromanip_test::uniform_vector<S, 10>(S(-3), S(3));
    if (k % 7 == 0) raw(k % 10) = specials[(k / 7) % 5];
    const DecodedAction<S, 3> a = decode_action(p, raw);
    REQUIRE(a.physical.allFinite());
    REQUIRE(
        ((a.physical.array() >= p.low.array()) && (a.physical.array() <= p.high.array())).all());
    REQUIRE(arm.within_limits(a.theta_d_rad));
    REQUIRE((a.normalized.array().abs() <= S(1)).all());
    const bool finite = raw.allFinite();
    const bool any_out = (raw.array().abs() > S(1)).any();
    CHECK(a.valid == finite);
    CHECK(a.clipped == (finite && any_out));
  }
}

TEMPLATE_TEST_CASE("action: encode/decode round trip", "[policy][action]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> p = default_action_params(arm);
  aeromanip_test::rng(5);
  for (int k = 0; k < 500; ++k) {
    RawAction<S> x;
    for (int i = 0; i < 10; ++i) x(i) = aeromanip_test::uniform<S>(p.low(i), p.high(i));
    const RawAction<S> n = encode_action(p, x);
    const DecodedAction<S, 3> a = decode_action(p, n);
    CHECK_FALSE(a.clipped);
    // Tolerance: two affine maps on values up to pi: a few eps relative to the range.
    INFO(act_str(x) << "\n" << act_str(a.physical));
    CHECK(act_max_abs_diff(a.physical, x) <=
          8 * 4 * static_cast<double>(std::numeric_limits<S>::epsilon()));
  }
  // Hover (zero acceleration, zero rates, yaw 0, joints mid-range) encodes to zeros.
  RawAction<S> hover = RawAction<S>::Zero();
  CHECK(encode_action(p, hover).isZero(0));
  // Out-of-range physical values clip; NaN maps to 0 (the centre).
  hover(0) = S(100);
  hover(1) = std::numeric_limits<S>::quiet_NaN();
  const RawAction<S> n = encode_action(p, hover);
  CHECK(n(0) == S(1));
  CHECK(n(1) == S(0));
}

TEMPLATE_TEST_CASE("action: parameter validation", "[policy][action]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> good = default_action_params(arm);
  REQUIRE(good.valid());
  ActionParams<S, 3> p = good;
  p.low(2) = p.high(2);
  CHECK_FALSE(p.valid());
  p = good;
  p.high(5) = std::numeric_limits<S>::quiet_NaN();
  CHECK_FALSE(p.valid());
  // A joint range wider than the arm's limits is valid() but not valid_for(arm).
  p = good;
  p.high(8) = S(2.5);
  CHECK(p.valid());
  CHECK_FALSE(p.valid_for(arm));
}

TEMPLATE_TEST_CASE("action: no heap allocation", "[policy][action]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ActionParams<S, 3> p = default_action_params(arm);
  RawAction<S> raw = act_vector<S>({0.5, -2, 1, 0.1, -0.2, 0.3, 0.5, 0, 1, -1});
  raw(3) = std::numeric_limits<S>::quiet_NaN();
  S sink = S(0);
  aeromanip_test::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) {
    const DecodedAction<S, 3> a = decode_action(p, raw);
    sink += a.physical.sum() + encode_action(p, a.physical).sum();
  }
  CHECK(guard.count() == 0);
  CHECK(std::isfinite(sink));
  STATIC_REQUIRE(noexcept(decode_action(p, raw)));
}
