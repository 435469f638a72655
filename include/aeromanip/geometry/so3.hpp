#pragma once
// SO(3) tools: hat/vee, exponential and logarithm maps, left/right Jacobians.
//
// Conventions (docs/conventions.md): rotation matrices act on column vectors; R_AB maps
// coordinates in {B} to coordinates in {A} (v_A = R_AB * v_B). Rotation vectors phi = angle * axis
// with angle in [0, pi]. Right Jacobian Jr(phi): Exp(phi + d) ~= Exp(phi) * Exp(Jr(phi) d);
// left Jacobian Jl(phi) = Jr(-phi): Exp(phi + d) ~= Exp(Jl(phi) d) * Exp(phi)
// (Sola, Deray, Atchuthan 2018, "A micro Lie theory", eqs. 143-146).
//
// Numerics: every closed form has a Taylor branch below small_angle_threshold(); log() goes
// through a unit quaternion (Shepperd's method inside Eigen) and atan2, so it is accurate near 0
// and near pi. Non-finite input gives a non-finite output; callers check the result with
// Eigen's .allFinite().

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aeromanip/core/config.hpp"

namespace aeromanip {

template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
template <typename Scalar>
using Quaternion = Eigen::Quaternion<Scalar>;

/// Skew-symmetric matrix such that hat(w) * v = w x v.
template <typename Derived>
inline Matrix3<typename Derived::Scalar> hat(const Eigen::MatrixBase<Derived>& w) {
  using Scalar = typename Derived::Scalar;
  Matrix3<Scalar> W;
  W << Scalar(0), -w(2), w(1),  //
      w(2), Scalar(0), -w(0),   //
      -w(1), w(0), Scalar(0);
  return W;
}

/// Inverse of hat(): reads the skew part of W (the antisymmetric average, so a slightly
/// non-skew input is projected rather than read from one triangle only).
template <typename Derived>
inline Vector3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& W) {
  using Scalar = typename Derived::Scalar;
  const Scalar h = Scalar(0.5);
  return Vector3<Scalar>(h * (W(2, 1) - W(1, 2)), h * (W(0, 2) - W(2, 0)), h * (W(1, 0) - W(0, 1)));
}

namespace detail {
// Coefficients of Rodrigues' formula, with Taylor branches:
//   a = sin(t)/t, b = (1 - cos t)/t^2, c = (t - sin t)/t^3.
template <typename Scalar>
struct RodriguesCoeffs {
  Scalar a, b, c;
};

// Squared angle below which Taylor series replace the closed forms: t^2 = (5040 eps)^(1/4), about
// 1e-3 in double and 0.16 in float. The series keep four terms, so their truncation error
// (t^8 / 362880 for a, smaller for b and c) is below epsilon there; above it, a and b have no
// cancellation (b = 2 sin^2(t/2) / t^2) and c's cancellation error eps / t^2 is multiplied by
// |W^2| = t^2 wherever c is used, i.e. stays at round-off.
template <typename Scalar>
inline Scalar series_threshold_sq() {
  using std::sqrt;
  return sqrt(sqrt(Scalar(5040) * std::numeric_limits<Scalar>::epsilon()));
}

template <typename Scalar>
inline RodriguesCoeffs<Scalar> rodrigues_coeffs(Scalar theta_sq) {
  using std::sin;
  using std::sqrt;
  const Scalar t2 = theta_sq;
  if (t2 < series_threshold_sq<Scalar>()) {
    const Scalar t4 = t2 * t2, t6 = t4 * t2;
    return {Scalar(1) - t2 / Scalar(6) + t4 / Scalar(120) - t6 / Scalar(5040),
            Scalar(0.5) - t2 / Scalar(24) + t4 / Scalar(720) - t6 / Scalar(40320),
            Scalar(1) / Scalar(6) - t2 / Scalar(120) + t4 / Scalar(5040) - t6 / Scalar(362880)};
  }
  const Scalar t = sqrt(t2);
  const Scalar s = sin(t);
  const Scalar sh = sin(Scalar(0.5) * t) / (Scalar(0.5) * t);
  return {s / t, Scalar(0.5) * sh * sh, (t - s) / (t2 * t)};
}
}  // namespace detail

/// Exponential map so(3) -> SO(3) (Rodrigues).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> so3_exp(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const auto k = detail::rodrigues_coeffs<Scalar>(phi.squaredNorm());
  const Matrix3<Scalar> W = hat(phi);
  return Matrix3<Scalar>::Identity() + k.a * W + k.b * W * W;
}

