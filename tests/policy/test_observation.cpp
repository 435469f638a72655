// Observation o(t) (policy/observation.hpp): index order, the column-major vectorisation (with
// a test that fails if rows were taken), hand-computed values from the paper's eq. obs_vec,
// consistency with the forward kinematics, genericity in N, NaN handling, no allocation.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/policy/observation.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

namespace {

template <typename A, typename B>
double obs_max_abs_diff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
}

template <typename A, typename B>
std::string obs_both(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  std::ostringstream s;
  s << "actual:\n" << a.transpose() << "\nexpected:\n" << b.transpose();
  return s.str();
}

template <typename S>
Eigen::Matrix<S, 33, 1> obs_vector(std::initializer_list<double> v) {
  Eigen::Matrix<S, 33, 1> o;
  int i = 0;
  for (double x : v) o(i++) = static_cast<S>(x);
  REQUIRE(i == 33);
  return o;
}

}  // namespace

TEST_CASE("observation layout: the paper's 33 numbers in order", "[policy][observation]") {
  using L = ObservationLayout<3>;
  STATIC_REQUIRE(L::kSize == 33);
  STATIC_REQUIRE(L::kGoalMinusBase == 0);
  STATIC_REQUIRE(L::kBaseRotation6d == 3);
  STATIC_REQUIRE(L::kBaseVelocity == 9);
  STATIC_REQUIRE(L::kBaseRates == 12);
  STATIC_REQUIRE(L::kGoalMinusEE == 15);
  STATIC_REQUIRE(L::kRotationEG9d == 18);
  STATIC_REQUIRE(L::kJointAngles == 27);
  STATIC_REQUIRE(L::kJointRates == 30);
  // Generic N: 27 + 2N.
  STATIC_REQUIRE(ObservationLayout<2>::kSize == 31);
  STATIC_REQUIRE(ObservationLayout<6>::kJointRates == 33);
  STATIC_REQUIRE(ObservationLayout<6>::kSize == 39);
}

TEMPLATE_TEST_CASE("observation: hand-computed values at q = 0", "[policy][observation]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(1), S(2), S(3)));
  s.v_WB = Vector3<S>(S(0.5), S(-1), S(2));
  s.omega_B = Vector3<S>(S(0.1), S(0.2), S(0.3));
  s.theta_rad.setZero();
  s.theta_dot_rad_s = Vector3<S>(S(0.4), S(0.5), S(0.6));
  // Goal G = [p_g = (4, 6, 3), (roll, pitch, yaw) = (0, 0, pi/2)].
  const SE3<S> T_WG =
      goal_from_position_rpy(Vector3<S>(S(4), S(6), S(3)), Vector3<S>(S(0), S(0), kPi<S> / S(2)));
  const Observation<S, 3> ob = build_observation(arm, s, T_WG);
  REQUIRE(ob.valid);
  // Arm at q = 0 points along +x_B: p_WE = p_WB + mount (0, 0, -0.08) + (0.13 + 0.13 + 0.10, 0, 0)
  //   = (1.36, 2, 2.92), R_WE = I.
  // (p_g - p_b)/10 = (3, 4, 0)/10 = (0.3, 0.4, 0)
  // vec(R_WB(:, 0:2)) = [1 0 0 | 0 1 0]
  // v/10 = (0.05, -0.1, 0.2); omega_B = (0.1, 0.2, 0.3)
  // (p_g - p_e)/10 = (2.64, 4, 0.08)/10 = (0.264, 0.4, 0.008)
  // R_E^T R_G = Rz(90 deg) = [[0 -1 0], [1 0 0], [0 0 1]]; columns: (0 1 0) (-1 0 0) (0 0 1)
  // theta = (0, 0, 0); theta_dot = (0.4, 0.5, 0.6)
  const auto expected = obs_vector<S>({0.3,   0.4,  0.0,                       //
                                       1,     0,    0,     0,  1, 0,           //
                                       0.05,  -0.1, 0.2,                       //
                                       0.1,   0.2,  0.3,                       //
                                       0.264, 0.4,  0.008,                     //
                                       0,     1,    0,     -1, 0, 0, 0, 0, 1,  //
                                       0,     0,    0,                         //
                                       0.4,   0.5,  0.6});
  INFO(obs_both(ob.o, expected));
  // Tolerance: a handful of round-offs on O(1) numbers (~8 eps) plus cos(pi/2) = -4.4e-8 in
  // float: 1e-6 in float, 1e-12 in double.
  CHECK(obs_max_abs_diff(ob.o, expected) <= (std::is_same<S, float>::value ? 1e-6 : 1e-12));
}

