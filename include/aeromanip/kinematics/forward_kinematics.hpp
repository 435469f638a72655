#pragma once
// Forward kinematics of the base + arm: world poses of every link frame and of the gripper
// centre {E}, the end-effector twist from the base twist and the joint rates, and the geometric
// Jacobians.
//
// Frames and ordering (docs/conventions.md): T_WB is the base pose in the world; the base twist
// is (v_WB expressed in {W}, omega_B expressed in {B}) as a flight controller measures it. The
// end-effector twist is (v_WE, omega_WE), both expressed in {W}: v_WE is the velocity of the
// origin of {E}. Jacobians are named J_out_in:
//   [v_WE; omega_WE] = J_E_q * q_dot + J_E_base * [v_WB; omega_B].
//
// Bad input: q has N rows by construction when it is a fixed-size vector (a mismatch is a
// compile-time error); a dynamic-size vector with the wrong length, or any non-finite input,
// gives a result with valid = false in which every frame is the identity and every Jacobian and
// velocity is zero.

#include <Eigen/Core>
#include <array>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"

namespace aeromanip {

/// Poses of every frame of the chain for one configuration.
template <typename Scalar, int N>
struct ArmFrames {
  std::array<SE3<Scalar>, static_cast<std::size_t>(N)> T_W_link;    ///< link frames {L_i} in {W}
  std::array<Vector3<Scalar>, static_cast<std::size_t>(N)> axis_W;  ///< joint axes in {W}
  SE3<Scalar> T_WB;    ///< base pose (copied from the input)
  SE3<Scalar> T_WE;    ///< gripper centre in {W}
  bool valid = false;  ///< false for non-finite or wrongly sized input (see the header comment)
};

namespace detail {
// Keeps a parameter out of template deduction so Eigen expressions convert implicitly.
template <typename T>
struct NonDeduced {
  using type = T;
};

template <typename Derived, int N>
constexpr void check_joint_vector_size() {
  static_assert(Derived::RowsAtCompileTime == Eigen::Dynamic || Derived::RowsAtCompileTime == N,
                "joint vector length must equal the arm's joint count N");
  static_assert(Derived::ColsAtCompileTime == Eigen::Dynamic || Derived::ColsAtCompileTime == 1,
                "joint vector must be a column vector");
}
}  // namespace detail

/// Forward kinematics from base pose and joint angles.
template <typename Scalar, int N, typename Derived>
inline ArmFrames<Scalar, N> forward_kinematics(const ArmModel<Scalar, N>& model,
                                               const SE3<Scalar>& T_WB,
                                               const Eigen::MatrixBase<Derived>& q) {
  detail::check_joint_vector_size<Derived, N>();
  ArmFrames<Scalar, N> out;
  if (q.rows() != N || q.cols() != 1 || !q.allFinite() || !T_WB.is_finite()) {
    for (auto& a : out.axis_W) a.setZero();
    return out;
  }
  SE3<Scalar> T = T_WB * model.T_B_mount;
  for (int i = 0; i < N; ++i) {
    const auto& j = model.joints[static_cast<std::size_t>(i)];
    T = T * j.T_parent_joint;
    T = T * SE3<Scalar>(rotation_about_axis(j.axis, Scalar(q(i))), Vector3<Scalar>::Zero());
    out.T_W_link[static_cast<std::size_t>(i)] = T;
    out.axis_W[static_cast<std::size_t>(i)] = T.rotation() * j.axis;
  }
  out.T_WB = T_WB;
  out.T_WE = T * model.T_last_E;
  out.valid = true;
  return out;
}

/// Geometric Jacobians of the gripper centre {E}, see the header comment for the ordering.
template <typename Scalar, int N>
struct EndEffectorJacobians {
  Eigen::Matrix<Scalar, 6, N> J_E_q;     ///< d[v_WE; omega_WE] / d q_dot
  Eigen::Matrix<Scalar, 6, 6> J_E_base;  ///< d[v_WE; omega_WE] / d[v_WB; omega_B]
  bool valid = false;                    ///< false when the frames were not valid
};

/// Jacobians from a forward-kinematics result.
template <typename Scalar, int N>
inline EndEffectorJacobians<Scalar, N> end_effector_jacobians(const ArmFrames<Scalar, N>& f) {
  EndEffectorJacobians<Scalar, N> J;
  J.J_E_q.setZero();
  J.J_E_base.setZero();
  if (!f.valid) return J;
  const Vector3<Scalar> p_E = f.T_WE.translation();
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3<Scalar>& a = f.axis_W[k];
    J.J_E_q.template block<3, 1>(0, i) = a.cross(p_E - f.T_W_link[k].translation());
    J.J_E_q.template block<3, 1>(3, i) = a;
  }
  const Matrix3<Scalar>& R_WB = f.T_WB.rotation();
  J.J_E_base.template topLeftCorner<3, 3>().setIdentity();
  J.J_E_base.template topRightCorner<3, 3>() = -hat(p_E - f.T_WB.translation()) * R_WB;
  J.J_E_base.template bottomRightCorner<3, 3>() = R_WB;
  J.valid = true;
  return J;
}

/// End-effector twist in {W}.
template <typename Scalar>
struct EndEffectorTwist {
  Vector3<Scalar> v_WE;      ///< velocity of the origin of {E}, in {W}
  Vector3<Scalar> omega_WE;  ///< angular velocity of {E}, in {W}
  bool valid = false;        ///< false for invalid frames or non-finite input
};

/// End-effector velocity from the base twist (v_WB in {W}, omega_B in {B}) and joint rates.
template <typename Scalar, int N, typename Derived>
inline EndEffectorTwist<Scalar> end_effector_twist(
    const ArmFrames<Scalar, N>& f, const typename detail::NonDeduced<Vector3<Scalar>>::type& v_WB,
    const typename detail::NonDeduced<Vector3<Scalar>>::type& omega_B,
    const Eigen::MatrixBase<Derived>& q_dot) {
  detail::check_joint_vector_size<Derived, N>();
  EndEffectorTwist<Scalar> t;
  t.v_WE.setZero();
  t.omega_WE.setZero();
  if (!f.valid || q_dot.rows() != N || !q_dot.allFinite() || !v_WB.allFinite() ||
      !omega_B.allFinite())
    return t;
  const Vector3<Scalar> omega_W = f.T_WB.rotation() * omega_B;
  t.omega_WE = omega_W;
  t.v_WE = v_WB + omega_W.cross(f.T_WE.translation() - f.T_WB.translation());
  for (int i = 0; i < N; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Vector3<Scalar> w = f.axis_W[k] * Scalar(q_dot(i));
    t.omega_WE += w;
    t.v_WE += w.cross(f.T_WE.translation() - f.T_W_link[k].translation());
  }
  t.valid = true;
  return t;
}

}  // namespace aeromanip
