// Forward kinematics and Jacobians: hand-computed configurations of the default arm, an
// independent chain built from Eigen::Transform/AngleAxis, central-difference Jacobian checks on
// the default arm and on random 2- and 5-joint arms, and the documented bad-input behaviour.
#include <catch2/catch.hpp>

#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

namespace {

template <typename S, int N>
ArmModel<S, N> random_arm() {
  ArmModel<S, N> a;
  a.T_B_mount = SE3<S>(aeromanip_test::random_quaternion<S>(),
                       aeromanip_test::uniform_vector<S, 3>(S(-0.1), S(0.1)));
  for (auto& j : a.joints) {
    j.T_parent_joint = SE3<S>(aeromanip_test::random_quaternion<S>(),
                              aeromanip_test::uniform_vector<S, 3>(S(-0.2), S(0.2)));
    j.axis = aeromanip_test::random_axis<S>();
    j.link.mass_kg = S(0.1);
    j.link.inertia_com_kgm2 = Matrix3<S>::Identity() * S(1e-4);
  }
  a.T_last_E = SE3<S>(aeromanip_test::random_quaternion<S>(),
                      aeromanip_test::uniform_vector<S, 3>(S(-0.1), S(0.1)));
  return a;
}

// Independent reference: the chain composed with Eigen::Transform and AngleAxis.
template <typename S, int N>
Eigen::Transform<S, 3, Eigen::Isometry> reference_chain(const ArmModel<S, N>& a, const SE3<S>& T_WB,
                                                        const Eigen::Matrix<S, N, 1>& q) {
  using Iso = Eigen::Transform<S, 3, Eigen::Isometry>;
  const auto iso = [](const SE3<S>& T) {
    Iso X = Iso::Identity();
    X.linear() = T.rotation();
    X.translation() = T.translation();
    return X;
  };
  Iso X = iso(T_WB) * iso(a.T_B_mount);
  for (int i = 0; i < N; ++i) {
    const auto& j = a.joints[static_cast<std::size_t>(i)];
    X = X * iso(j.T_parent_joint) * Eigen::AngleAxis<S>(q(i), j.axis);
  }
  return X * iso(a.T_last_E);
}

// Central differences of the end-effector pose: columns (v; omega) in {W}.
template <int N>
Eigen::Matrix<double, 6, N> fd_joint_jacobian(const ArmModel<double, N>& a, const SE3d& T_WB,
                                              const Eigen::Matrix<double, N, 1>& q, double h) {
  Eigen::Matrix<double, 6, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> qp = q, qm = q;
    qp(i) += h;
    qm(i) -= h;
    const SE3d Tp = forward_kinematics(a, T_WB, qp).T_WE;
    const SE3d Tm = forward_kinematics(a, T_WB, qm).T_WE;
    J.template block<3, 1>(0, i) = (Tp.translation() - Tm.translation()) / (2 * h);
    J.template block<3, 1>(3, i) =
        so3_log(Eigen::Matrix3d(Tp.rotation() * Tm.rotation().transpose())) / (2 * h);
  }
  return J;
}

template <int N>
Eigen::Matrix<double, 6, 6> fd_base_jacobian(const ArmModel<double, N>& a, const SE3d& T_WB,
                                             const Eigen::Matrix<double, N, 1>& q, double h) {
  Eigen::Matrix<double, 6, 6> J;
  for (int i = 0; i < 6; ++i) {
    SE3d Bp = T_WB, Bm = T_WB;
    if (i < 3) {  // translation along world axis i
      Bp.translation()(i) += h;
      Bm.translation()(i) -= h;
    } else {  // rotation about body axis i - 3: R_WB Exp(+-h e)
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(i - 3) * h;
      Bp.rotation() = T_WB.rotation() * so3_exp(e);
      Bm.rotation() = T_WB.rotation() * so3_exp(Eigen::Vector3d(-e));
    }
    const SE3d Tp = forward_kinematics(a, Bp, q).T_WE;
    const SE3d Tm = forward_kinematics(a, Bm, q).T_WE;
    J.block<3, 1>(0, i) = (Tp.translation() - Tm.translation()) / (2 * h);
    J.block<3, 1>(3, i) =
        so3_log(Eigen::Matrix3d(Tp.rotation() * Tm.rotation().transpose())) / (2 * h);
  }
  return J;
}

}  // namespace

