#pragma once
// PPO minibatch losses and their gradients with respect to the policy mean mu, the log-std and
// the critic output, as rl_games' a2c_continuous computes them (every term a mean over the n
// samples of the minibatch):
//   ratio   = exp(old_neglogp - neglogp)
//   actor   = max(-A ratio, -A clamp(ratio, 1 - e, 1 + e))                  (clipped surrogate)
//   critic  = clip_value ? max((v - R)^2, (v_old + clamp(v - v_old, -e, e) - R)^2) : (v - R)^2
//   entropy = sum_a (0.5 + 0.5 log 2 pi + log_std_a)
//   bounds  = sum_a max(mu_a - 1.1, 0)^2 + min(mu_a + 1.1, 0)^2                (soft bound 1.1)
//   loss    = actor + 0.5 critic_coef critic - entropy_coef entropy + bounds_coef bounds
// (a soft bound of 0 makes the bounds term sum_a mu_a^2, an L2 penalty on the mean action: not
// rl_games' default, an experiment).
// v, v_old and R are in the critic's (normalised) value space; e is the same clip parameter for
// the surrogate and the value (as rl_games). The gradients follow PyTorch autograd exactly,
// including its subgradient conventions: torch.max splits the gradient in half at ties, clamp
// passes it on the closed interval [lo, hi]. The KL between the current policy (before the
// step) and the stored old one is returned for the learning-rate schedule.
// Allocation-free: per-sample loops over small action vectors; results in caller buffers.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "aeromanip/learning/gaussian_policy.hpp"

