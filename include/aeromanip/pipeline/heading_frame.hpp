#pragma once
// Heading frame: the policy sees the world turned about the vertical so that the goal always has
// the same heading (not part of the paper's controller; off by default).
//
// Everything the paper's observation contains is relative (goal minus base, goal minus end
// effector, velocities, body rates, joint states, the base attitude), and gravity, the plant and
// its randomisation are the same for every heading. Turning the world frame {W} about its z axis
// by an angle d, {W'} = Rz(d) {W}, therefore gives the policy a flight that is physically the
// same one: it is handed
//   p' = Rz(d) p for every position, v' = Rz(d) v, R_W'B = Rz(d) R_WB, R_W'G = Rz(d) R_WG
//   (body rates, joint states and R_EG unchanged),
// and its action is turned back:
//   a_d = Rz(d)^T a_d',  psi_d = wrap(psi_d' - d)  (body rates and joint angles unchanged).
// With d = heading - yaw(R_WG), the goal's heading (atan2 of its x axis in the horizontal plane)
// is `heading` in every flight the policy sees:
//  - a policy trained in the world frame can be flown at the goal heading it handles best (a
//    policy's precision is not the same for every goal yaw: docs/learning.md), and
//  - a policy trained with the frame on has to learn one goal heading instead of every one, and
//    never commands a yaw near the +-pi ends of its yaw range (unless `heading` is there).
// Exact (to round-off) for a yaw-symmetric plant: no wind, no yaw-dependent disturbance.
// The acceleration range is a box in {W'}: in {W} its horizontal part is that box turned by
// -d (the per-axis bound then holds for the norm's horizontal projection up to a factor
// sqrt(2)); Mellinger's tilt and thrust limits still apply.
//
// Nothing here allocates, throws or reads a clock; float and double.

#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/se3.hpp"

namespace aeromanip {

/// Configuration of the heading frame (see the header comment). Disabled by default.
template <typename Scalar>
struct HeadingFrameParams {
  bool enabled = false;                 ///< false: the policy sees the world frame (the paper)
  Scalar goal_heading_rad = Scalar(0);  ///< the goal heading the policy sees, in [-pi, pi]

  /// nullptr when consistent, otherwise what is wrong (checked also when disabled).
  const char* validate() const {
    using std::abs;
    if (!is_finite(goal_heading_rad) || abs(goal_heading_rad) > kPi<Scalar> * Scalar(1.000001))
      return "heading frame: goal_heading_rad must be finite and in [-pi, pi]";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// A turn of the world frame about its z axis by an angle d (stored as cos d, sin d).
template <typename Scalar>
struct HeadingTurn {
  Scalar c = Scalar(1);          ///< cos d
  Scalar s = Scalar(0);          ///< sin d
  Scalar angle_rad = Scalar(0);  ///< d, in [-pi, pi]

  /// The turn by d.
  static HeadingTurn by(Scalar d) noexcept {
    using std::cos;
    using std::sin;
    HeadingTurn t;
    t.angle_rad = wrap_angle(d);
    t.c = cos(t.angle_rad);
    t.s = sin(t.angle_rad);
    return t;
  }
  /// The turn that gives the goal R_WG the heading h; `ok` false (and the identity returned)
  /// when the goal's x axis is (nearly) vertical or not finite.
  static HeadingTurn to_heading(const Matrix3<Scalar>& R_WG, Scalar h, bool* ok) noexcept {
    using std::atan2;
    using std::hypot;
    const Scalar x = R_WG(0, 0), y = R_WG(1, 0);
    const bool good = is_finite(x) && is_finite(y) && hypot(x, y) > Scalar(1e-3);
    if (ok != nullptr) *ok = good;
    return good ? by(h - atan2(y, x)) : HeadingTurn();
  }

  /// Rz(d) v.
  Vector3<Scalar> apply(const Vector3<Scalar>& v) const noexcept {
    return Vector3<Scalar>(c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z());
  }
  /// Rz(d)^T v.
  Vector3<Scalar> inverse(const Vector3<Scalar>& v) const noexcept {
    return Vector3<Scalar>(c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z());
  }
  /// Rz(d) R.
  Matrix3<Scalar> apply(const Matrix3<Scalar>& R) const noexcept {
    Matrix3<Scalar> out;
    for (int k = 0; k < 3; ++k) out.col(k) = apply(Vector3<Scalar>(R.col(k)));
    return out;
  }
  /// Rz(d) T (rotation and translation turned).
  SE3<Scalar> apply(const SE3<Scalar>& T) const noexcept {
    return SE3<Scalar>(apply(T.rotation()), apply(T.translation()));
  }
};

}  // namespace aeromanip
