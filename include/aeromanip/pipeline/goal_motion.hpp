#pragma once
// Goal motion: a moving goal seen from a frame that moves with it (not part of the paper's
// controller; off by default).
//
// The paper's observation holds the goal's pose but not its velocity, and the policy is
// memoryless, so a policy that holds a static goal brakes when the goal moves: it follows a goal
// moving at u with a steady error along the motion (for a linear policy a = Kp e - Kd v the error
// is e* = (Kd / Kp) u). A flight stack that knows the goal's velocity v_G and acceleration a_G (a
// planned path does) can instead hand the policy the flight as seen from a frame {M} that
// translates with the goal (its axes stay parallel to {W}):
//   the observation's base velocity becomes v_WB - v_G (the positions in it are differences
//   already, the attitude, body rates and joint states do not change), and
//   the commanded acceleration becomes a_d + k a_G (k = acceleration_gain): in {M} every body
//   feels an extra -a_G, which k = 1 cancels.
// For a goal of constant velocity (a_G = 0) this is Galilean invariance: a plant without drag or
// wind gives the policy exactly the flight it would see with the goal at rest, so its static
// precision carries over to the moving goal without the lag. With k = 1 the same holds for an
// accelerating goal up to the lag of the thrust direction behind a_G (Mellinger's attitude is
// tracked by the inner loop) and the arm's own response to the base's acceleration. The goal
// orientation is taken as not rotating (a turning goal keeps the paper's lag in yaw).
//
// Nothing here allocates, throws or reads a clock; float and double.

#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// Configuration of the goal-motion frame (see the header comment). Disabled by default.
template <typename Scalar>
struct GoalMotionParams {
  /// true: the policy observes its base velocity relative to the goal's (v_WB - v_G); false: the
  /// paper's v_WB.
  bool relative_velocity = false;
  /// k in a_d + k a_G, in [0, 2]; 0 (the default) adds nothing.
  Scalar acceleration_gain = Scalar(0);

  /// True when either part changes the controller.
  bool enabled() const noexcept { return relative_velocity || acceleration_gain > Scalar(0); }
  /// nullptr when consistent, otherwise what is wrong (checked also when disabled).
  const char* validate() const {
    if (!is_finite(acceleration_gain) || acceleration_gain < Scalar(0) ||
        acceleration_gain > Scalar(2))
      return "goal motion: acceleration_gain must be finite and in [0, 2]";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// The goal's translational motion in {W}, as the flight stack knows it.
template <typename Scalar>
struct GoalMotion {
  Vector3<Scalar> v_WG = Vector3<Scalar>::Zero();  ///< goal velocity [m/s]
  Vector3<Scalar> a_WG = Vector3<Scalar>::Zero();  ///< goal acceleration [m/s^2]
  /// True when both vectors are finite.
  bool is_finite() const noexcept { return v_WG.allFinite() && a_WG.allFinite(); }
};

}  // namespace aeromanip
