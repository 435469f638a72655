#pragma once
// Goal trim: integral action around a memoryless outer policy (not part of the paper's
// controller; off by default, and then the controller is the paper's bit for bit).
//
// A memoryless policy settles each flight at its own small offset from the goal (the plant is
// randomised, the policy's map is not exact, and it has no integrator). The trim measures the
// error the policy itself sees - the goal against the end effector of the controller's own
// kinematics, exactly the observation's blocks - and integrates it into a shift of the goal it
// hands to the policy:
//   e_p = p_WG - p_WE                 position error in {W}
//   e_R = Log(R_WE^T R_WG)            orientation error (rotation vector, {E}, ~ {G} near it)
//   z_p <- z_p + k_p e_p dt,  z_R <- z_R + k_R e_R dt      while |e_p| < active_distance_m and
//                                                          |e_R| < active_angle_rad
//   |z_p| <= max_offset_m, |z_R| <= max_rotation_rad       (norm clamps: anti-windup)
//   policy goal: p' = p_WG + z_p,  R' = R_WG Exp(z_R)
// If the policy settles at p_E = p' - b and R_E = R' Exp(-c) for offsets b, c that change slowly
// with the goal, the errors are b - z_p and c - z_R (to first order), so z converges to the
// offsets with time constants 1 / k and the errors to zero. Far from the goal (while reaching,
// after a disturbance) nothing is integrated and the trim is held, so it cannot wind up.
// What it cannot remove: the part of the error the controller does not see (an end effector
// that differs from its kinematic model, e.g. a longer arm than the nominal one).
//
// Nothing here allocates, throws or reads a clock; float and double. A non-finite input leaves
// the trim unchanged and returns the goal as given (the observation is then refused anyway).

#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// Configuration of GoalTrim (see the header comment). Disabled by default.
template <typename Scalar>
struct GoalTrimParams {
  bool enabled = false;                    ///< false: the goal is handed over unchanged
  Scalar position_gain_per_s = Scalar(1);  ///< k_p [1/s] (time constant 1 / k_p)
  Scalar attitude_gain_per_s = Scalar(1);  ///< k_R [1/s]
  Scalar active_distance_m = Scalar(0.2);  ///< integrate only while |e_p| is below this [m]
  /// ... and |e_R| below this [rad] (30 degrees)
  Scalar active_angle_rad = Scalar(30) * kPi<Scalar> / Scalar(180);
  Scalar max_offset_m = Scalar(0.15);  ///< bound of |z_p| [m]
  /// bound of |z_R| [rad] (20 degrees)
  Scalar max_rotation_rad = Scalar(20) * kPi<Scalar> / Scalar(180);

  /// nullptr when consistent, otherwise what is wrong (checked also when disabled).
  const char* validate() const {
    auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
    if (!nonneg(position_gain_per_s) || !nonneg(attitude_gain_per_s))
      return "goal trim: gains must be finite and >= 0";
    if (!nonneg(active_distance_m) || !nonneg(active_angle_rad))
      return "goal trim: active_distance_m and active_angle_rad must be finite and >= 0";
    if (!nonneg(max_offset_m) || !nonneg(max_rotation_rad) || !(max_rotation_rad < kPi<Scalar>))
      return "goal trim: max_offset_m must be finite and >= 0, max_rotation_rad in [0, pi)";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// The integrator of the header comment. update() once per policy period.
template <typename Scalar>
class GoalTrim {
 public:
  /// params.validate() must be nullptr (asserted).
  explicit GoalTrim(const GoalTrimParams<Scalar>& params = GoalTrimParams<Scalar>()) : p_(params) {
    AEROMANIP_ASSERT(p_.validate() == nullptr);
  }

  /// Zero trim (start of a flight).
  void reset() noexcept {
    z_p_.setZero();
    z_R_.setZero();
    active_ = false;
  }

  /// One policy period dt [s]: integrates the error of the end effector T_WE (the controller's
  /// kinematics) against the true goal T_WG, then returns the goal the policy is to be given.
  /// Disabled: returns T_WG. Non-finite input or dt: nothing integrated, T_WG returned.
  SE3<Scalar> update(const SE3<Scalar>& T_WE, const SE3<Scalar>& T_WG, Scalar dt) noexcept {
    active_ = false;
    if (!p_.enabled) return T_WG;
    if (!T_WE.is_finite() || !T_WG.is_finite() || !is_finite(dt) || !(dt > Scalar(0))) return T_WG;
    const Vector3<Scalar> e_p = T_WG.translation() - T_WE.translation();
    const Vector3<Scalar> e_R =
        so3_log(Matrix3<Scalar>(T_WE.rotation().transpose() * T_WG.rotation()));
    if (e_p.allFinite() && e_R.allFinite() && e_p.norm() < p_.active_distance_m &&
        e_R.norm() < p_.active_angle_rad) {
      active_ = true;
      z_p_ = clamp_norm(Vector3<Scalar>(z_p_ + p_.position_gain_per_s * dt * e_p), p_.max_offset_m);
      z_R_ = clamp_norm(Vector3<Scalar>(z_R_ + p_.attitude_gain_per_s * dt * e_R),
                        p_.max_rotation_rad);
    }
    return shifted(T_WG);
  }

  /// The goal shifted by the current trim (no integration).
  SE3<Scalar> shifted(const SE3<Scalar>& T_WG) const noexcept {
    if (!p_.enabled) return T_WG;
    return SE3<Scalar>(Matrix3<Scalar>(T_WG.rotation() * so3_exp(z_R_)),
                       Vector3<Scalar>(T_WG.translation() + z_p_));
  }

  /// z_p, the position shift in {W} [m].
  const Vector3<Scalar>& position_offset_W() const noexcept { return z_p_; }
  /// z_R, the rotation of the goal in its own frame (rotation vector) [rad].
  const Vector3<Scalar>& rotation_offset() const noexcept { return z_R_; }
  /// Whether the last update() integrated (inside the active region).
  bool active() const noexcept { return active_; }
  /// The configuration.
  const GoalTrimParams<Scalar>& params() const noexcept { return p_; }

 private:
  static Vector3<Scalar> clamp_norm(const Vector3<Scalar>& v, Scalar max_norm) noexcept {
    const Scalar n = v.norm();
    if (!(n > max_norm)) return v;
    return v * (max_norm / n);
  }

  GoalTrimParams<Scalar> p_;
  Vector3<Scalar> z_p_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> z_R_ = Vector3<Scalar>::Zero();
  bool active_ = false;
};

}  // namespace aeromanip
