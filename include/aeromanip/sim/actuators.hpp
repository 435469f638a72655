#pragma once
// Actuator models of the plant (shared by our plant and the MuJoCo adapter so both engines see
// the same generalised forces):
//  - rotor wrench: thrust T_i along +z_B at rotor_position_B[i], reaction yaw moment
//    rotor_yaw_sign[i] * kappa * T_i about +z_B (kinematics/platform.hpp conventions), summed to a
//    force and a moment about the {B} origin, both in {B};
//  - joint actuator (XM430-class, current-based torque mode): the command is clamped to
//    +-torque_limit_Nm, and while the torque drives the joint in its direction of motion it is
//    further limited by the linear torque-speed line stall * (1 - |qd| / no_load_speed) (droop);
//    a braking torque (opposing qd) keeps the full limit. Non-finite command -> 0 Nm (flagged by
//    the caller);
//  - passive joint torque -k q - d qd (stiffness about q = 0, viscous damping);
//  - joint range: a one-sided spring-damper outside [lower, upper] (a soft end stop; MuJoCo's
//    limit constraint is not used, the adapter applies this same torque).

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/kinematics/platform.hpp"

namespace aeromanip {
namespace sim {

/// A force and a moment, both in one frame.
template <typename Scalar>
struct Wrench {
  Vector3<Scalar> force = Vector3<Scalar>::Zero();   ///< force [N]
  Vector3<Scalar> moment = Vector3<Scalar>::Zero();  ///< moment [N m] about the reference point
};

/// Force and moment about the {B} origin, in {B}, of four rotors producing thrust_N.
template <typename Scalar, int N, typename Derived>
inline Wrench<Scalar> rotor_wrench_B(const PlatformParams<Scalar, N>& p,
                                     const Eigen::MatrixBase<Derived>& thrust_N) {
  Wrench<Scalar> w;
  Scalar total(0), mx(0), my(0), mz(0);
  for (int i = 0; i < 4; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const Scalar T = thrust_N(i);
    const Vector3<Scalar>& r = p.rotor_position_B[k];
    total += T;
    // r x (0, 0, T) = (r_y T, -r_x T, 0)
    mx += r.y() * T;
    my -= r.x() * T;
    mz += p.rotor_yaw_sign[k] * p.rotor.kappa_m * T;
  }
  w.force = Vector3<Scalar>(Scalar(0), Scalar(0), total);
  w.moment = Vector3<Scalar>(mx, my, mz);
  return w;
}

/// Torque delivered by one joint actuator for a command at joint rate qd (see header).
template <typename Scalar>
inline Scalar joint_actuator_torque(const JointActuatorParams<Scalar>& a, Scalar torque_cmd_Nm,
                                    Scalar qd_rad_s) noexcept {
  using std::abs;
  if (!is_finite(torque_cmd_Nm)) return Scalar(0);
  const Scalar tau = clamp_finite(torque_cmd_Nm, -a.torque_limit_Nm, a.torque_limit_Nm);
  if (tau * qd_rad_s > Scalar(0)) {
    Scalar avail = a.stall_torque_Nm * (Scalar(1) - abs(qd_rad_s) / a.no_load_speed_rad_s);
    if (avail < Scalar(0)) avail = Scalar(0);
    if (abs(tau) > avail) return tau > Scalar(0) ? avail : -avail;
  }
  return tau;
}

/// Soft end-stop torque outside [lower, upper]: -k_stop * overshoot - d_stop * qd (only while
/// moving further out), zero inside the range.
template <typename Scalar>
inline Scalar joint_limit_torque(Scalar q, Scalar qd, Scalar lower, Scalar upper, Scalar k_stop,
                                 Scalar d_stop) noexcept {
  if (q > upper) return -k_stop * (q - upper) - (qd > Scalar(0) ? d_stop * qd : Scalar(0));
  if (q < lower) return -k_stop * (q - lower) - (qd < Scalar(0) ? d_stop * qd : Scalar(0));
  return Scalar(0);
}

}  // namespace sim
}  // namespace aeromanip