TEMPLATE_TEST_CASE("observation: shoulder at +90 deg moves the gripper below the base",
                   "[policy][observation]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(0), S(0), S(1)));
  s.theta_rad = Vector3<S>(kPi<S> / S(2), S(0), S(0));
  const SE3<S> T_WG(Matrix3<S>::Identity(), Vector3<S>(S(0), S(0), S(1)));
  const Observation<S, 3> ob = build_observation(arm, s, T_WG);
  REQUIRE(ob.valid);
  // Ry(+90 deg) maps x to -z: p_WE = (0, 0, 1) + (0, 0, -0.08) + (0, 0, -0.36) = (0, 0, 0.56).
  // (p_g - p_e)/10 = (0, 0, 0.44)/10 = (0, 0, 0.044).
  // R_WE = Ry(90) = [[0 0 1], [0 1 0], [-1 0 0]]; R_E^T R_G = Ry(90)^T = [[0 0 -1], [0 1 0],
  // [1 0 0]]; columns: (0 0 1) (0 1 0) (-1 0 0).
  Eigen::Matrix<S, 3, 1> dge = ob.o.template segment<3>(15);
  CHECK(obs_max_abs_diff(dge, Vector3<S>(S(0), S(0), S(0.044))) <= 1e-6);
  Eigen::Matrix<S, 9, 1> r9 = ob.o.template segment<9>(18);
  Eigen::Matrix<S, 9, 1> r9_expected;
  r9_expected << S(0), S(0), S(1), S(0), S(1), S(0), S(-1), S(0), S(0);
  INFO(obs_both(r9, r9_expected));
  CHECK(obs_max_abs_diff(r9, r9_expected) <= 1e-6);
  CHECK(ob.o(27) == kPi<S> / S(2));
}