namespace aeromanip {
namespace learning {

/// Deliberately broken variants, for tests that prove a learning test can fail.
enum class PpoFault : std::uint32_t {
  kNone = 0,
  kFlipAdvantageSign = 1,  ///< the surrogate uses -A
  kRatioOne = 2,           ///< ratio fixed at 1 without gradient: the surrogate cannot learn
};

/// Coefficients of the PPO loss (rl_games' names; see the header comment).
struct PpoLossParams {
  double e_clip = 0.1;             ///< the paper's clipping parameter
  bool clip_value = true;          ///< rl_games clip_value
  double critic_coef = 2.0;        ///< rl_games critic_coef (the loss uses 0.5 * critic_coef)
  double entropy_coef = 0.0;       ///< rl_games entropy_coef
  double bounds_loss_coef = 1e-4;  ///< rl_games bounds_loss_coef (bound_loss_type "bound")
  double soft_bound = 1.1;         ///< rl_games' soft bound on mu (>= 0; 0: L2 on mu)
  /// A deliberate error for tests (kNone in training).
  PpoFault fault = PpoFault::kNone;
  /// Non-negative clip parameter, coefficients and soft bound.
  bool valid() const noexcept {
    return e_clip >= 0.0 && critic_coef >= 0.0 && bounds_loss_coef >= 0.0 && soft_bound >= 0.0;
  }
};

/// The loss terms of one minibatch (each a mean over its samples), for logging.
struct PpoLosses {
  /** @var PpoLosses::critic
      Value loss (before the 0.5 critic_coef factor). */
  /** @var PpoLosses::entropy
      Entropy of the Gaussian policy (sum over action dimensions). */
  /** @var PpoLosses::bounds
      Soft-bound loss on mu. */
  /** @var PpoLosses::total
      actor + 0.5 critic_coef critic - entropy_coef entropy + bounds_coef bounds. */
  /// Clipped surrogate loss.
  double actor = 0, critic = 0, entropy = 0, bounds = 0, total = 0;
  double kl = 0;             ///< mean KL(current || old), rl_games policy_kl
  double clip_fraction = 0;  ///< share of samples with |ratio - 1| > e
};

/// Minibatch of n samples, one per column. `values` is the critic output (1 x n) for the same
/// observations; old_* are what the rollout stored (old_sigma = exp(old log-std), A x n).
/// Writes dLoss/dmu (A x n), dLoss/dlog_std (A) and dLoss/dvalues (1 x n).
template <typename Scalar, typename DMu, typename DLs, typename DV, typename DAct, typename DNl,
          typename DOv, typename DAdv, typename DRet, typename DOm, typename DOs, typename GMu,
          typename GLs, typename GV>
PpoLosses ppo_loss(const PpoLossParams& p, const Eigen::MatrixBase<DMu>& mu,
                   const Eigen::MatrixBase<DLs>& log_std, const Eigen::MatrixBase<DV>& values,
                   const Eigen::MatrixBase<DAct>& actions,
                   const Eigen::MatrixBase<DNl>& old_neglogp,
                   const Eigen::MatrixBase<DOv>& old_values,
                   const Eigen::MatrixBase<DAdv>& advantages,
                   const Eigen::MatrixBase<DRet>& returns, const Eigen::MatrixBase<DOm>& old_mu,
                   const Eigen::MatrixBase<DOs>& old_sigma, Eigen::MatrixBase<GMu>& d_mu,
                   Eigen::MatrixBase<GLs>& d_log_std, Eigen::MatrixBase<GV>& d_values) noexcept {
  using std::exp;
  const Eigen::Index A = mu.rows();
  const Eigen::Index n = mu.cols();
  const Scalar e = static_cast<Scalar>(p.e_clip);
  const Scalar lo = Scalar(1) - e, hi = Scalar(1) + e;
  const Scalar inv_n = Scalar(1) / static_cast<Scalar>(n);
  const Scalar bound = static_cast<Scalar>(p.soft_bound);
  const Scalar bcoef = static_cast<Scalar>(p.bounds_loss_coef);
  const Scalar ccoef = static_cast<Scalar>(0.5 * p.critic_coef);
  const Scalar nl_const = static_cast<Scalar>(kHalfLog2Pi * double(A)) + log_std.sum();

  PpoLosses out;
  d_log_std.setZero();
  double actor = 0.0, critic = 0.0, bounds = 0.0, clipped = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    // neglogp of the stored action under the current policy
    Scalar q = Scalar(0);
    for (Eigen::Index a = 0; a < A; ++a) {
      const Scalar z = (actions(a, j) - mu(a, j)) / exp(log_std(a));
      q += z * z;
    }
    const Scalar neglogp = Scalar(0.5) * q + nl_const;
    // clipped surrogate; d actor_j / d ratio with torch's max / clamp subgradients
    Scalar adv = advantages(j);
    if (p.fault == PpoFault::kFlipAdvantageSign) adv = -adv;
    const bool ratio_one = p.fault == PpoFault::kRatioOne;
    const Scalar ratio = ratio_one ? Scalar(1) : exp(old_neglogp(j) - neglogp);
    const Scalar rc = ratio < lo ? lo : (ratio > hi ? hi : ratio);
    const Scalar s1 = -(adv * ratio), s2 = -(adv * rc);
    const Scalar in_range = (ratio >= lo && ratio <= hi) ? Scalar(1) : Scalar(0);
    Scalar d_ratio;
    if (s1 > s2) {
      d_ratio = -adv;
    } else if (s1 < s2) {
      d_ratio = -adv * in_range;
    } else {
      d_ratio = Scalar(0.5) * (-adv) + Scalar(0.5) * (-adv) * in_range;
    }
    actor += double(s1 > s2 ? s1 : s2);
    if (in_range == Scalar(0)) clipped += 1.0;
    // d actor_j / d neglogp = d_ratio * (-ratio); neglogp = 0.5 sum z^2 + sum log_std + const
    const Scalar d_nl = ratio_one ? Scalar(0) : -(d_ratio * ratio) * inv_n;
    Scalar b_j = Scalar(0);
    for (Eigen::Index a = 0; a < A; ++a) {
      const Scalar s = exp(log_std(a));
      const Scalar z = (actions(a, j) - mu(a, j)) / s;
      const Scalar m = mu(a, j);
      const Scalar over = m - bound > Scalar(0) ? m - bound : Scalar(0);
      const Scalar under = m + bound < Scalar(0) ? m + bound : Scalar(0);
      b_j += over * over + under * under;
      // dneglogp/dmu = -z / s; dneglogp/dlog_std = 1 - z^2
      d_mu(a, j) = d_nl * (-z / s) + bcoef * inv_n * (Scalar(2) * over + Scalar(2) * under);
      d_log_std(a) += d_nl * (Scalar(1) - z * z);
    }
    bounds += double(b_j);
    // value loss
    const Scalar v = values(j), v_old = old_values(j), R = returns(j);
    const Scalar dv = v - v_old;
    Scalar d_v;
    if (p.clip_value) {
      const Scalar dv_c = dv < -e ? -e : (dv > e ? e : dv);
      const Scalar v_c = v_old + dv_c;
      const Scalar l1 = (v - R) * (v - R), l2 = (v_c - R) * (v_c - R);
      const Scalar v_in = (dv >= -e && dv <= e) ? Scalar(1) : Scalar(0);
      const Scalar g1 = Scalar(2) * (v - R), g2 = Scalar(2) * (v_c - R) * v_in;
      d_v = l1 > l2 ? g1 : (l1 < l2 ? g2 : Scalar(0.5) * g1 + Scalar(0.5) * g2);
      critic += double(l1 > l2 ? l1 : l2);
    } else {
      d_v = Scalar(2) * (v - R);
      critic += double((v - R) * (v - R));
    }
    d_values(j) = ccoef * inv_n * d_v;
  }
  // entropy: d entropy / d log_std_a = 1 for every sample (mean: 1)
  for (Eigen::Index a = 0; a < A; ++a) {
    d_log_std(a) -= static_cast<Scalar>(p.entropy_coef);
  }
  const double dn = double(n);
  out.actor = actor / dn;
  out.critic = critic / dn;
  out.entropy = double(gaussian_entropy<Scalar>(log_std));
  out.bounds = bounds / dn;
  out.total = out.actor + 0.5 * p.critic_coef * out.critic - p.entropy_coef * out.entropy +
              p.bounds_loss_coef * out.bounds;
  out.clip_fraction = clipped / dn;
  // rl_games policy_kl(current, old): p0 = (mu, exp(log_std)), p1 = (old_mu, old_sigma)
  double kl = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index a = 0; a < A; ++a) {
      const double s0 = std::exp(double(log_std(a))), s1 = double(old_sigma(a, j));
      const double dm = double(old_mu(a, j)) - double(mu(a, j));
      kl += std::log(s1 / s0 + 1e-5) + (s0 * s0 + dm * dm) / (2.0 * (s1 * s1 + 1e-5)) - 0.5;
    }
  }
  out.kl = kl / dn;
  return out;
}

}  // namespace learning
}  // namespace aeromanip
