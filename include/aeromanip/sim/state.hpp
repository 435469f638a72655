#pragma once
// State of the simulated aerial manipulator in the multibody coordinates of sim/multibody.hpp
// (MuJoCo's free joint + hinges): configuration (p_WB, q_WB, q), velocity (v_WB, omega_B, q_dot).
// Frames (docs/conventions.md): q_WB maps {B} to {W} (Eigen order w, x, y, z in the constructor,
// x, y, z, w in coeffs()); v_WB is the velocity of the base origin expressed in {W}; omega_B is
// the base angular velocity expressed in {B}. Read by the plant, the sensors, the randomisation
// (initial state) and the MuJoCo adapter.

#include <Eigen/Core>

#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {
namespace sim {

/// Full plant state; N joints.
template <typename Scalar, int N>
struct PlantState {
  using JointVector = Eigen::Matrix<Scalar, N, 1>;           ///< N joint angles or rates
  Vector3<Scalar> p_WB = Vector3<Scalar>::Zero();            ///< base origin in {W} [m]
  Quaternion<Scalar> q_WB = Quaternion<Scalar>::Identity();  ///< base attitude, {B} -> {W}
  JointVector q = JointVector::Zero();                       ///< joint angles [rad]
  Vector3<Scalar> v_WB = Vector3<Scalar>::Zero();            ///< base origin velocity in {W} [m/s]
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();  ///< base angular velocity in {B} [rad/s]
  JointVector q_dot = JointVector::Zero();            ///< joint rates [rad/s]

  /// True when every entry is finite.
  bool finite() const {
    return p_WB.allFinite() && q_WB.coeffs().allFinite() && q.allFinite() && v_WB.allFinite() &&
           omega_B.allFinite() && q_dot.allFinite();
  }
};

}  // namespace sim
}  // namespace aeromanip