TEMPLATE_TEST_CASE("default arm: hand-computed configurations", "[fk]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const S e = S(16) * std::numeric_limits<S>::epsilon();
  const S h = kPi<S> / S(2);
  using JV = Eigen::Matrix<S, 3, 1>;
  SECTION("q = 0: arm straight forward under the mount") {
    const auto f = forward_kinematics(arm, SE3<S>(), JV::Zero());
    REQUIRE(f.valid);
    CHECK_NEAR_MAT(f.T_WE.translation(), Vector3<S>(S(0.36), S(0), S(-0.08)), e);
    CHECK_NEAR_MAT(f.T_WE.rotation(), Matrix3<S>::Identity(), e);
    CHECK_NEAR_MAT(f.T_W_link[1].translation(), Vector3<S>(S(0.13), S(0), S(-0.08)), e);
    CHECK_NEAR_MAT(f.T_W_link[2].translation(), Vector3<S>(S(0.26), S(0), S(-0.08)), e);
  }
  SECTION("shoulder +90 deg: arm hangs straight down") {
    const auto f = forward_kinematics(arm, SE3<S>(), JV(h, S(0), S(0)));
    CHECK_NEAR_MAT(f.T_WE.translation(), Vector3<S>(S(0), S(0), S(-0.44)), e);
    CHECK_NEAR_MAT(f.T_WE.rotation() * Vector3<S>::UnitX(), Vector3<S>(S(0), S(0), S(-1)), e);
  }
  SECTION("elbow +90 deg: forearm and gripper point down") {
    const auto f = forward_kinematics(arm, SE3<S>(), JV(S(0), h, S(0)));
    CHECK_NEAR_MAT(f.T_WE.translation(), Vector3<S>(S(0.13), S(0), S(-0.31)), e);
  }
  SECTION("shoulder 45, elbow -45: gripper horizontal again") {
    const S q1 = kPi<S> / S(4);
    const auto f = forward_kinematics(arm, SE3<S>(), JV(q1, -q1, S(0)));
    const S c = std::cos(q1) * S(0.13);
    CHECK_NEAR_MAT(f.T_WE.translation(), Vector3<S>(c + S(0.23), S(0), S(-0.08) - c), e);
    CHECK_NEAR_MAT(f.T_WE.rotation(), Matrix3<S>::Identity(), e);
  }
  SECTION("wrist roll turns the gripper about its axis without moving it") {
    const S r = S(0.7);
    const auto f = forward_kinematics(arm, SE3<S>(), JV(S(0), S(0), r));
    CHECK_NEAR_MAT(f.T_WE.translation(), Vector3<S>(S(0.36), S(0), S(-0.08)), e);
    CHECK_NEAR_MAT(euler_zyx_from_rotation(f.T_WE.rotation()), Vector3<S>(r, S(0), S(0)), e);
  }
  SECTION("base yaw + joints reach a goal orientation (EE rpy = (q3, q1 + q2, base yaw))") {
    const Vector3<S> rpy_goal(S(0.4), S(-0.3), S(2.5));
    const SE3<S> T_WB(rotation_from_euler_zyx(Vector3<S>(S(0), S(0), rpy_goal(2))),
                      Vector3<S>(S(1), S(2), S(3)));
    const auto f = forward_kinematics(arm, T_WB, JV(S(0.2), rpy_goal(1) - S(0.2), rpy_goal(0)));
    CHECK_NEAR_MAT(euler_zyx_from_rotation(f.T_WE.rotation()), rpy_goal, 4 * e);
  }
}

TEMPLATE_TEST_CASE("forward kinematics equals an independent Eigen::Transform chain", "[fk]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const ArmModel<S, 5> arm5 = random_arm<S, 5>();
  for (int i = 0; i < 500; ++i) {
    const SE3<S> T_WB(aeromanip_test::random_quaternion<S>(),
                      aeromanip_test::uniform_vector<S, 3>(S(-5), S(5)));
    const Eigen::Matrix<S, 3, 1> q = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
    const auto f = forward_kinematics(arm, T_WB, q);
    const auto X = reference_chain(arm, T_WB, q);
    CHECK_NEAR_MAT(f.T_WE.matrix(), X.matrix(), 16 * aeromanip_test::tol<S>());
    const Eigen::Matrix<S, 5, 1> q5 = aeromanip_test::uniform_vector<S, 5>(S(-3), S(3));
    CHECK_NEAR_MAT(forward_kinematics(arm5, T_WB, q5).T_WE.matrix(),
                   reference_chain(arm5, T_WB, q5).matrix(), 16 * aeromanip_test::tol<S>());
  }
}

