#pragma once
// Thrust-vector decomposition and attitude errors of Mellinger & Kumar, "Minimum snap trajectory
// generation and control for quadrotors", ICRA 2011 (the paper's "Control Architecture": the
// policy's desired acceleration a_d and yaw psi_d become R_WB_d and the collective T_d).
//
// Conventions: {W} z up, gravity -g e_z; {B} FLU, thrust along +z_B; R_WB maps {B} to {W}.
// Translational dynamics m a = T R_WB e_z - m g e_z, so the desired thrust vector is
//   f_d = m (a_d + g e_z),  z_B,d = f_d / |f_d|,  T_d = |f_d|                          (M&K eq. 6)
// and R_WB_d = [x_B,d, y_B,d, z_B,d] with x_C = (cos psi_d, sin psi_d, 0),
//   y_B,d = z_B,d x x_C / |z_B,d x x_C|,  x_B,d = y_B,d x z_B,d.                        (M&K eq. 7)
// Then T_d R_WB_d e_z / m - g e_z = a_d to round-off whenever no limit is active.
// Mellinger's own collective is u1 = f_d . R_WB e_z (projected on the CURRENT body axis); it is
// returned as thrust_projected_N() for callers that want it.
//
// Edge cases, handled the way PX4's thrust-setpoint code does (flags in the result):
//  - f_d,z < thrust_min_N (free fall, thrust vector near zero or pointing down): the vertical
//    component is raised to thrust_min_N (min_thrust = true); with no horizontal demand this is
//    a level attitude at minimum collective. Never an inverted attitude.
//  - tilt of f_d above max_tilt_rad: the horizontal part is scaled down keeping the vertical
//    part (altitude priority) and the horizontal direction (tilt_limited = true).
//  - |f_d| > thrust_max_N: T_d clamped, direction kept (saturated = true).
//  - desired yaw aligned with the thrust axis (|z_B,d x x_C| < kYawSingularity; only possible
//    for max_tilt near 90 deg): use y_C = (-sin psi, cos psi, 0) and x_B,d = y_C x z_B,d / |.|,
//    which is well conditioned there because |z x x_C|^2 + |z x y_C|^2 >= 1 (yaw_degenerate).
//  - non-finite input: level attitude at yaw_d (or 0), hover thrust m g, valid = false.
//  - absurdly large finite input (a component above kMaxDecomposedAcceleration, 1e6 m/s^2, far
//    beyond any collective): scaled down to it, direction kept, so that |f_d|^2 cannot overflow
//    (in float it would from |f_d| ~ 1e19 N and give a degenerate attitude); the collective then
//    saturates as for any demand beyond thrust_max_N.
// Attitude errors (M&K eq. 8-9): e_R = 1/2 vee(R_d^T R - R^T R_d), e_omega = omega_B -
// R^T R_d omega_d. All pure functions; no heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/platform.hpp"

namespace aeromanip {

/// Mass and collective-thrust limits of the decomposition. Build them from the platform with
/// mellinger_params_from_platform(); the defaults are those of the default platform.
template <typename Scalar>
struct MellingerParams {
  /// Mass the thrust is computed for [kg], > 0 (the nominal all-up mass, no payload).
  Scalar mass_kg = Scalar(3.0);
  Scalar thrust_min_N = Scalar(2.0);                 ///< collective floor (4 x 0.5 N idle)
  Scalar thrust_max_N = Scalar(64.0);                ///< collective ceiling (4 x 16 N)
  Scalar max_tilt_rad = Scalar(0.7853981633974483);  ///< 45 deg

