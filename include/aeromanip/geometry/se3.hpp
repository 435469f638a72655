#pragma once
// SE(3) rigid transforms: composition, inverse, action on points, exp/log, adjoint, pose error.
//
// Convention: T_AB = (R_AB, p_AB) maps {B} coordinates to {A}: x_A = R_AB x_B + p_AB, so
// T_AC = T_AB * T_BC. Tangent vectors (twists) are ordered (rho, phi): translational part first,
// rotational part second; exp([rho; phi]) = (Exp(phi), Jl(phi) rho) (Sola et al. 2018, eq. 172).
// The rotation is stored as a matrix (forward kinematics chains many products).

#include <Eigen/Core>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

template <typename Scalar>
using Matrix6 = Eigen::Matrix<Scalar, 6, 6>;

/// A rigid transform T_AB (rotation R_AB, translation p_AB).
template <typename Scalar>
class SE3 {
 public:
  using Vec3 = Vector3<Scalar>;     ///< 3-vector
  using Mat3 = Matrix3<Scalar>;     ///< 3x3 matrix
  using Tangent = Vector6<Scalar>;  ///< twist (v; omega), the tangent-space vector

  /// The identity transform.
  SE3() : R_(Mat3::Identity()), p_(Vec3::Zero()) {}
  /// From a rotation matrix R_AB (not checked) and a translation p_AB.
  SE3(const Mat3& R, const Vec3& p) : R_(R), p_(p) {}
  /// From a unit quaternion q_AB and a translation p_AB.
  SE3(const Quaternion<Scalar>& q, const Vec3& p) : R_(q.toRotationMatrix()), p_(p) {}

  /// The identity transform.
  static SE3 identity() { return SE3(); }

  /// R_AB.
  const Mat3& rotation() const { return R_; }
  /// p_AB.
  const Vec3& translation() const { return p_; }
  /// R_AB, writable.
  Mat3& rotation() { return R_; }
  /// p_AB, writable.
  Vec3& translation() { return p_; }
  /// R_AB as a quaternion.
  Quaternion<Scalar> quaternion() const { return Quaternion<Scalar>(R_); }

  /// Composition: (T_AB * T_BC) = T_AC.
  SE3 operator*(const SE3& other) const { return SE3(R_ * other.R_, R_ * other.p_ + p_); }

  /// Inverse: T_BA from T_AB.
  SE3 inverse() const {
    const Mat3 Rt = R_.transpose();
    return SE3(Rt, -(Rt * p_));
  }

  /// Action on a point: x_A = T_AB * x_B.
  Vec3 operator*(const Vec3& x) const { return R_ * x + p_; }

  /// Rotation only (for free vectors).
  Vec3 rotate(const Vec3& v) const { return R_ * v; }

  /// 4x4 homogeneous matrix.
  Eigen::Matrix<Scalar, 4, 4> matrix() const {
    Eigen::Matrix<Scalar, 4, 4> M = Eigen::Matrix<Scalar, 4, 4>::Identity();
    M.template topLeftCorner<3, 3>() = R_;
    M.template topRightCorner<3, 1>() = p_;
    return M;
  }

  /// Adjoint: Ad(T) maps a twist in {B} to {A}, for the (rho, phi) ordering:
  /// Ad = [R, hat(p) R; 0, R].
  Matrix6<Scalar> adjoint() const {
    Matrix6<Scalar> A;
    A.template topLeftCorner<3, 3>() = R_;
    A.template topRightCorner<3, 3>() = hat(p_) * R_;
    A.template bottomLeftCorner<3, 3>().setZero();
    A.template bottomRightCorner<3, 3>() = R_;
    return A;
  }

  /// Exponential map from a twist (rho, phi).
  static SE3 exp(const Tangent& xi) {
    const Vec3 rho = xi.template head<3>();
    const Vec3 phi = xi.template tail<3>();
    return SE3(so3_exp(phi), so3_left_jacobian(phi) * rho);
  }

  /// Logarithm map to a twist (rho, phi), angle of phi in [0, pi].
  Tangent log() const {
    const Vec3 phi = so3_log(R_);
    Tangent xi;
    xi << so3_left_jacobian_inverse(phi) * p_, phi;
    return xi;
  }

  /// True when all entries are finite.
  bool is_finite() const { return R_.allFinite() && p_.allFinite(); }

  template <typename Other>
  /// The same transform in another scalar type.
  SE3<Other> cast() const {
    return SE3<Other>(R_.template cast<Other>(), p_.template cast<Other>());
  }

 private:
  Mat3 R_;
  Vec3 p_;
};

using SE3f = SE3<float>;
using SE3d = SE3<double>;

/// Error between a current pose and a goal pose, both in the same frame {W}.
template <typename Scalar>
struct PoseError {
  Vector3<Scalar> position;  ///< p_goal - p_current, in {W}
  Vector3<Scalar> rotation;  ///< Log(R_current^T R_goal), in the current frame
  Scalar position_norm;      ///< |position| [m]
  Scalar angle;              ///< geodesic angle [rad], = |rotation|, in [0, pi]
};

/// Pose error from current T_WC to goal T_WG (position difference in {W}, rotation error in {C}).
template <typename Scalar>
inline PoseError<Scalar> pose_error(const SE3<Scalar>& T_WC, const SE3<Scalar>& T_WG) {
  PoseError<Scalar> e;
  e.position = T_WG.translation() - T_WC.translation();
  e.rotation = so3_log(Matrix3<Scalar>(T_WC.rotation().transpose() * T_WG.rotation()));
  e.position_norm = e.position.norm();
  e.angle = e.rotation.norm();
  return e;
}

}  // namespace aeromanip
