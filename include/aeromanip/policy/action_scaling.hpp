#pragma once
// The one clip-and-rescale of a policy's raw action (the rl_games deterministic player's
// clamp(mu, -1, 1) followed by rescale_actions), shared by the MLP policy (policy/mlp.hpp) and the
// action decoder (policy/action.hpp), with the one rule for a non-finite network output.
//
// Per element i, for a raw output r in which every element is finite:
//   n_i = clamp(r_i, -1, 1)
//   x_i = n_i * (high_i - low_i) / 2 + (high_i + low_i) / 2, then kept inside [low_i, high_i]
//        (round-off may step one ulp past a bound)
// so -1 -> low, +1 -> high, 0 -> the centre. `clipped` is true when some r_i lay outside [-1, 1].
//
// Non-finite rule: a raw output with ANY non-finite element (NaN or +-Inf) is never flown, in
// part or whole. clip_and_rescale() then returns `valid = false`, normalised 0 and the centre of
// every range (a defined, finite value for stateless callers); the stateful users (MlpPolicy::
// update(), decode_action() with a held action) return their last valid action instead, flagged
// `valid = false`. Nothing allocates or throws.

#include <Eigen/Core>
#include <array>

#include "aeromanip/core/config.hpp"

namespace aeromanip {

/// Result of clip_and_rescale().
template <typename Scalar, int N>
struct ScaledAction {
  /// One value per action element.
  using Vector = Eigen::Matrix<Scalar, N, 1>;
  Vector normalized = Vector::Zero();  ///< clamp(raw, -1, 1); 0 when !valid
  Vector physical = Vector::Zero();    ///< rescaled into [low, high]; the centre when !valid
  bool clipped = false;                ///< some finite raw element was outside [-1, 1]
  bool valid = true;                   ///< false: some raw element was NaN or +-Inf
};

/// Clip `raw` to [-1, 1] and rescale it to [low, high] per element (header comment). Requires
/// finite low <= high (checked where the ranges are configured).
template <typename Scalar, int N, typename DerivedRaw, typename DerivedLow, typename DerivedHigh>
inline ScaledAction<Scalar, N> clip_and_rescale(const Eigen::MatrixBase<DerivedLow>& low,
                                                const Eigen::MatrixBase<DerivedHigh>& high,
                                                const Eigen::MatrixBase<DerivedRaw>& raw) noexcept {
  static_assert(DerivedRaw::RowsAtCompileTime == N && DerivedRaw::ColsAtCompileTime == 1,
                "the raw action must be a fixed-size column vector of N elements");
  ScaledAction<Scalar, N> a;
  for (int i = 0; i < N; ++i) {
    if (!is_finite(Scalar(raw(i)))) a.valid = false;
  }
  for (int i = 0; i < N; ++i) {
    const Scalar lo = Scalar(low(i)), hi = Scalar(high(i));
    Scalar n = Scalar(0);
    if (a.valid) {
      const Scalar r = Scalar(raw(i));
      n = r < Scalar(-1) ? Scalar(-1) : (r > Scalar(1) ? Scalar(1) : r);
      a.clipped = a.clipped || (n != r);
    }
    Scalar x = n * (Scalar(0.5) * (hi - lo)) + Scalar(0.5) * (hi + lo);
    if (x < lo) x = lo;
    if (x > hi) x = hi;
    a.normalized(i) = n;
    a.physical(i) = x;
  }
  return a;
}

/// Per-element ranges [low, high] of a policy's output (the rl_games action space); identity
/// (low = -1, high = 1) by default. apply() is clip_and_rescale().
template <typename Scalar, int N>
class ActionScaling {
 public:
  /// One value per action element.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  ActionScaling() noexcept { set_identity(); }
  /// Back to the identity ranges low = -1, high = 1.
  void set_identity() noexcept {
    low_.setConstant(Scalar(-1));
    high_.setConstant(Scalar(1));
  }
  /// Returns false (unchanged) for non-finite bounds or low > high.
  bool set(const double* low, const double* high) noexcept {
    for (int i = 0; i < N; ++i) {
      if (!is_finite(low[i]) || !is_finite(high[i]) || !(low[i] <= high[i])) return false;
      // Bounds finite in double whose range overflows Scalar (e.g. +-3e38 in float) would make
      // every action non-finite: refused.
      const Scalar lo = static_cast<Scalar>(low[i]), hi = static_cast<Scalar>(high[i]);
      const Scalar half = (hi - lo) / Scalar(2), mid = (hi + lo) / Scalar(2);
      if (!is_finite(lo) || !is_finite(hi) || !is_finite(half) || !is_finite(mid)) return false;
    }
    for (int i = 0; i < N; ++i) {
      low_(i) = static_cast<Scalar>(low[i]);
      high_(i) = static_cast<Scalar>(high[i]);
    }
    return true;
  }
  /// Physical value of raw -1 for element i.
  Scalar low(int i) const noexcept { return low_(i); }
  /// Physical value of raw +1 for element i.
  Scalar high(int i) const noexcept { return high_(i); }

  /// clip_and_rescale() of a raw network output.
  template <typename Derived>
  ScaledAction<Scalar, N> apply(const Eigen::MatrixBase<Derived>& raw) const noexcept {
    return clip_and_rescale<Scalar, N>(low_, high_, raw);
  }
  /// What an invalid output decodes to: normalised 0, the centre of every range.
  ScaledAction<Scalar, N> centre() const noexcept {
    return clip_and_rescale<Scalar, N>(low_, high_, Vector::Zero());
  }

 private:
  Vector low_;
  Vector high_;
};

}  // namespace aeromanip
