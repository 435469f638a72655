#pragma once
// Learning-rate schedules of rl_games: "adaptive" (AdaptiveScheduler) and "constant".
//   adaptive: kl > 2 threshold  -> lr = max(lr / 1.5, min_lr)
//             kl < threshold / 2 -> lr = min(lr * 1.5, max_lr)
// applied after every minibatch with that minibatch's KL (rl_games schedule_type "legacy", its
// default), so the next minibatch uses the new rate.

namespace aeromanip {
namespace learning {

/// Settings of the learning-rate schedule (see the header comment).
struct AdaptiveLrParams {
  /// true: rl_games' adaptive schedule; false: constant learning rate.
  bool adaptive = true;
  double kl_threshold = 0.008;  ///< the paper's KL threshold
  double min_lr = 1e-6;         ///< rl_games AdaptiveScheduler bounds
  /// Upper bound of the adaptive learning rate, >= min_lr.
  double max_lr = 1e-2;
  /// kl_threshold > 0, 0 < min_lr <= max_lr.
  bool valid() const noexcept { return kl_threshold > 0.0 && min_lr > 0.0 && max_lr >= min_lr; }
};

/// The next learning rate after a minibatch whose KL was `kl`.
inline double adaptive_lr_update(const AdaptiveLrParams& p, double lr, double kl) noexcept {
  if (!p.adaptive) return lr;
  if (kl > 2.0 * p.kl_threshold) lr = lr / 1.5 > p.min_lr ? lr / 1.5 : p.min_lr;
  if (kl < 0.5 * p.kl_threshold) lr = lr * 1.5 < p.max_lr ? lr * 1.5 : p.max_lr;
  return lr;
}

}  // namespace learning
}  // namespace aeromanip