/// Exponential map to a unit quaternion (w >= 0 for angles <= pi).
template <typename Derived>
inline Quaternion<typename Derived::Scalar> so3_exp_quat(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Scalar t2 = phi.squaredNorm();
  const Scalar eps = small_angle_threshold<Scalar>();
  Scalar w, s;  // q = (cos(t/2), sin(t/2)/t * phi)
  if (t2 < eps * eps * Scalar(100)) {
    w = Scalar(1) - t2 / Scalar(8);
    s = Scalar(0.5) - t2 / Scalar(48);
  } else {
    const Scalar t = sqrt(t2);
    w = cos(Scalar(0.5) * t);
    s = sin(Scalar(0.5) * t) / t;
  }
  return Quaternion<Scalar>(w, s * phi(0), s * phi(1), s * phi(2));
}

/// Logarithm of a unit quaternion: rotation vector with angle in [0, pi]. q and -q give the
/// same result. The quaternion is not re-normalised here; pass a unit quaternion.
template <typename Scalar>
inline Vector3<Scalar> so3_log_quat(const Quaternion<Scalar>& q_in) {
  using std::atan2;
  using std::sqrt;
  Quaternion<Scalar> q = q_in;
  if (q.w() < Scalar(0)) q.coeffs() = -q.coeffs();
  const Vector3<Scalar> v = q.vec();
  const Scalar n2 = v.squaredNorm();
  const Scalar eps = small_angle_threshold<Scalar>();
  if (n2 < eps * eps * Scalar(100)) {
    // angle = 2 atan(n / w) = 2 n / w (1 - n^2 / (3 w^2) + ...)
    const Scalar w = q.w();
    return (Scalar(2) / w) * (Scalar(1) - n2 / (Scalar(3) * w * w)) * v;
  }
  const Scalar n = sqrt(n2);
  const Scalar angle = Scalar(2) * atan2(n, q.w());
  return (angle / n) * v;
}

/// Logarithm map SO(3) -> so(3), accurate near 0 and near pi. R must be a rotation matrix.
template <typename Derived>
inline Vector3<typename Derived::Scalar> so3_log(const Eigen::MatrixBase<Derived>& R) {
  using Scalar = typename Derived::Scalar;
  Quaternion<Scalar> q{Matrix3<Scalar>(R)};
  q.normalize();
  return so3_log_quat(q);
}

/// Right Jacobian of SO(3): Exp(phi + d) ~= Exp(phi) Exp(Jr(phi) d).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> so3_right_jacobian(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const auto k = detail::rodrigues_coeffs<Scalar>(phi.squaredNorm());
  const Matrix3<Scalar> W = hat(phi);
  return Matrix3<Scalar>::Identity() - k.b * W + k.c * W * W;
}

/// Left Jacobian of SO(3): Exp(phi + d) ~= Exp(Jl(phi) d) Exp(phi). Jl(phi) = Jr(-phi).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> so3_left_jacobian(const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  const auto k = detail::rodrigues_coeffs<Scalar>(phi.squaredNorm());
  const Matrix3<Scalar> W = hat(phi);
  return Matrix3<Scalar>::Identity() + k.b * W + k.c * W * W;
}

/// Inverse of the left Jacobian. Singular at angle = 2 pi (never reached for angles <= pi).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> so3_left_jacobian_inverse(
    const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Scalar t2 = phi.squaredNorm();
  const Matrix3<Scalar> W = hat(phi);
  Scalar d;  // 1/t^2 - (1 + cos t) / (2 t sin t)  =  1/12 + t^2/720 + t^4/30240 + ...
  if (t2 < detail::series_threshold_sq<Scalar>()) {
    d = Scalar(1) / Scalar(12) + t2 / Scalar(720) + t2 * t2 / Scalar(30240);
  } else {
    const Scalar t = sqrt(t2);
    d = Scalar(1) / t2 - (Scalar(1) + cos(t)) / (Scalar(2) * t * sin(t));
  }
  return Matrix3<Scalar>::Identity() - Scalar(0.5) * W + d * W * W;
}

/// Inverse of the right Jacobian: Jr^-1(phi) = Jl^-1(-phi).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> so3_right_jacobian_inverse(
    const Eigen::MatrixBase<Derived>& phi) {
  using Scalar = typename Derived::Scalar;
  return so3_left_jacobian_inverse(Vector3<Scalar>(-phi));
}

/// Rotation about a unit axis by an angle (right-handed).
template <typename Derived, typename Scalar = typename Derived::Scalar>
inline Matrix3<Scalar> rotation_about_axis(const Eigen::MatrixBase<Derived>& unit_axis,
                                           Scalar angle) {
  return so3_exp(Vector3<Scalar>(unit_axis * angle));
}

}  // namespace aeromanip