TEST_CASE("Jacobians match central differences (default, 2- and 5-joint arms)", "[fk][jacobian]") {
  // h = 1e-6 on O(1) m / rad quantities: truncation ~h^2 = 1e-12, round-off eps/h ~ 2e-10;
  // tolerance 1e-8.
  const double h = 1e-6;
  const ArmModel<double, 3> arm = default_arm<double>();
  const ArmModel<double, 2> arm2 = random_arm<double, 2>();
  const ArmModel<double, 5> arm5 = random_arm<double, 5>();
  for (int i = 0; i < 200; ++i) {
    const SE3d T_WB(aeromanip_test::random_quaternion<double>(),
                    aeromanip_test::uniform_vector<double, 3>(-2, 2));
    const Eigen::Vector3d q = aeromanip_test::uniform_vector<double, 3>(-2, 2);
    const auto J = end_effector_jacobians(forward_kinematics(arm, T_WB, q));
    REQUIRE(J.valid);
    CHECK_NEAR_MAT(J.J_E_q, fd_joint_jacobian(arm, T_WB, q, h), 1e-8);
    CHECK_NEAR_MAT(J.J_E_base, fd_base_jacobian(arm, T_WB, q, h), 1e-8);
    const Eigen::Vector2d q2 = aeromanip_test::uniform_vector<double, 2>(-3, 3);
    const auto J2 = end_effector_jacobians(forward_kinematics(arm2, T_WB, q2));
    CHECK_NEAR_MAT(J2.J_E_q, fd_joint_jacobian(arm2, T_WB, q2, h), 1e-8);
    CHECK_NEAR_MAT(J2.J_E_base, fd_base_jacobian(arm2, T_WB, q2, h), 1e-8);
    const Eigen::Matrix<double, 5, 1> q5 = aeromanip_test::uniform_vector<double, 5>(-3, 3);
    const auto J5 = end_effector_jacobians(forward_kinematics(arm5, T_WB, q5));
    CHECK_NEAR_MAT(J5.J_E_q, fd_joint_jacobian(arm5, T_WB, q5, h), 1e-8);
    CHECK_NEAR_MAT(J5.J_E_base, fd_base_jacobian(arm5, T_WB, q5, h), 1e-8);
  }
}

TEMPLATE_TEST_CASE("end_effector_twist = J_E_q q_dot + J_E_base (v_WB, omega_B)", "[fk]", float,
                   double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  for (int i = 0; i < 500; ++i) {
    const SE3<S> T_WB(aeromanip_test::random_quaternion<S>(),
                      aeromanip_test::uniform_vector<S, 3>(S(-2), S(2)));
    const Eigen::Matrix<S, 3, 1> q = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
    const Eigen::Matrix<S, 3, 1> qd = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    const Vector3<S> v = aeromanip_test::uniform_vector<S, 3>(S(-2), S(2));
    const Vector3<S> w = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    const auto f = forward_kinematics(arm, T_WB, q);
    const auto J = end_effector_jacobians(f);
    const auto t = end_effector_twist(f, v, w, qd);
    REQUIRE(t.valid);
    Vector6<S> base;
    base << v, w;
    const Vector6<S> expected = J.J_E_q * qd + J.J_E_base * base;
    CHECK_NEAR_MAT(t.v_WE, expected.template head<3>(), 16 * aeromanip_test::tol<S>());
    CHECK_NEAR_MAT(t.omega_WE, expected.template tail<3>(), 16 * aeromanip_test::tol<S>());
  }
}

TEMPLATE_TEST_CASE("bad input gives the documented invalid result", "[fk]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const auto check_invalid = [](const ArmFrames<S, 3>& f) {
    CHECK_FALSE(f.valid);
    CHECK(f.T_WE.matrix() == (Eigen::Matrix<S, 4, 4>::Identity()));
    for (const auto& T : f.T_W_link) CHECK(T.matrix() == (Eigen::Matrix<S, 4, 4>::Identity()));
    for (const auto& a : f.axis_W) CHECK(a == Vector3<S>::Zero());
    const auto J = end_effector_jacobians(f);
    CHECK_FALSE(J.valid);
    CHECK(J.J_E_q.isZero(0));
    CHECK(J.J_E_base.isZero(0));
  };
  check_invalid(forward_kinematics(arm, SE3<S>(), Eigen::Matrix<S, 3, 1>(S(0), nan, S(0))));
  SE3<S> bad_base;
  bad_base.translation()(2) = std::numeric_limits<S>::infinity();
  check_invalid(forward_kinematics(arm, bad_base, Eigen::Matrix<S, 3, 1>::Zero()));
  // joint-count mismatch at run time (dynamic-size input); a fixed-size mismatch does not compile
  check_invalid(forward_kinematics(arm, SE3<S>(), Eigen::Matrix<S, Eigen::Dynamic, 1>::Zero(2)));
  const auto good = forward_kinematics(arm, SE3<S>(), Eigen::Matrix<S, Eigen::Dynamic, 1>::Zero(3));
  CHECK(good.valid);
  const auto t = end_effector_twist(good, Vector3<S>::Zero(), Vector3<S>(nan, S(0), S(0)),
                                    Eigen::Matrix<S, 3, 1>::Zero());
  CHECK_FALSE(t.valid);
  CHECK(t.v_WE == Vector3<S>::Zero());
}

TEMPLATE_TEST_CASE("kinematics does not allocate", "[fk]", float, double) {
  using S = TestType;
  const ArmModel<S, 3> arm = default_arm<S>();
  const SE3<S> T_WB(aeromanip_test::random_quaternion<S>(), Vector3<S>(S(1), S(2), S(3)));
  const Eigen::Matrix<S, 3, 1> q(S(0.1), S(0.2), S(0.3));
  aeromanip_test::AllocationGuard guard;
  const auto f = forward_kinematics(arm, T_WB, q);
  const auto J = end_effector_jacobians(f);
  const auto t = end_effector_twist(f, Vector3<S>::Ones(), Vector3<S>::Ones(), q);
  CHECK(guard.count() == 0);
  CHECK(J.valid);
  CHECK(t.valid);
}
