#pragma once
// The map between generalised torques in Euler coordinates and body torques, and between body
// rates and Euler rates, as the delay-based estimator controller uses them.
//
// Conventions: ZYX Euler angles rpy = (roll, pitch, yaw) with omega_B = E(rpy) rpy_dot
// (geometry/euler.hpp). The paper's generalised coordinates are eta = [roll, pitch, yaw,
// theta_1..theta_N] (Section "Inner-Loop Controller", eq. dyn_true). Virtual work: tau_B .
// omega_B = tau_B . E rpy_dot = (E^T tau_B) . rpy_dot, so the generalised torque is tau_eta =
// E^T tau_B and tau_B = E^-T tau_eta. det E = cos(pitch): the map is singular at pitch = +-pi/2,
// where we evaluate E at the pitch clamped to |cos(pitch)| >= kEulerTorqueMinCosPitch and flag
// `degenerate` (outside the flight envelope: Mellinger's tilt limit keeps references far from
// it). No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// |cos(pitch)| below which the Euler torque map is evaluated at a clamped pitch.
template <typename Scalar>
constexpr Scalar kEulerTorqueMinCosPitch = Scalar(0.1);

/// Pitch clamped so that |cos(pitch)| >= kEulerTorqueMinCosPitch (NaN passes through).
template <typename Scalar>
inline Scalar clamp_pitch_for_euler_map(Scalar pitch, bool* clamped) {
  using std::abs;
  using std::acos;
  using std::cos;
  *clamped = false;
  if (abs(cos(pitch)) < kEulerTorqueMinCosPitch<Scalar>) {
    const Scalar lim = acos(kEulerTorqueMinCosPitch<Scalar>);
    *clamped = true;
    return pitch > Scalar(0) ? lim : -lim;
  }
  return pitch;
}

/// E(rpy) evaluated once (four trig calls) for the three maps a controller step needs, with the
/// pitch clamped near gimbal lock (degenerate = true there; see the header comment).
template <typename Scalar>
struct EulerMap {
  /** @var EulerMap::sr
      sin(roll). */
  /** @var EulerMap::cp
      cos(pitch), of the clamped pitch (|cp| >= kEulerTorqueMinCosPitch). */
  /** @var EulerMap::sp
      sin(pitch), of the clamped pitch. */
  /// cos(roll). The default-constructed map is E at rpy = 0 (identity).
  Scalar cr = Scalar(1), sr = Scalar(0), cp = Scalar(1), sp = Scalar(0);
  /// True when |cos(pitch)| < kEulerTorqueMinCosPitch: the pitch was clamped to
  /// +-acos(kEulerTorqueMinCosPitch).
  bool degenerate = false;

  EulerMap() = default;
  /// Evaluates the trigonometric terms of E at rpy = (roll, pitch, yaw) [rad]; the map does not
  /// depend on yaw.
  explicit EulerMap(const Vector3<Scalar>& rpy) {
    using std::cos;
    using std::sin;
    const Scalar pitch = clamp_pitch_for_euler_map(rpy(1), &degenerate);
    cr = cos(rpy(0));
    sr = sin(rpy(0));
    cp = cos(pitch);
    sp = sin(pitch);
  }
  /// rpy_dot = E^-1 omega_B.
  Vector3<Scalar> euler_rates(const Vector3<Scalar>& w) const {
    const Scalar yaw_rate = (sr * w(1) + cr * w(2)) / cp;
    return Vector3<Scalar>(w(0) + sp * yaw_rate, cr * w(1) - sr * w(2), yaw_rate);
  }
  /// tau_eta = E^T tau_B, E^T = [1 0 0; 0 cr -sr; -sp sr*cp cr*cp].
  Vector3<Scalar> euler_torque(const Vector3<Scalar>& t) const {
    return Vector3<Scalar>(t(0), cr * t(1) - sr * t(2), -sp * t(0) + cp * (sr * t(1) + cr * t(2)));
  }
  /// tau_B = E^-T tau_eta, solving E^T x = tau_eta in closed form:
  /// x0 = t0; cr x1 - sr x2 = t1; sr x1 + cr x2 = (t2 + sp x0) / cp.
  Vector3<Scalar> body_torque(const Vector3<Scalar>& t) const {
    const Scalar s = (t(2) + sp * t(0)) / cp;
    return Vector3<Scalar>(t(0), cr * t(1) + sr * s, -sr * t(1) + cr * s);
  }
};

/// Generalised torque in Euler coordinates from a body torque: tau_eta = E(rpy)^T tau_B
/// (exact, no clamp: E^T is defined everywhere).
template <typename Scalar>
inline Vector3<Scalar> euler_torque_from_body_torque(const Vector3<Scalar>& rpy,
                                                     const Vector3<Scalar>& tau_B) {
  return euler_rates_to_body_rates_matrix(rpy).transpose() * tau_B;
}

/// Body torque from a generalised Euler torque, tau_B = E(rpy)^-T tau_eta, with E evaluated at
/// the clamped pitch near gimbal lock (degenerate = true there).
template <typename Scalar>
struct BodyTorque {
  /// Body torque [N m] in {B}.
  Vector3<Scalar> tau_B;
  /// E was evaluated at the clamped pitch.
  bool degenerate;
};
/// tau_B = E(rpy)^-T tau_eta at the attitude rpy [rad] (see BodyTorque).
template <typename Scalar>
inline BodyTorque<Scalar> body_torque_from_euler_torque(const Vector3<Scalar>& rpy,
                                                        const Vector3<Scalar>& tau_eta) {
  const EulerMap<Scalar> m(rpy);
  return {m.body_torque(tau_eta), m.degenerate};
}

/// Euler rates from body rates with the same clamp (rpy_dot = E^-1 omega_B).
template <typename Scalar>
inline Vector3<Scalar> euler_rates_from_body_rates_clamped(const Vector3<Scalar>& rpy,
                                                           const Vector3<Scalar>& omega_B,
                                                           bool* degenerate) {
  const EulerMap<Scalar> m(rpy);
  *degenerate = m.degenerate;
  return m.euler_rates(omega_B);
}

}  // namespace aeromanip