  /// nullptr when valid, otherwise what is wrong.
  const char* validate() const {
    if (!is_finite(mass_kg) || !(mass_kg > Scalar(0))) return "mellinger: mass_kg must be > 0";
    if (!is_finite(thrust_min_N) || !(thrust_min_N > Scalar(0)))
      return "mellinger: thrust_min_N must be > 0";
    if (!is_finite(thrust_max_N) || !(thrust_max_N > thrust_min_N))
      return "mellinger: thrust_max_N must exceed thrust_min_N";
    if (!is_finite(max_tilt_rad) || !(max_tilt_rad > Scalar(0)) ||
        !(max_tilt_rad < kPi<Scalar> / Scalar(2)))
      return "mellinger: max_tilt_rad must be in (0, pi/2)";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// Mellinger parameters from the platform: the nominal mass (base + arm, no payload: a payload
/// is an unknown the outer loop compensates through a_d) and the collective range of four
/// rotors (4 x thrust_min, 4 x thrust_max). The tilt limit is not a platform property.
template <typename Scalar, int N>
inline MellingerParams<Scalar> mellinger_params_from_platform(
    const PlatformParams<Scalar, N>& p, Scalar max_tilt_rad = Scalar(0.7853981633974483)) noexcept {
  MellingerParams<Scalar> m;
  m.mass_kg = p.total_mass_kg();
  m.thrust_min_N = Scalar(4) * p.rotor.thrust_min_N;
  m.thrust_max_N = Scalar(4) * p.rotor.thrust_max_N;
  m.max_tilt_rad = max_tilt_rad;
  return m;
}

/// Result of mellinger_decompose(): the desired attitude and collective, with the flags of the
/// limits that acted (see the header comment).
template <typename Scalar>
struct ThrustDecomposition {
  /// Desired attitude, body to world; its z column is the limited thrust direction.
  Matrix3<Scalar> R_WB_d = Matrix3<Scalar>::Identity();
  /// Desired collective thrust T_d [N], in [thrust_min_N, thrust_max_N] of the params.
  Scalar thrust_N = Scalar(0);
  Vector3<Scalar> thrust_vector_W_N = Vector3<Scalar>::Zero();  ///< T_d z_B,d (after limits)
  /// False for non-finite input: the result is then a level attitude at yaw_d (0 if yaw_d is not
  /// finite) and hover thrust m g (clamped to the collective range).
  bool valid = true;
  /// The vertical thrust component was raised to thrust_min_N (free fall or downward demand).
  bool min_thrust = false;
  /// The horizontal thrust was scaled down to respect max_tilt_rad (vertical part kept).
  bool tilt_limited = false;
  /// The norm of f_d exceeded thrust_max_N: T_d clamped, direction kept.
  bool saturated = false;
  /// The desired yaw was aligned with the thrust axis: x_B,d was built from y_C instead of x_C.
  bool yaw_degenerate = false;
  /// Mellinger's u1 = f_d . R_WB e_z for the current attitude.
  Scalar thrust_projected_N(const Matrix3<Scalar>& R_WB) const {
    return thrust_vector_W_N.dot(R_WB.col(2));
  }
};

/// Largest acceleration component mellinger_decompose() uses as given [m/s^2]; larger demands are
/// scaled down to it, direction kept (see the header comment).
template <typename Scalar>
constexpr Scalar kMaxDecomposedAcceleration = Scalar(1e6);

/// |z_B,d x x_C| below which the yaw construction switches to y_C.
template <typename Scalar>
constexpr Scalar kYawSingularity = Scalar(1e-2);

/// R_WB_d and T_d from a desired world acceleration [m/s^2] and yaw [rad] (see header).
template <typename Scalar>
inline ThrustDecomposition<Scalar> mellinger_decompose(const Vector3<Scalar>& a_W_d, Scalar yaw_d,
                                                       const MellingerParams<Scalar>& p) noexcept {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using std::tan;
  ThrustDecomposition<Scalar> out;
  const Scalar m = p.mass_kg;
  if (!a_W_d.allFinite() || !is_finite(yaw_d)) {
    const Scalar y = is_finite(yaw_d) ? yaw_d : Scalar(0);
    out.R_WB_d = rotation_about_axis(Vector3<Scalar>::UnitZ(), y);
    out.thrust_N = clamp_finite(m * kGravity<Scalar>, p.thrust_min_N, p.thrust_max_N);
    out.thrust_vector_W_N = out.thrust_N * Vector3<Scalar>::UnitZ();
    out.valid = false;
    return out;
  }
  const Scalar a_max = a_W_d.cwiseAbs().maxCoeff();
  const Vector3<Scalar> a =
      a_max > kMaxDecomposedAcceleration<Scalar>
          ? Vector3<Scalar>(a_W_d * (kMaxDecomposedAcceleration<Scalar> / a_max))
          : a_W_d;
  Vector3<Scalar> f = m * (a + kGravity<Scalar> * Vector3<Scalar>::UnitZ());
  if (!(f.z() >= p.thrust_min_N)) {
    f.z() = p.thrust_min_N;
    out.min_thrust = true;
  }
  const Scalar h = sqrt(f.x() * f.x() + f.y() * f.y());
  const Scalar h_max = f.z() * tan(p.max_tilt_rad);
  if (h > h_max) {
    const Scalar s = h_max / h;
    f.x() *= s;
    f.y() *= s;
    out.tilt_limited = true;
  }
  Scalar T = f.norm();
  const Vector3<Scalar> z_B = f / T;
  if (T > p.thrust_max_N) {
    T = p.thrust_max_N;
    out.saturated = true;
  }
  out.thrust_N = T;
  out.thrust_vector_W_N = T * z_B;

  const Scalar cy = cos(yaw_d), sy = sin(yaw_d);
  const Vector3<Scalar> x_C(cy, sy, Scalar(0));
  Vector3<Scalar> y_B = z_B.cross(x_C);
  Vector3<Scalar> x_B;
  const Scalar ny = y_B.norm();
  if (ny >= kYawSingularity<Scalar>) {
    y_B /= ny;
    x_B = y_B.cross(z_B);
  } else {
    const Vector3<Scalar> y_C(-sy, cy, Scalar(0));
    x_B = y_C.cross(z_B);
    x_B.normalize();  // |y_C x z_B| >= sqrt(1 - ny^2) > 0.99
    y_B = z_B.cross(x_B);
    out.yaw_degenerate = true;
  }
  out.R_WB_d.col(0) = x_B;
  out.R_WB_d.col(1) = y_B;
  out.R_WB_d.col(2) = z_B;
  return out;
}

/// Mellinger & Kumar attitude and rate errors, both in {B} (mellinger_attitude_errors()).
template <typename Scalar>
struct AttitudeErrors {
  Vector3<Scalar> e_R;      ///< 1/2 vee(R_d^T R - R^T R_d), {B}
  Vector3<Scalar> e_omega;  ///< omega_B - R^T R_d omega_d, {B}
};

/// Mellinger & Kumar attitude and rate errors (eq. 8-9 of the ICRA 2011 paper).
template <typename Scalar>
inline AttitudeErrors<Scalar> mellinger_attitude_errors(const Matrix3<Scalar>& R_WB,
                                                        const Matrix3<Scalar>& R_WB_d,
                                                        const Vector3<Scalar>& omega_B,
                                                        const Vector3<Scalar>& omega_B_d) noexcept {
  const Matrix3<Scalar> E = R_WB_d.transpose() * R_WB;
  const Matrix3<Scalar> D = E - E.transpose();
  AttitudeErrors<Scalar> e;
  e.e_R = Scalar(0.5) * Vector3<Scalar>(D(2, 1), D(0, 2), D(1, 0));
  e.e_omega = omega_B - E.transpose() * omega_B_d;
  return e;
}

}  // namespace aeromanip
