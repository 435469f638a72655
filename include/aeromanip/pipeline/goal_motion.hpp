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
// Apparent gravity (apparent_gravity, with k > 0): in {M} a vehicle that follows the goal
// exactly is not level but tilted along its specific force a_M + g e_z (a_M = k a_G), while the
// policy learned that holding a goal at rest means flying level. By the equivalence principle an
// observer in {M} cannot tell the acceleration from gravity of direction -(a_M + g e_z), so the
// observation can be turned by the rotation R_t that takes that direction to -e_z (the smallest
// rotation, about the horizontal axis (a_M + g e_z) x e_z): base pose, base velocity, gripper
// pose and goal pose are all turned by R_t (every observed relation between them is kept), and
// the policy sees the flight as it would with the goal at rest under gravity of magnitude
// |a_M + g e_z| instead of g. Its acceleration is turned back, a_d = R_t^T a_d' (then + a_M), and
// its yaw is the heading of R_t^T (cos psi', sin psi', 0). The body rates and joint states are
// intrinsic and do not change; the rate at which R_t itself turns is not accounted for.
//
// Nothing here allocates, throws or reads a clock; float and double.

#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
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
  /// true: the observation is turned so that the frame's specific force k a_G + g e_z looks
  /// vertical, and the action turned back (see the header comment); no effect while k a_G = 0.
  bool apparent_gravity = false;

  /// True when any part changes the controller.
  bool enabled() const noexcept {
    return relative_velocity || acceleration_gain > Scalar(0) || apparent_gravity;
  }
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

/// The rotation R_t of the apparent-gravity frame: the smallest rotation taking the direction of
/// the specific force a + g e_z to e_z (see the header comment). The identity when a = 0, when a
/// is not finite, or when the specific force does not point upward (a_z <= -g).
template <typename Scalar>
struct GravityTilt {
  Matrix3<Scalar> R = Matrix3<Scalar>::Identity();  ///< R_t, {W} -> the policy's frame

  /// R_t for the frame acceleration a [m/s^2] in {W}.
  static GravityTilt from_acceleration(const Vector3<Scalar>& a) noexcept {
    GravityTilt t;
    const Vector3<Scalar> f = a + Vector3<Scalar>(Scalar(0), Scalar(0), kGravity<Scalar>);
    if (!f.allFinite() || !(f.z() > Scalar(0)) || a.squaredNorm() == Scalar(0)) return t;
    const Vector3<Scalar> u = f.normalized();
    // Rodrigues with w = u x e_z = sin * axis: R = I + [w]x + (1 - cos) / sin^2 [w]x^2, cos = u_z.
    const Scalar h = Scalar(1) / (Scalar(1) + u.z());  // (1 - cos) / sin^2, cos > 0 here
    const Matrix3<Scalar> K = hat(Vector3<Scalar>(u.y(), -u.x(), Scalar(0)));
    t.R = Matrix3<Scalar>::Identity() + K + h * (K * K);
    return t;
  }
  /// R_t v.
  Vector3<Scalar> apply(const Vector3<Scalar>& v) const noexcept { return R * v; }
  /// R_t^T v.
  Vector3<Scalar> inverse(const Vector3<Scalar>& v) const noexcept { return R.transpose() * v; }
  /// (R_t R, R_t p).
  SE3<Scalar> apply(const SE3<Scalar>& T) const noexcept {
    return SE3<Scalar>(Matrix3<Scalar>(R * T.rotation()), Vector3<Scalar>(R * T.translation()));
  }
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
