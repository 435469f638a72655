#pragma once
// Policy action A(t) (the paper's eq. actions): decoding the network output into physical
// commands for the Mellinger decomposition and the inner loop.
//
// Stable API (the MLP evaluator, its weight format, the pipeline and the trainers rely on these):
//   ActionLayout<N>                  offsets (kSize = 7 + N, 10 for N = 3)
//   ActionParams<Scalar, N>          per-element physical range [low, high]
//   default_action_params(arm)       the documented defaults below, joints = the arm's limits
//   decode_action(params, raw[, hold])  clip to [-1, 1] and rescale -> DecodedAction {..,
//                                    clipped, valid}
//   encode_action(params, physical)  the inverse map (physical -> normalised), for tests/trainers
//   set_yaw_action_range(params, R)  psi_d in [-R, R] instead of the full turn
//
// Element order (network output and decoded action alike):
//   index        block        meaning                                               unit
//   0 .. 2       a_d          desired base acceleration in {W}, gravity EXCLUDED     m/s^2
//                             (hover: a_d = 0; Mellinger adds g e3 for the thrust)
//   3 .. 5       omega_d      desired body rates in {B} (feed-forward)               rad/s
//   6            psi_d        desired yaw                                            rad
//   7 .. 6+N     theta_d      desired joint angles                                   rad
//
// Decoding is clip_and_rescale() of policy/action_scaling.hpp (the rl_games convention, so a
// policy trained there decodes the same; MlpPolicy uses the same function), per element i:
//   n_i = clip(raw_i, -1, 1)
//   x_i = n_i * (high_i - low_i) / 2 + (high_i + low_i) / 2
// so -1 -> low, +1 -> high, 0 -> mid-range. Defaults (default_action_params; the paper gives no
// ranges, these are our engineering choices, docs/policy.md):
//   |a_d| <= 4 m/s^2 per axis   worst case |a_d + g| = 14.9 m/s^2, i.e. 51 N for 3.4 kg, inside
//                               the 64 N of four 16 N rotors; tilt <= 44 deg
//   |omega_d| <= (3, 3, 2) rad/s roll/pitch/yaw rate feed-forward
//   psi_d in [-pi, pi]
//   theta_d in [lower_i, upper_i] of the ArmModel's joint limits (optionally shrunk by a margin)
//
// Status: `clipped` is true when some finite raw element lay outside [-1, 1]. A raw vector with any
// non-finite element (NaN, +-Inf) is never flown: `valid = false` and the result is the `hold`
// action passed by a stateful caller (its last valid action), or, from the two-argument form, the
// centre of every range. The result is always finite and inside [low, high]. Nothing allocates
// or throws.

#include <Eigen/Core>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/arm_model.hpp"
#include "aeromanip/policy/action_scaling.hpp"

namespace aeromanip {

/// Index table of the action vector, see the header comment.
template <int N>
struct ActionLayout {
  static_assert(N >= 1, "an arm has at least one joint");
  static constexpr int kAccel = 0;     ///< 3: a_d in {W}
  static constexpr int kBodyRate = 3;  ///< 3: omega_d in {B}
  static constexpr int kYaw = 6;       ///< 1: psi_d
  static constexpr int kJoints = 7;    ///< N: theta_d
  static constexpr int kSize = 7 + N;  ///< 10 for the paper's 3-DoF arm
};

/// Physical range of every action element: raw -1 maps to low, +1 to high.
template <typename Scalar, int N>
struct ActionParams {
  /// One value per action element, in the order of ActionLayout.
  using Vector = Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1>;
  /// Physical value of raw -1 per element (m/s^2, rad/s, rad by block), finite, < high.
  Vector low = -Vector::Ones();
  /// Physical value of raw +1 per element, finite, > low.
  Vector high = Vector::Ones();

  /// Every bound finite, low < high.
  bool valid() const noexcept {
    if (!low.allFinite() || !high.allFinite()) return false;
    for (int i = 0; i < ActionLayout<N>::kSize; ++i)
      if (!(low(i) < high(i))) return false;
    return true;
  }

