#pragma once
// The one measurement type of the control side: what a flight stack knows about the vehicle at
// an inner-loop tick (estimated base pose, velocity and body rates, joint encoder angles and
// rates). The composed flight controller (pipeline/flight_controller.hpp) takes nothing else;
// the policy's PolicyState and the inner loop's InnerLoopMeasurement are views of it, produced
// by policy_state() and inner_loop_measurement(). The simulator converts its readings into it
// (sim/flight_measurement.hpp).
//
// Conventions (docs/conventions.md): {W} z up (ENU-like), {B} FLU with origin at the base CoM;
// q_WB maps {B} to {W}, Hamilton order (w, x, y, z); v_WB in {W}; omega_B in {B}; joint angles
// and rates in the arm's joint order [rad], [rad/s].
//
// Bad input: usable() is false when any field is non-finite, the quaternion cannot be
// normalised, or the source cleared `valid` (e.g. a stale estimator). Nothing here allocates or
// throws.

#include <Eigen/Core>

#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/policy/observation.hpp"

namespace aeromanip {

/// What the flight stack knows about the vehicle at an inner-loop tick (see the header comment):
/// the one input of the composed flight controller.
template <typename Scalar, int N>
struct FlightMeasurement {
  /// One value per arm joint.
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  Vector3<Scalar> p_WB = Vector3<Scalar>::Zero();            ///< base position in {W} [m]
  Quaternion<Scalar> q_WB = Quaternion<Scalar>::Identity();  ///< base attitude, {B} -> {W}
  Vector3<Scalar> v_WB = Vector3<Scalar>::Zero();            ///< base velocity in {W} [m/s]
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();         ///< body rates in {B} [rad/s]
  JointVector theta_rad = JointVector::Zero();               ///< joint angles
  JointVector theta_dot_rad_s = JointVector::Zero();         ///< joint rates
  bool valid = true;  ///< cleared by the source when the estimate is not to be trusted

  /// valid, every field finite, and the quaternion normalisable.
  bool usable() const noexcept {
    InnerLoopMeasurement<Scalar, N> unused;
    return to_inner_loop(&unused);
  }

  /// usable(), and when true the inner loop's view in *out (one quaternion normalisation for
  /// both; *out is untouched otherwise).
  bool to_inner_loop(InnerLoopMeasurement<Scalar, N>* out) const noexcept {
    if (!valid || !p_WB.allFinite() || !v_WB.allFinite() || !omega_B.allFinite() ||
        !theta_rad.allFinite() || !theta_dot_rad_s.allFinite())
      return false;
    const NormalizedQuaternion<Scalar> n = normalize_quaternion(q_WB);
    if (!n.valid) return false;
    out->R_WB = n.q.toRotationMatrix();
    out->omega_B = omega_B;
    out->theta = theta_rad;
    out->theta_dot = theta_dot_rad_s;
    out->applied_valid = false;
    return true;
  }

  /// The same measurement in another scalar type (e.g. a double simulation feeding a float
  /// controller); every field is cast, `valid` copied.
  template <typename Other>
  FlightMeasurement<Other, N> cast() const noexcept {
    FlightMeasurement<Other, N> m;
    m.p_WB = p_WB.template cast<Other>();
    m.q_WB = q_WB.template cast<Other>();
    m.v_WB = v_WB.template cast<Other>();
    m.omega_B = omega_B.template cast<Other>();
    m.theta_rad = theta_rad.template cast<Other>();
    m.theta_dot_rad_s = theta_dot_rad_s.template cast<Other>();
    m.valid = valid;
    return m;
  }

  /// The policy layer's view (pose with the normalised quaternion).
  PolicyState<Scalar, N> policy_state() const noexcept {
    PolicyState<Scalar, N> s;
    s.T_WB = SE3<Scalar>(normalize_quaternion(q_WB).q, p_WB);
    s.v_WB = v_WB;
    s.omega_B = omega_B;
    s.theta_rad = theta_rad;
    s.theta_dot_rad_s = theta_dot_rad_s;
    return s;
  }

  /// The inner loop's view (no applied-torque feedback: applied_valid = false); identity attitude
  /// when the quaternion cannot be normalised (check usable() first).
  InnerLoopMeasurement<Scalar, N> inner_loop_measurement() const noexcept {
    InnerLoopMeasurement<Scalar, N> m;
    m.R_WB = normalize_quaternion(q_WB).q.toRotationMatrix();
    m.omega_B = omega_B;
    m.theta = theta_rad;
    m.theta_dot = theta_dot_rad_s;
    return m;
  }
};

using FlightMeasurementf = FlightMeasurement<float, 3>;
using FlightMeasurementd = FlightMeasurement<double, 3>;

}  // namespace aeromanip