TEMPLATE_TEST_CASE("observation: rotations are vectorised by COLUMNS (PyTorch/pytorch3d trap)",
                   "[policy][observation]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  SECTION("hand case: base yawed by +90 deg, goal aligned with the world") {
    PolicyState<S, 3> s;
    Matrix3<S> Rz90;
    Rz90 << S(0), S(-1), S(0), S(1), S(0), S(0), S(0), S(0), S(1);
    s.T_WB = SE3<S>(Rz90, Vector3<S>::Zero());
    const Observation<S, 3> ob = build_observation(arm, s, SE3<S>());
    REQUIRE(ob.valid);
    // Columns 0 and 1 of Rz90: (0, 1, 0), (-1, 0, 0). The first two ROWS would be
    // (0, -1, 0), (1, 0, 0): every non-zero entry has the opposite sign.
    Eigen::Matrix<S, 6, 1> cols, rows;
    cols << S(0), S(1), S(0), S(-1), S(0), S(0);
    rows << S(0), S(-1), S(0), S(1), S(0), S(0);
    const Eigen::Matrix<S, 6, 1> got = ob.o.template segment<6>(3);
    CHECK(obs_max_abs_diff(got, cols) == 0.0);
    CHECK(obs_max_abs_diff(got, rows) == 2.0);
    // R_WE = Rz90 at q = 0, R_WG = I: R_E^T R_G = Rz(-90) = [[0 1 0], [-1 0 0], [0 0 1]].
    // Column-major: (0 -1 0) (1 0 0) (0 0 1); row-major would be (0 1 0) (-1 0 0) (0 0 1).
    Eigen::Matrix<S, 9, 1> c9, r9;
    c9 << S(0), S(-1), S(0), S(1), S(0), S(0), S(0), S(0), S(1);
    r9 << S(0), S(1), S(0), S(-1), S(0), S(0), S(0), S(0), S(1);
    const Eigen::Matrix<S, 9, 1> got9 = ob.o.template segment<9>(18);
    CHECK(obs_max_abs_diff(got9, c9) <= 1e-7);
    CHECK(obs_max_abs_diff(got9, r9) >= 1.9);
  }
  SECTION("random rotations: index 3 + 3c + r is R_WB(r, c); 18 + 3c + r is (R_E^T R_G)(r, c)") {
    aeromanip_test::rng(42);
    for (int k = 0; k < 200; ++k) {
      PolicyState<S, 3> s;
      s.T_WB = SE3<S>(aeromanip_test::random_quaternion<S>().toRotationMatrix(),
                      aeromanip_test::uniform_vector<S, 3>(S(-3), S(3)));
      s.theta_rad = aeromanip_test::uniform_vector<S, 3>(S(-1.5), S(1.5));
      const SE3<S> T_WG(aeromanip_test::random_quaternion<S>().toRotationMatrix(),
                        aeromanip_test::uniform_vector<S, 3>(S(-3), S(3)));
      const Observation<S, 3> ob = build_observation(arm, s, T_WG);
      REQUIRE(ob.valid);
      const Matrix3<S>& R = s.T_WB.rotation();
      const auto f = forward_kinematics(arm, s.T_WB, s.theta_rad);
      const Matrix3<S> M = f.T_WE.rotation().transpose() * T_WG.rotation();
      double row_major_err = 0;  // how far a row-first packing would be
      for (int c = 0; c < 2; ++c)
        for (int r = 0; r < 3; ++r) {
          CHECK(ob.o(3 + 3 * c + r) == R(r, c));
          row_major_err =
              std::max(row_major_err, std::abs(static_cast<double>(ob.o(3 + 3 * c + r) - R(c, r))));
        }
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) CHECK(std::abs(ob.o(18 + 3 * c + r) - M(r, c)) <= tol<S>());
      // A random rotation is not symmetric: the row packing differs clearly.
      CHECK(row_major_err > 1e-3);
    }
  }
}

TEMPLATE_TEST_CASE("observation: consistent with the kinematics (round trip)",
                   "[policy][observation]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  aeromanip_test::rng(7);
  for (int k = 0; k < 200; ++k) {
    PolicyState<S, 3> s;
    s.T_WB = SE3<S>(aeromanip_test::random_quaternion<S>().toRotationMatrix(),
                    aeromanip_test::uniform_vector<S, 3>(S(-5), S(5)));
    s.v_WB = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    s.omega_B = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
    s.theta_rad = aeromanip_test::uniform_vector<S, 3>(S(-1.5), S(1.5));
    s.theta_dot_rad_s = aeromanip_test::uniform_vector<S, 3>(S(-4), S(4));
    const Vector3<S> rpy(aeromanip_test::uniform<S>(S(-0.5), S(0.5)),
                         aeromanip_test::uniform<S>(S(-0.5), S(0.5)),
                         aeromanip_test::uniform<S>(S(-3), S(3)));
    const SE3<S> T_WG =
        goal_from_position_rpy(aeromanip_test::uniform_vector<S, 3>(S(-5), S(5)), rpy);
    const Observation<S, 3> ob = build_observation(arm, s, T_WG);
    REQUIRE(ob.valid);
    const auto f = forward_kinematics(arm, s.T_WB, s.theta_rad);
    // The explicit-T_WE overload is the same packing: bit-identical.
    const Observation<S, 3> ob2 = build_observation(s, f.T_WE, T_WG);
    REQUIRE(ob2.valid);
    CHECK(ob2.o == ob.o);
    const ObservationFields<S, 3> u = unpack_observation<S, 3>(ob.o);
    REQUIRE(u.valid);
    // Tolerance: positions up to ~10 m scaled by 1/10 and back, a few round-offs each -> 1e3 eps
    // relative to 10 m.
    const double tp = 10 * static_cast<double>(tol<S>());
    CHECK(obs_max_abs_diff(T_WG.translation() - u.p_goal_minus_base_W, s.T_WB.translation()) <= tp);
    CHECK(obs_max_abs_diff(T_WG.translation() - u.p_goal_minus_ee_W, f.T_WE.translation()) <= tp);
    CHECK(obs_max_abs_diff(u.v_WB, s.v_WB) <= tp);
    CHECK(u.omega_B == s.omega_B);
    CHECK(obs_max_abs_diff(u.R_WB, s.T_WB.rotation()) <= static_cast<double>(tol<S>()));
    CHECK(obs_max_abs_diff(Matrix3<S>(f.T_WE.rotation() * u.R_EG), T_WG.rotation()) <=
          static_cast<double>(tol<S>()));
    CHECK(u.theta_rad == s.theta_rad);
    CHECK(u.theta_dot_rad_s == s.theta_dot_rad_s);
    // The goal helper is the paper's ZYX convention.
    CHECK(obs_max_abs_diff(euler_zyx_from_rotation(T_WG.rotation()), rpy) <=
          10 * static_cast<double>(tol<S>()));
  }
}