  /// valid() and the joint ranges inside the arm's joint limits.
  bool valid_for(const ArmModel<Scalar, N>& arm) const noexcept {
    if (!valid()) return false;
    for (int i = 0; i < N; ++i) {
      const auto& j = arm.joints[static_cast<std::size_t>(i)];
      if (low(ActionLayout<N>::kJoints + i) < j.lower_rad ||
          high(ActionLayout<N>::kJoints + i) > j.upper_rad)
        return false;
    }
    return true;
  }
};

/// The documented defaults (header comment); joint ranges are the arm's limits shrunk by
/// joint_margin_rad on each side (0 by default; a margin larger than half the range is capped
/// so the range keeps 1e-3 of its width).
template <typename Scalar, int N>
inline ActionParams<Scalar, N> default_action_params(const ArmModel<Scalar, N>& arm,
                                                     Scalar joint_margin_rad = Scalar(0)) noexcept {
  using L = ActionLayout<N>;
  ActionParams<Scalar, N> p;
  const Scalar a_max = Scalar(4);
  const Vector3<Scalar> rate_max(Scalar(3), Scalar(3), Scalar(2));
  for (int i = 0; i < 3; ++i) {
    p.low(L::kAccel + i) = -a_max;
    p.high(L::kAccel + i) = a_max;
    p.low(L::kBodyRate + i) = -rate_max(i);
    p.high(L::kBodyRate + i) = rate_max(i);
  }
  p.low(L::kYaw) = -kPi<Scalar>;
  p.high(L::kYaw) = kPi<Scalar>;
  for (int i = 0; i < N; ++i) {
    const auto& j = arm.joints[static_cast<std::size_t>(i)];
    const Scalar half = Scalar(0.5) * (j.upper_rad - j.lower_rad);
    Scalar m = joint_margin_rad;
    if (!(m >= Scalar(0))) m = Scalar(0);
    if (m > Scalar(0.999) * half) m = Scalar(0.999) * half;
    p.low(L::kJoints + i) = j.lower_rad + m;
    p.high(L::kJoints + i) = j.upper_rad - m;
  }
  return p;
}

/// Sets the yaw range to [-range_rad, range_rad] (the defaults' is the full turn, range_rad =
/// pi); the other elements are left as they are.
template <typename Scalar, int N>
inline void set_yaw_action_range(ActionParams<Scalar, N>& p, Scalar range_rad) noexcept {
  p.low(ActionLayout<N>::kYaw) = -range_rad;
  p.high(ActionLayout<N>::kYaw) = range_rad;
}

/// Decoded action in physical units.
template <typename Scalar, int N>
struct DecodedAction {
  /// The whole action, in the order of ActionLayout.
  using Vector = Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1>;
  /// One value per arm joint.
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  Vector3<Scalar> a_d_W_m_s2 = Vector3<Scalar>::Zero();       ///< desired acceleration, {W}
  Vector3<Scalar> omega_d_B_rad_s = Vector3<Scalar>::Zero();  ///< desired body rates, {B}
  Scalar psi_d_rad = Scalar(0);                               ///< desired yaw
  JointVector theta_d_rad = JointVector::Zero();              ///< desired joint angles
  Vector normalized = Vector::Zero();  ///< the clipped network output in [-1, 1]
  Vector physical = Vector::Zero();    ///< [a_d, omega_d, psi_d, theta_d] as one vector
  bool clipped = false;                ///< some finite raw element was outside [-1, 1]
  bool valid = true;                   ///< false: some raw element was non-finite (not flown)
};

/// Clip the network output to [-1, 1] and rescale it to the physical ranges of `params`
/// (clip_and_rescale()). A raw vector with a non-finite element gives the centre of every range
/// with `valid = false`. `params` must satisfy valid() (checked at configuration time, asserted in
/// debug builds).
template <typename Scalar, int N, typename Derived>
inline DecodedAction<Scalar, N> decode_action(const ActionParams<Scalar, N>& params,
                                              const Eigen::MatrixBase<Derived>& raw) noexcept {
  using L = ActionLayout<N>;
  static_assert(Derived::RowsAtCompileTime == L::kSize && Derived::ColsAtCompileTime == 1,
                "the raw action must be a fixed-size column vector of ActionLayout<N>::kSize");
  AEROMANIP_ASSERT(params.valid());
  const ScaledAction<Scalar, L::kSize> s =
      clip_and_rescale<Scalar, L::kSize>(params.low, params.high, raw);
  DecodedAction<Scalar, N> a;
  a.normalized = s.normalized;
  a.physical = s.physical;
  a.clipped = s.clipped;
  a.valid = s.valid;
  a.a_d_W_m_s2 = a.physical.template segment<3>(L::kAccel);
  a.omega_d_B_rad_s = a.physical.template segment<3>(L::kBodyRate);
  a.psi_d_rad = a.physical(L::kYaw);
  a.theta_d_rad = a.physical.template segment<N>(L::kJoints);
  return a;
}

/// The stateful form: as above, but a raw vector with a non-finite element returns `hold` (the
/// caller's last valid action) with `valid = false` and `clipped = false`.
template <typename Scalar, int N, typename Derived>
inline DecodedAction<Scalar, N> decode_action(const ActionParams<Scalar, N>& params,
                                              const Eigen::MatrixBase<Derived>& raw,
                                              const DecodedAction<Scalar, N>& hold) noexcept {
  DecodedAction<Scalar, N> a = decode_action(params, raw);
  if (a.valid) return a;
  a = hold;
  a.valid = false;
  a.clipped = false;
  return a;
}

/// Inverse map: physical values [a_d, omega_d, psi_d, theta_d] to normalised [-1, 1] (values
/// outside [low, high] are clipped; NaN maps to 0, the centre). decode(encode(x)) = x inside the
/// ranges, to round-off.
template <typename Scalar, int N, typename Derived>
inline Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1> encode_action(
    const ActionParams<Scalar, N>& params, const Eigen::MatrixBase<Derived>& physical) noexcept {
  using L = ActionLayout<N>;
  static_assert(Derived::RowsAtCompileTime == L::kSize && Derived::ColsAtCompileTime == 1,
                "the physical action must be a fixed-size column vector of ActionLayout<N>::kSize");
  Eigen::Matrix<Scalar, L::kSize, 1> n;
  for (int i = 0; i < L::kSize; ++i) {
    using std::isnan;
    const Scalar x = Scalar(physical(i));
    const Scalar d = Scalar(0.5) * (params.high(i) - params.low(i));
    const Scalar m = Scalar(0.5) * (params.high(i) + params.low(i));
    n(i) = isnan(x) ? Scalar(0) : clamp_finite((x - m) / d, Scalar(-1), Scalar(1));
  }
  return n;
}

}  // namespace aeromanip
