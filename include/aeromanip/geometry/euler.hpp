#pragma once
// ZYX (yaw-pitch-roll) Euler angles, the paper's (phi, theta, psi) = Euler(R_WB), and the maps
// between Euler-angle rates and body rates.
//
// Convention: rpy = (roll phi, pitch theta, yaw psi), R = Rz(psi) * Ry(theta) * Rx(phi), body
// angular velocity omega_B = E(phi, theta) * d/dt(rpy) with
//   E = [1, 0, -s_th; 0, c_ph, s_ph c_th; 0, -s_ph, c_ph c_th].
// Ranges returned by euler_zyx_from_rotation: roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2].
//
// Behaviour at pitch = +-pi/2 (gimbal lock): only yaw - roll (pitch = +pi/2) or yaw + roll
// (pitch = -pi/2) is defined. The extraction computes that combination from the well-conditioned
// entries of R and roll from atan2(R21, R22), so R is always reproduced to round-off; when
// |(R21, R22)| is below 8 epsilon (exactly at the lock) roll is set to 0 and yaw carries the whole
// rotation about the vertical. E(phi, theta) is singular there: body_rates_to_euler_rates reports
// valid = false when |cos(pitch)| < euler_singularity_threshold().

#include <Eigen/Core>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// Wrap an angle to (-pi, pi]. Non-finite input is returned unchanged.
template <typename Scalar>
inline Scalar wrap_angle(Scalar a) {
  using std::remainder;
  const Scalar two_pi = Scalar(2) * kPi<Scalar>;
  if (!is_finite(a)) return a;
  Scalar r = remainder(a, two_pi);  // in [-pi, pi]
  if (r <= -kPi<Scalar>) r += two_pi;
  return r;
}

/// R = Rz(yaw) Ry(pitch) Rx(roll) from rpy = (roll, pitch, yaw).
template <typename Derived>
inline Matrix3<typename Derived::Scalar> rotation_from_euler_zyx(
    const Eigen::MatrixBase<Derived>& rpy) {
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  const Scalar cr = cos(rpy(0)), sr = sin(rpy(0));
  const Scalar cp = cos(rpy(1)), sp = sin(rpy(1));
  const Scalar cy = cos(rpy(2)), sy = sin(rpy(2));
  Matrix3<Scalar> R;
  R << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return R;
}

/// (roll, pitch, yaw) of a rotation matrix; see the header comment for the gimbal-lock rule.
template <typename Derived>
inline Vector3<typename Derived::Scalar> euler_zyx_from_rotation(
    const Eigen::MatrixBase<Derived>& R) {
  using Scalar = typename Derived::Scalar;
  using std::atan2;
  using std::sqrt;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar pitch = atan2(-R(2, 0), sqrt(R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0)));
  const Scalar n_roll = sqrt(R(2, 1) * R(2, 1) + R(2, 2) * R(2, 2));  // = cos(pitch)
  const Scalar roll = (n_roll < Scalar(8) * eps) ? Scalar(0) : atan2(R(2, 1), R(2, 2));
  Scalar yaw;
  if (R(2, 0) <= Scalar(0)) {
    // sin(pitch) >= 0: yaw - roll = atan2(R12 - R01, R11 + R02), both scaled by 1 + sin(pitch) >= 1
    yaw = roll + atan2(R(1, 2) - R(0, 1), R(1, 1) + R(0, 2));
  } else {
    // sin(pitch) < 0: yaw + roll = atan2(-(R12 + R01), R11 - R02), scaled by 1 - sin(pitch) > 1
    yaw = atan2(-(R(1, 2) + R(0, 1)), R(1, 1) - R(0, 2)) - roll;
  }
  return Vector3<Scalar>(roll, pitch, wrap_angle(yaw));
}

/// |cos(pitch)| below which the Euler-rate map is treated as singular.
template <typename Scalar>
inline Scalar euler_singularity_threshold() {
  return Scalar(1e-3);
}

/// E(roll, pitch) such that omega_B = E * rpy_dot.
template <typename Derived>
inline Matrix3<typename Derived::Scalar> euler_rates_to_body_rates_matrix(
    const Eigen::MatrixBase<Derived>& rpy) {
  using Scalar = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  const Scalar cr = cos(rpy(0)), sr = sin(rpy(0));
  const Scalar cp = cos(rpy(1)), sp = sin(rpy(1));
  Matrix3<Scalar> E;
  E << Scalar(1), Scalar(0), -sp,  //
      Scalar(0), cr, sr * cp,      //
      Scalar(0), -sr, cr * cp;
  return E;
}

/// Time derivative of E(roll, pitch) along rpy_dot, so that
/// d/dt omega_B = E * rpy_ddot + E_dot * rpy_dot.
template <typename DerivedA, typename DerivedB>
inline Matrix3<typename DerivedA::Scalar> euler_rates_to_body_rates_matrix_dot(
    const Eigen::MatrixBase<DerivedA>& rpy, const Eigen::MatrixBase<DerivedB>& rpy_dot) {
  using Scalar = typename DerivedA::Scalar;
  using std::cos;
  using std::sin;
  const Scalar cr = cos(rpy(0)), sr = sin(rpy(0));
  const Scalar cp = cos(rpy(1)), sp = sin(rpy(1));
  const Scalar dr = rpy_dot(0), dp = rpy_dot(1);
  Matrix3<Scalar> Ed;
  Ed << Scalar(0), Scalar(0), -cp * dp,                  //
      Scalar(0), -sr * dr, cr * cp * dr - sr * sp * dp,  //
      Scalar(0), -cr * dr, -sr * cp * dr - cr * sp * dp;
  return Ed;
}

/// Euler rates from body rates, with a validity flag.
template <typename Scalar>
struct EulerRates {
  Vector3<Scalar> rpy_dot;  ///< (roll, pitch, yaw) rates [rad/s]
  bool valid;  ///< false at (near) gimbal lock or for non-finite input; rpy_dot is then zero
};

/// rpy_dot = E^-1(roll, pitch) omega_B. Invalid (zero rates) when |cos(pitch)| is below
/// euler_singularity_threshold() or any input is non-finite.
template <typename DerivedA, typename DerivedB>
inline EulerRates<typename DerivedA::Scalar> body_rates_to_euler_rates(
    const Eigen::MatrixBase<DerivedA>& rpy, const Eigen::MatrixBase<DerivedB>& omega_B) {
  using Scalar = typename DerivedA::Scalar;
  using std::abs;
  using std::cos;
  using std::sin;
  const Scalar cr = cos(rpy(0)), sr = sin(rpy(0));
  const Scalar cp = cos(rpy(1)), sp = sin(rpy(1));
  if (!rpy.allFinite() || !omega_B.allFinite() ||
      !(abs(cp) >= euler_singularity_threshold<Scalar>())) {
    return {Vector3<Scalar>::Zero(), false};
  }
  const Scalar p = omega_B(0), q = omega_B(1), r = omega_B(2);
  const Scalar yaw_rate = (sr * q + cr * r) / cp;
  return {Vector3<Scalar>(p + sp * yaw_rate, cr * q - sr * r, yaw_rate), true};
}

}  // namespace aeromanip