TEMPLATE_TEST_CASE("observation: end_effector_state matches the kinematics",
                   "[policy][observation]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  aeromanip_test::rng(11);
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(aeromanip_test::random_quaternion<S>().toRotationMatrix(),
                  aeromanip_test::uniform_vector<S, 3>(S(-5), S(5)));
  s.v_WB = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
  s.omega_B = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
  s.theta_rad = aeromanip_test::uniform_vector<S, 3>(S(-1.5), S(1.5));
  s.theta_dot_rad_s = aeromanip_test::uniform_vector<S, 3>(S(-4), S(4));
  const EndEffectorState<S> e = end_effector_state(arm, s);
  REQUIRE(e.valid);
  const auto f = forward_kinematics(arm, s.T_WB, s.theta_rad);
  const auto tw = end_effector_twist(f, s.v_WB, s.omega_B, s.theta_dot_rad_s);
  CHECK(e.T_WE.translation() == f.T_WE.translation());
  CHECK(e.T_WE.rotation() == f.T_WE.rotation());
  CHECK(e.v_WE == tw.v_WE);
  // Independent check of v_WE: central difference of p_WE along the motion (dt = 1e-3 in double;
  // truncation O(dt^2 |a|) ~ 1e-5).
  if (std::is_same<S, double>::value) {
    const double dt = 1e-3;
    const auto pose_at = [&](double tau) {
      PolicyState<S, 3> sp = s;
      sp.T_WB.translation() = s.T_WB.translation() + s.v_WB * S(tau);
      sp.T_WB.rotation() = s.T_WB.rotation() * so3_exp(Vector3<S>(s.omega_B * S(tau)));
      sp.theta_rad = s.theta_rad + s.theta_dot_rad_s * S(tau);
      return forward_kinematics(arm, sp.T_WB, sp.theta_rad).T_WE.translation();
    };
    const Vector3<S> v_fd = (pose_at(dt) - pose_at(-dt)) / S(2 * dt);
    CHECK(obs_max_abs_diff(v_fd, e.v_WE) <= 1e-4);
  }
}

TEMPLATE_TEST_CASE("observation: generic in the joint count (N = 2)", "[policy][observation]",
                   float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm3 = default_arm<S>();
  ArmModel<S, 2> arm2;
  arm2.T_B_mount = arm3.T_B_mount;
  arm2.joints[0] = arm3.joints[0];
  arm2.joints[1] = arm3.joints[1];
  arm2.T_last_E = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(0.13), S(0), S(0)));
  REQUIRE(arm2.valid());
  PolicyState<S, 2> s;
  s.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(1), S(0), S(0)));
  s.theta_rad = Eigen::Matrix<S, 2, 1>(S(0.25), S(-0.5));
  s.theta_dot_rad_s = Eigen::Matrix<S, 2, 1>(S(1.5), S(2.5));
  const Observation<S, 2> ob = build_observation(arm2, s, SE3<S>());
  REQUIRE(ob.valid);
  STATIC_REQUIRE(Observation<S, 2>::Vector::RowsAtCompileTime == 31);
  CHECK(ob.o(27) == S(0.25));
  CHECK(ob.o(28) == S(-0.5));
  CHECK(ob.o(29) == S(1.5));
  CHECK(ob.o(30) == S(2.5));
  // (p_g - p_b)/10 = (-1, 0, 0)/10.
  CHECK(ob.o(0) == Approx(S(-0.1)));
}

