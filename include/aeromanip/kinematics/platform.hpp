#pragma once
// The platform description written once (docs/vehicle.md gives every number with its source):
// a Tarot-450-class quadrotor in X configuration, ~3.0 kg all-up, carrying a 3-DoF arm of
// Dynamixel XM430-W210-T joints (shoulder pitch, elbow pitch, wrist roll). The plant, the MJCF
// writer and the controllers' nominal values all read this struct.
//
// Frames: body {B} is FLU (x forward, y left, z up) with origin at the base's centre of mass
// (the base alone, without the arm). Rotors are numbered as in PX4's quad X: 0 front-right,
// 1 rear-left, 2 front-left, 3 rear-right. rotor_yaw_sign[i] is the sign of the reaction torque
// about +z_B per unit thrust: +1 for a rotor spinning clockwise seen from above, -1 for CCW.
// Rotors 0 and 1 spin CCW, 2 and 3 CW (PX4 convention), so tau_z = sum sign_i * kappa * T_i.
//
// The arm hangs from a mount 8 cm below the base centre; at q = 0 it points along +x_B. Joint 1
// (shoulder) and joint 2 (elbow) rotate about +y (positive q pitches the arm down), joint 3
// (wrist) rolls about the link axis +x. With base yaw this reaches the paper's goal set:
// EE yaw = base yaw, EE pitch = q1 + q2 (base level), EE roll = q3.

#include <Eigen/Core>
#include <array>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"

namespace aeromanip {

/// Rigid base (frame, battery, avionics, shoulder servo), without the arm links.
template <typename Scalar>
struct BaseParams {
  Scalar mass_kg;                ///< base mass including the shoulder servo
  Matrix3<Scalar> inertia_kgm2;  ///< about the base CoM, {B} axes
  Scalar arm_length_m;           ///< rotor distance from the body z axis
  Scalar rotor_z_offset_m;       ///< rotor plane height above the base CoM
};

/// One rotor + motor + ESC. Thrust T = kT * w^2, reaction torque = kappa * T.
template <typename Scalar>
struct RotorParams {
  Scalar prop_diameter_m;     ///< propeller diameter
  Scalar kT_N_per_rad2_s2;    ///< thrust coefficient [N / (rad/s)^2]
  Scalar kappa_m;             ///< yaw moment per unit thrust [N m / N]
  Scalar omega_max_rad_s;     ///< maximum rotor speed
  Scalar thrust_min_N;        ///< idle thrust (armed)
  Scalar thrust_max_N;        ///< maximum thrust per rotor
  Scalar tau_up_s;            ///< first-order motor time constant, spinning up
  Scalar tau_down_s;          ///< first-order motor time constant, spinning down
  Scalar rotor_inertia_kgm2;  ///< rotor + motor bell inertia about the spin axis
};

/// One arm joint's actuator (XM430-W210-T at 12 V) and passive joint properties.
template <typename Scalar>
struct JointActuatorParams {
  Scalar torque_limit_Nm;         ///< usable continuous torque (commands saturate here)
  Scalar stall_torque_Nm;         ///< stall torque at 12 V
  Scalar no_load_speed_rad_s;     ///< torque available falls linearly to 0 at this speed
  Scalar stiffness_Nm_per_rad;    ///< passive stiffness (cables, gear compliance), about q = 0
  Scalar damping_Nms_per_rad;     ///< passive viscous damping (gear train)
  Scalar encoder_resolution_rad;  ///< 2 pi / 4096
};

/// The whole platform.
template <typename Scalar, int N = 3>
struct PlatformParams {
  static constexpr int kJoints = N;                 ///< number of arm joints
  BaseParams<Scalar> base;                          ///< rigid base
  RotorParams<Scalar> rotor;                        ///< the four identical rotors
  std::array<Vector3<Scalar>, 4> rotor_position_B;  ///< rotor hubs in {B}
  std::array<Scalar, 4> rotor_yaw_sign;             ///< +1 CW (reaction +z), -1 CCW
  ArmModel<Scalar, N> arm;                          ///< arm kinematics and link inertias
  std::array<JointActuatorParams<Scalar>, static_cast<std::size_t>(N)>
      joint_actuators;  ///< one per joint, in joint order

