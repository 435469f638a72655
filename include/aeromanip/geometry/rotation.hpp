#pragma once
// Quaternion and rotation-matrix utilities: safe normalisation, the geodesic angle used by the
// paper's orientation reward, and the 6-number / 9-number vectorisations used in the observation.
//
// Conventions (docs/conventions.md): Eigen::Quaternion, constructed as (w, x, y, z), stored
// (x, y, z, w); Hamilton product; q_AB rotates {B} coordinates into {A} like R_AB.
// Vectorisation is column-major, as the paper writes R(:, 0:2): rotation_to_6d(R) =
// [R(0,0), R(1,0), R(2,0), R(0,1), R(1,1), R(2,1)], rotation_to_9d(R) = all three columns.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

template <typename Scalar>
using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
template <typename Scalar>
using Vector9 = Eigen::Matrix<Scalar, 9, 1>;

/// Result of a checked normalisation: `valid` is false (and q the identity) for a zero, tiny or
/// non-finite input.
template <typename Scalar>
struct NormalizedQuaternion {
  Quaternion<Scalar> q;  ///< the unit quaternion (identity when not valid)
  bool valid;            ///< false for a zero, tiny or non-finite input
};

/// Normalise a quaternion, rejecting zero / near-zero (norm^2 below epsilon) and non-finite
/// input: those give the identity with valid = false. The sign is made canonical (w >= 0).
template <typename Scalar>
inline NormalizedQuaternion<Scalar> normalize_quaternion(const Quaternion<Scalar>& q) {
  using std::sqrt;
  const Scalar n2 = q.coeffs().squaredNorm();
  if (!is_finite(n2) || !(n2 > std::numeric_limits<Scalar>::epsilon())) {
    return {Quaternion<Scalar>::Identity(), false};
  }
  Quaternion<Scalar> out(q.coeffs() / sqrt(n2));
  if (out.w() < Scalar(0)) out.coeffs() = -out.coeffs();
  return {out, true};
}

/// Geodesic angle between two unit quaternions, 2 acos(|q1 . q2|) in [0, pi] (the paper's
/// orientation error). Evaluated as 2 atan2(|vec(q1^* q2)|, |w(q1^* q2)|), which equals the
/// acos form but keeps full relative accuracy for tiny angles where acos(1 - x) loses half the
/// digits. Inputs need not be normalised (the ratio is scale-invariant). A non-finite input gives
/// NaN; a zero quaternion gives 0 (atan2(0, 0)): validate inputs with normalize_quaternion().
template <typename Scalar>
inline Scalar geodesic_angle(const Quaternion<Scalar>& q1, const Quaternion<Scalar>& q2) {
  using std::abs;
  using std::atan2;
  const Quaternion<Scalar> d = q1.conjugate() * q2;
  return Scalar(2) * atan2(d.vec().norm(), abs(d.w()));
}

/// Geodesic angle between two rotation matrices (angle of R1^T R2), in [0, pi].
template <typename Scalar>
inline Scalar geodesic_angle(const Matrix3<Scalar>& R1, const Matrix3<Scalar>& R2) {
  return so3_log(Matrix3<Scalar>(R1.transpose() * R2)).norm();
}

/// The paper's 6-number rotation representation vec(R(:, 0:2)): the first two columns,
/// column-major.
template <typename Derived>
inline Vector6<typename Derived::Scalar> rotation_to_6d(const Eigen::MatrixBase<Derived>& R) {
  Vector6<typename Derived::Scalar> out;
  out << R.col(0), R.col(1);
  return out;
}

/// Full column-major vectorisation of a 3x3 matrix (used for R_E^T R_G in the observation).
template <typename Derived>
inline Vector9<typename Derived::Scalar> rotation_to_9d(const Eigen::MatrixBase<Derived>& R) {
  Vector9<typename Derived::Scalar> out;
  out << R.col(0), R.col(1), R.col(2);
  return out;
}

/// Result of rotation_from_6d: `valid` is false when the two columns are (near) parallel, zero
/// or non-finite; R is then the identity.
template <typename Scalar>
struct RotationFrom6d {
  Matrix3<Scalar> R;  ///< the rotation (identity when not valid)
  bool valid;         ///< false for degenerate or non-finite input
};

/// Inverse of rotation_to_6d by Gram-Schmidt (Zhou et al. 2019): b1 = a1/|a1|,
/// b2 = normalised a2 - (b1.a2) b1, b3 = b1 x b2. Exact inverse for a rotation's columns.
template <typename Derived>
inline RotationFrom6d<typename Derived::Scalar> rotation_from_6d(
    const Eigen::MatrixBase<Derived>& v) {
  using Scalar = typename Derived::Scalar;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Vector3<Scalar> a1 = v.template head<3>();
  const Vector3<Scalar> a2 = v.template tail<3>();
  const Scalar n1 = a1.norm();
  if (!v.allFinite() || !(n1 > eps)) return {Matrix3<Scalar>::Identity(), false};
  const Vector3<Scalar> b1 = a1 / n1;
  const Vector3<Scalar> u2 = a2 - b1.dot(a2) * b1;
  const Scalar n2 = u2.norm();
  if (!(n2 > Scalar(1e3) * eps * (a2.norm() + eps))) return {Matrix3<Scalar>::Identity(), false};
  const Vector3<Scalar> b2 = u2 / n2;
  Matrix3<Scalar> R;
  R << b1, b2, b1.cross(b2);
  return {R, true};
}

/// Project a near-rotation matrix to SO(3) (through a normalised quaternion). Non-finite input
/// gives the identity with valid = false.
template <typename Scalar>
inline RotationFrom6d<Scalar> orthonormalize(const Matrix3<Scalar>& M) {
  if (!M.allFinite()) return {Matrix3<Scalar>::Identity(), false};
  const auto n = normalize_quaternion(Quaternion<Scalar>(M));
  return {n.q.toRotationMatrix(), n.valid};
}

}  // namespace aeromanip
