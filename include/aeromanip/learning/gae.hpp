#pragma once
// Generalised advantage estimation (Schulman et al. 2016, GAE(lambda)) over a rollout of T steps
// of E environments, as rl_games' discount_values computes it, with its value bootstrap at
// time-limit truncation (a time-out is not a terminal state):
//   r'_t     = r_t + gamma V(s_t) truncated_t           (rl_games value_bootstrap: the value of
//                                                         the state the action was taken in
//                                                         stands for the lost final state)
//   delta_t  = r'_t + gamma V(s_{t+1}) (1 - done_t) - V(s_t)
//   A_t      = delta_t + gamma lambda (1 - done_t) A_{t+1},   R_t = A_t + V(s_t)
// done_t = terminated_t or truncated_t ends the episode after step t (environments reset
// themselves, so s_{t+1} is the first state of the next episode and must not be looked at).
// Layout: (E x T) matrices, column t = step t of every environment; last_values = V(s_T).
// Allocation-free; values are denormalised (environment reward scale).

#include <Eigen/Core>
#include <cmath>

namespace aeromanip {
namespace learning {

/// rewards: (E x T) in, overwritten with the bootstrapped rewards r'; advantages, returns: out.
/// done/truncated: (E x T) 0/1 flags (done already includes truncated).
template <typename Scalar, typename DR, typename DV, typename DD, typename DTr, typename DL,
          typename DA, typename DRet>
void bootstrap_and_gae(Scalar gamma, Scalar lambda, Eigen::MatrixBase<DR>& rewards,
                       const Eigen::MatrixBase<DV>& values, const Eigen::MatrixBase<DD>& done,
                       const Eigen::MatrixBase<DTr>& truncated,
                       const Eigen::MatrixBase<DL>& last_values, Eigen::MatrixBase<DA>& advantages,
                       Eigen::MatrixBase<DRet>& returns, bool value_bootstrap = true) noexcept {
  const Eigen::Index E = values.rows(), T = values.cols();
  if (value_bootstrap) {
    for (Eigen::Index t = 0; t < T; ++t) {
      for (Eigen::Index e = 0; e < E; ++e) {
        if (truncated(e, t) != 0) rewards(e, t) += gamma * values(e, t);
      }
    }
  }
  for (Eigen::Index e = 0; e < E; ++e) {
    Scalar last_gae = Scalar(0);
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      const Scalar next_value = t + 1 < T ? values(e, t + 1) : last_values(e);
      const Scalar not_done = done(e, t) != 0 ? Scalar(0) : Scalar(1);
      const Scalar delta = rewards(e, t) + gamma * next_value * not_done - values(e, t);
      last_gae = delta + gamma * lambda * not_done * last_gae;
      advantages(e, t) = last_gae;
      returns(e, t) = last_gae + values(e, t);
    }
  }
}

/// rl_games normalize_advantage: (A - mean) / (std + 1e-8), std with Bessel's correction
/// (torch.std), statistics accumulated in double, in place over all entries.
template <typename Derived>
void normalize_advantages(Eigen::MatrixBase<Derived>& adv) noexcept {
  using Scalar = typename Derived::Scalar;
  const double n = double(adv.size());
  if (n < 2) return;
  double mean = 0.0;
  for (Eigen::Index j = 0; j < adv.cols(); ++j) {
    for (Eigen::Index i = 0; i < adv.rows(); ++i) mean += double(adv(i, j));
  }
  mean /= n;
  double ss = 0.0;
  for (Eigen::Index j = 0; j < adv.cols(); ++j) {
    for (Eigen::Index i = 0; i < adv.rows(); ++i) {
      const double d = double(adv(i, j)) - mean;
      ss += d * d;
    }
  }
  const double denom = std::sqrt(ss / (n - 1.0)) + 1e-8;
  for (Eigen::Index j = 0; j < adv.cols(); ++j) {
    for (Eigen::Index i = 0; i < adv.rows(); ++i) {
      adv(i, j) = static_cast<Scalar>((double(adv(i, j)) - mean) / denom);
    }
  }
}

}  // namespace learning
}  // namespace aeromanip