TEMPLATE_TEST_CASE("observation: non-finite input gives zeros and valid = false",
                   "[policy][observation]", float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const ArmModel<S, 3> arm = default_arm<S>();
  PolicyState<S, 3> good;
  good.T_WB = SE3<S>(Matrix3<S>::Identity(), Vector3<S>(S(0), S(0), S(1)));
  const SE3<S> goal(Matrix3<S>::Identity(), Vector3<S>(S(1), S(0), S(1)));
  REQUIRE(build_observation(arm, good, goal).valid);
  const auto check_bad = [&](const PolicyState<S, 3>& s, const SE3<S>& g) {
    const Observation<S, 3> ob = build_observation(arm, s, g);
    CHECK_FALSE(ob.valid);
    CHECK(ob.o.allFinite());
    CHECK(ob.o.isZero(0));
    const Observation<S, 3> ob2 = build_observation(s, SE3<S>(), g);
    CHECK_FALSE(ob2.valid);
    CHECK(ob2.o.isZero(0));
  };
  for (int i = 0; i < 3; ++i) {
    PolicyState<S, 3> s = good;
    s.v_WB(i) = nan;
    check_bad(s, goal);
    s = good;
    s.omega_B(i) = inf;
    check_bad(s, goal);
    s = good;
    s.theta_rad(i) = nan;
    check_bad(s, goal);
    s = good;
    s.theta_dot_rad_s(i) = -inf;
    check_bad(s, goal);
    s = good;
    s.T_WB.translation()(i) = nan;
    check_bad(s, goal);
    s = good;
    s.T_WB.rotation()(i, 1) = nan;
    check_bad(s, goal);
    SE3<S> g = goal;
    g.translation()(i) = nan;
    check_bad(good, g);
  }
  // A non-finite end-effector pose given explicitly.
  SE3<S> bad_E;
  bad_E.translation()(1) = nan;
  CHECK_FALSE(build_observation(good, bad_E, goal).valid);
  // Recovery: the same call with sane data is valid again (pure function, no latched state).
  CHECK(build_observation(arm, good, goal).valid);
}

TEMPLATE_TEST_CASE("observation: no heap allocation", "[policy][observation]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(aeromanip_test::random_quaternion<S>().toRotationMatrix(),
                  Vector3<S>(S(0.1), S(0.2), S(1)));
  s.theta_rad = Vector3<S>(S(0.1), S(0.2), S(0.3));
  const SE3<S> goal =
      goal_from_position_rpy(Vector3<S>(S(1), S(0), S(1)), Vector3<S>(S(0.1), S(0.2), S(0.3)));
  S sink = S(0);
  aeromanip_test::AllocationGuard guard;
  for (int k = 0; k < 10; ++k) {
    const Observation<S, 3> ob = build_observation(arm, s, goal);
    const EndEffectorState<S> e = end_effector_state(arm, s);
    const ObservationFields<S, 3> u = unpack_observation<S, 3>(ob.o);
    sink += ob.o.sum() + e.v_WE.sum() + u.R_WB.sum();
  }
  CHECK(guard.count() == 0);
  CHECK(std::isfinite(sink));
  STATIC_REQUIRE(noexcept(build_observation(arm, s, goal)));
}