  /// Base + arm links [kg] (payload excluded).
  Scalar total_mass_kg() const { return base.mass_kg + arm.total_mass_kg(); }

  /// Physically valid: positive masses, SPD inertias, positive rotor and actuator limits,
  /// thrust_min < thrust_max, positive time constants, valid arm.
  bool valid() const {
    LinkInertia<Scalar> b;
    b.mass_kg = base.mass_kg;
    b.inertia_com_kgm2 = base.inertia_kgm2;
    if (!b.valid()) return false;
    const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
    if (!pos(base.arm_length_m) || !is_finite(base.rotor_z_offset_m)) return false;
    if (!pos(rotor.prop_diameter_m) || !pos(rotor.kT_N_per_rad2_s2) || !pos(rotor.kappa_m) ||
        !pos(rotor.omega_max_rad_s) || !pos(rotor.thrust_max_N) || !pos(rotor.tau_up_s) ||
        !pos(rotor.tau_down_s) || !pos(rotor.rotor_inertia_kgm2))
      return false;
    if (!is_finite(rotor.thrust_min_N) || !(rotor.thrust_min_N >= Scalar(0)) ||
        !(rotor.thrust_min_N < rotor.thrust_max_N))
      return false;
    for (int i = 0; i < 4; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      if (!rotor_position_B[k].allFinite()) return false;
      if (!(rotor_yaw_sign[k] == Scalar(1) || rotor_yaw_sign[k] == Scalar(-1))) return false;
    }
    for (const auto& a : joint_actuators) {
      if (!pos(a.torque_limit_Nm) || !pos(a.stall_torque_Nm) || !pos(a.no_load_speed_rad_s) ||
          !pos(a.encoder_resolution_rad))
        return false;
      if (!is_finite(a.stiffness_Nm_per_rad) || !(a.stiffness_Nm_per_rad >= Scalar(0)))
        return false;
      if (!is_finite(a.damping_Nms_per_rad) || !(a.damping_Nms_per_rad >= Scalar(0))) return false;
    }
    return arm.valid();
  }
};

/// Quad-X rotor hub positions for an arm length and rotor height (PX4 numbering, FLU).
template <typename Scalar>
inline std::array<Vector3<Scalar>, 4> quad_x_rotor_positions(Scalar arm_length_m,
                                                             Scalar z_offset_m) {
  using std::sqrt;
  const Scalar d = arm_length_m / sqrt(Scalar(2));
  return {Vector3<Scalar>(d, -d, z_offset_m), Vector3<Scalar>(-d, d, z_offset_m),
          Vector3<Scalar>(d, d, z_offset_m), Vector3<Scalar>(-d, -d, z_offset_m)};
}

/// The paper's 3-DoF arm: shoulder pitch, elbow pitch, wrist roll (docs/vehicle.md).
template <typename Scalar>
inline ArmModel<Scalar, 3> default_arm() {
  ArmModel<Scalar, 3> arm;
  arm.T_B_mount = SE3<Scalar>(Matrix3<Scalar>::Identity(), Vector3<Scalar>(0, 0, Scalar(-0.08)));
  const Scalar l1 = Scalar(0.13), l2 = Scalar(0.13), l3 = Scalar(0.10);
  const auto link = [](Scalar mass, Scalar com_x, Scalar ixx, Scalar iyy, Scalar izz) {
    LinkInertia<Scalar> L;
    L.mass_kg = mass;
    L.com_m = Vector3<Scalar>(com_x, 0, 0);
    L.inertia_com_kgm2 = Vector3<Scalar>(ixx, iyy, izz).asDiagonal();
    return L;
  };
  auto& j1 = arm.joints[0];  // shoulder pitch, at the mount
  j1.T_parent_joint = SE3<Scalar>();
  j1.axis = Vector3<Scalar>::UnitY();
  j1.lower_rad = Scalar(-1.57);
  j1.upper_rad = Scalar(1.57);
  j1.link = link(Scalar(0.13), Scalar(0.6) * l1, Scalar(5.0e-5), Scalar(2.5e-4), Scalar(2.5e-4));
  auto& j2 = arm.joints[1];  // elbow pitch, at the end of link 1
  j2.T_parent_joint = SE3<Scalar>(Matrix3<Scalar>::Identity(), Vector3<Scalar>(l1, 0, 0));
  j2.axis = Vector3<Scalar>::UnitY();
  j2.lower_rad = Scalar(-2.0);
  j2.upper_rad = Scalar(2.0);
  j2.link = link(Scalar(0.13), Scalar(0.6) * l2, Scalar(5.0e-5), Scalar(2.5e-4), Scalar(2.5e-4));
  auto& j3 = arm.joints[2];  // wrist roll, at the end of link 2; link 3 carries the gripper
  j3.T_parent_joint = SE3<Scalar>(Matrix3<Scalar>::Identity(), Vector3<Scalar>(l2, 0, 0));
  j3.axis = Vector3<Scalar>::UnitX();
  j3.lower_rad = Scalar(-2.0);
  j3.upper_rad = Scalar(2.0);
  j3.link = link(Scalar(0.15), Scalar(0.5) * l3, Scalar(8.0e-5), Scalar(1.0e-4), Scalar(1.0e-4));
  arm.T_last_E = SE3<Scalar>(Matrix3<Scalar>::Identity(), Vector3<Scalar>(l3, 0, 0));
  return arm;
}

/// The default platform (docs/vehicle.md lists every value with its source or assumption).
template <typename Scalar>
inline PlatformParams<Scalar, 3> default_platform() {
  PlatformParams<Scalar, 3> p;
  p.base.mass_kg = Scalar(2.59);  // 2.50 kg airframe + 0.082 kg shoulder servo, rounded up
  p.base.inertia_kgm2 = Vector3<Scalar>(Scalar(0.020), Scalar(0.020), Scalar(0.035)).asDiagonal();
  p.base.arm_length_m = Scalar(0.24);  // 13" props need >= 0.234 m on an X frame
  p.base.rotor_z_offset_m = Scalar(0.03);
  p.rotor.prop_diameter_m = Scalar(0.3302);
  p.rotor.kT_N_per_rad2_s2 = Scalar(3.1e-5);
  p.rotor.kappa_m = Scalar(0.018);
  p.rotor.omega_max_rad_s = Scalar(720);
  p.rotor.thrust_min_N = Scalar(0.5);
  p.rotor.thrust_max_N = Scalar(16.0);
  p.rotor.tau_up_s = Scalar(0.035);
  p.rotor.tau_down_s = Scalar(0.050);
  p.rotor.rotor_inertia_kgm2 = Scalar(1.0e-4);
  p.rotor_position_B = quad_x_rotor_positions(p.base.arm_length_m, p.base.rotor_z_offset_m);
  p.rotor_yaw_sign = {Scalar(-1), Scalar(-1), Scalar(1), Scalar(1)};
  p.arm = default_arm<Scalar>();
  for (auto& a : p.joint_actuators) {
    a.torque_limit_Nm = Scalar(3.0);  // XM430-W210 stall torque at 12 V (docs/vehicle.md)
    a.stall_torque_Nm = Scalar(3.0);
    a.no_load_speed_rad_s = Scalar(8.06);
    a.stiffness_Nm_per_rad = Scalar(0.05);
    a.damping_Nms_per_rad = Scalar(0.05);
    a.encoder_resolution_rad = Scalar(2) * kPi<Scalar> / Scalar(4096);
  }
  return p;
}

}  // namespace aeromanip
