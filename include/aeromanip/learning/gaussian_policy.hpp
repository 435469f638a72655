#pragma once
// Diagonal Gaussian policy with a state-independent log standard deviation (rl_games'
// fixed_sigma: a parameter vector `sigma` read as log-std, initialised to a constant), over
// batches stored one sample per column (action_dim x n):
//   neglogp(x) = 0.5 sum_a ((x_a - mu_a) / s_a)^2 + 0.5 log(2 pi) A + sum_a log_std_a,
//   s = exp(log_std)
//   entropy    = sum_a (0.5 + 0.5 log(2 pi) + log_std_a)          (torch.distributions.Normal)
//   kl(p0 || p1) per sample (rl_games policy_kl, with its 1e-5 guards; p0 = current, p1 = old)
//              = sum_a log(s1/s0 + 1e-5) + (s0^2 + (mu1 - mu0)^2) / (2 (s1^2 + 1e-5)) - 1/2
// Sampling draws mu + s * N(0, 1) from the platform-independent sim::Rng, column by column.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/sim/random.hpp"

namespace aeromanip {
namespace learning {

/// 0.5 log(2 pi).
constexpr double kHalfLog2Pi = 0.91893853320467274178;

/// Negative log-likelihood of each column of x under N(mu, diag(exp(log_std))^2): out (n).
template <typename Scalar, typename DX, typename DM, typename DS, typename DO>
void gaussian_neglogp(const Eigen::MatrixBase<DX>& x, const Eigen::MatrixBase<DM>& mu,
                      const Eigen::MatrixBase<DS>& log_std, Eigen::MatrixBase<DO>& out) noexcept {
  const Eigen::Index A = mu.rows();
  const Scalar constant = static_cast<Scalar>(kHalfLog2Pi * double(A)) + log_std.sum();
  for (Eigen::Index j = 0; j < mu.cols(); ++j) {
    Scalar q = Scalar(0);
    for (Eigen::Index a = 0; a < A; ++a) {
      using std::exp;
      const Scalar z = (x(a, j) - mu(a, j)) / exp(log_std(a));
      q += z * z;
    }
    out(j) = Scalar(0.5) * q + constant;
  }
}

/// Entropy of one sample (the same for every sample: the std does not depend on the state).
template <typename Scalar, typename DS>
Scalar gaussian_entropy(const Eigen::MatrixBase<DS>& log_std) noexcept {
  return static_cast<Scalar>((0.5 + kHalfLog2Pi) * double(log_std.size())) + log_std.sum();
}

/// Mean over samples of rl_games' policy_kl(current, old), accumulated in double.
template <typename Scalar, typename D0, typename DS0, typename D1, typename DS1>
double gaussian_kl_mean(const Eigen::MatrixBase<D0>& mu0, const Eigen::MatrixBase<DS0>& sigma0,
                        const Eigen::MatrixBase<D1>& mu1,
                        const Eigen::MatrixBase<DS1>& sigma1) noexcept {
  double total = 0.0;
  for (Eigen::Index j = 0; j < mu0.cols(); ++j) {
    double kl = 0.0;
    for (Eigen::Index a = 0; a < mu0.rows(); ++a) {
      const double s0 = double(sigma0(a, j)), s1 = double(sigma1(a, j));
      const double dm = double(mu1(a, j)) - double(mu0(a, j));
      kl += std::log(s1 / s0 + 1e-5) + (s0 * s0 + dm * dm) / (2.0 * (s1 * s1 + 1e-5)) - 0.5;
    }
    total += kl;
  }
  return mu0.cols() > 0 ? total / double(mu0.cols()) : 0.0;
}

/// actions = mu + exp(log_std) * N(0, 1), one column after the other.
template <typename Scalar, typename DM, typename DS, typename DA>
void gaussian_sample(const Eigen::MatrixBase<DM>& mu, const Eigen::MatrixBase<DS>& log_std,
                     sim::Rng& rng, Eigen::MatrixBase<DA>& actions) noexcept {
  for (Eigen::Index j = 0; j < mu.cols(); ++j) {
    for (Eigen::Index a = 0; a < mu.rows(); ++a) {
      using std::exp;
      actions(a, j) = mu(a, j) + exp(log_std(a)) * rng.normal<Scalar>();
    }
  }
}

}  // namespace learning
}  // namespace aeromanip