TEMPLATE_TEST_CASE("observation: matches the PyTorch trainer recipe of docs/policy.md",
                   "[policy][observation]", float, double) {
  using S = TestType;
  // Numbers from /usr/bin/python3 (torch 1.13, float64) running the script in docs/policy.md
  // ("PyTorch reference"): random R_WB, R_WE, R_WG, positions, velocities, joints (seed 4),
  // packed with R[..., :, :2].transpose(-1, -2).reshape(-1, 6) and
  // (R_WE^T R_WG).transpose(-1, -2).reshape(-1, 9). Matrices below are written row by row.
  Matrix3<S> R_WB, R_WE, R_WG;
  R_WB << S(-0.37102621626637999), S(0.44965431954422874), S(-0.81249648599749036),
      S(-0.20067279926962489), S(0.81545137140624213), S(0.54292678005875861),
      S(0.90668074561906642), S(0.36448601315674029), S(-0.21232044587546972);
  R_WE << S(-0.2801974746060425), S(-0.23024213656742953), S(-0.9319216349958086),
      S(0.74456096634075308), S(0.56063584688622814), S(-0.36237606790168364),
      S(0.60590291518206096), S(-0.7954093321900535), S(0.014340559223864013);
  R_WG << S(-0.52906804582413924), S(-0.35335991432641989), S(0.77150746842467544),
      S(0.82916719515065695), S(-0.40862638965405895), S(0.381452796770821), S(0.18046818382700758),
      S(0.84152316939316307), S(0.50918561448716049);
  PolicyState<S, 3> s;
  s.T_WB = SE3<S>(
      R_WB, Vector3<S>(S(-0.080942931174530594), S(0.051263897969363606), S(-0.86875655982792799)));
  const SE3<S> T_WE(
      R_WE, Vector3<S>(S(-0.27574613646950302), S(-1.2717220168249534), S(0.8816379301214663)));
  const SE3<S> T_WG(
      R_WG, Vector3<S>(S(-0.66396894441442678), S(0.26389747114876122), S(0.16104624644020532)));
  s.v_WB = Vector3<S>(S(1.1758316541158109), S(-0.36151340850032876), S(0.46814496688152207));
  s.omega_B = Vector3<S>(S(-0.72893842717113444), S(-0.9131688216613062), S(-0.051331128665746212));
  s.theta_rad = Vector3<S>(S(0.10714673734558125), S(1.1335047461482648), S(-0.2715340914691674));
  s.theta_dot_rad_s =
      Vector3<S>(S(0.3098215512751229), S(0.47019075256549669), S(-1.2045162968042058));
  const auto expected = obs_vector<S>(
      {-0.058302601323989622, 0.021263357317939761,  0.10298028062681333,   -0.37102621626637999,
       -0.20067279926962489,  0.90668074561906642,   0.44965431954422874,   0.81545137140624213,
       0.36448601315674029,   0.11758316541158109,   -0.036151340850032875, 0.046814496688152206,
       -0.72893842717113444,  -0.9131688216613062,   -0.051331128665746212, -0.038822280794492375,
       0.15356194879737145,   -0.072059168368126092, 0.87495525709249855,   0.44312853234427957,
       0.19516762515490063,   0.30464463759667593,   -0.81708764256143951,  0.48944808627369157,
       0.37635746687130989,   -0.36878840572311078,  -0.8499118595092181,   0.10714673734558125,
       1.1335047461482648,    -0.2715340914691674,   0.3098215512751229,    0.47019075256549669,
       -1.2045162968042058});
  const Observation<S, 3> ob = build_observation(s, T_WE, T_WG);
  REQUIRE(ob.valid);
  INFO(obs_both(ob.o, expected));
  // Tolerance: inputs rounded to S, then a 3x3 product (3 terms of O(1)): ~10 eps.
  CHECK(obs_max_abs_diff(ob.o, expected) <=
        10 * static_cast<double>(std::numeric_limits<S>::epsilon()));
  // torch's plain R[..., :, :2].reshape(-1, 6) (row-major) gives
  // [-0.371, 0.450, -0.201, 0.815, 0.907, 0.364]: a policy trained on it sees other numbers.
  Eigen::Matrix<S, 6, 1> wrong6;
  wrong6 << S(-0.37102621626637999), S(0.44965431954422874), S(-0.20067279926962489),
      S(0.81545137140624213), S(0.90668074561906642), S(0.36448601315674029);
  const Eigen::Matrix<S, 6, 1> got6 = ob.o.template segment<6>(3);
  CHECK(obs_max_abs_diff(got6, wrong6) > 0.5);
}
