#pragma once
// Adam optimiser over a flat parameter array, with torch.optim.Adam's semantics (PyTorch 1.13,
// single-tensor path, no weight decay, no amsgrad), operation for operation:
//   m = beta1 m + (1 - beta1) g;  v = beta2 v + (1 - beta2) g^2
//   step_size = lr / (1 - beta1^t);  denom = sqrt(v) / sqrt(1 - beta2^t) + eps
//   p = p - step_size * m / denom
// The bias corrections and the step size are computed in double (as Python does) and cast to
// Scalar. The learning rate is a plain member so a schedule can change it between steps.
// Also the global gradient-norm clipping of torch.nn.utils.clip_grad_norm_ (rl_games
// truncate_grads). Buffers are sized at init(); step() does not allocate.

#include <Eigen/Core>
#include <cmath>
#include <cstddef>

namespace aeromanip {
namespace learning {

/// Hyper-parameters of Adam (torch.optim.Adam's names and defaults, lr the paper's).
struct AdamParams {
  double lr = 1e-4;  ///< the paper's learning rate
  /// Decay of the first-moment average, in [0, 1).
  double beta1 = 0.9;
  /// Decay of the second-moment average, in [0, 1).
  double beta2 = 0.999;
  double eps = 1e-8;  ///< torch default (rl_games passes eps=1e-08 explicitly)
  /// lr >= 0, beta1 and beta2 in [0, 1), eps >= 0.
  bool valid() const noexcept {
    return lr >= 0.0 && beta1 >= 0.0 && beta1 < 1.0 && beta2 >= 0.0 && beta2 < 1.0 && eps >= 0.0;
  }
};

/// Adam over a flat array of parameters (see the header comment). Scalar is the type of the
/// parameters, gradients and moments; the bias corrections are computed in double.
template <typename Scalar>
class Adam {
 public:
  /// A moment buffer (one entry per parameter).
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// Zero moments for n parameters (init time: allocates).
  bool init(std::size_t n, const AdamParams& p) {
    if (!p.valid()) return false;
    params_ = p;
    m_.setZero(Eigen::Index(n));
    v_.setZero(Eigen::Index(n));
    step_ = 0;
    return true;
  }
  /// Zero the moments and the step counter (the size and the parameters are kept).
  void reset() noexcept {
    m_.setZero();
    v_.setZero();
    step_ = 0;
  }

  /// Current learning rate.
  double lr() const noexcept { return params_.lr; }
  /// Learning rate of the next step() (for a schedule).
  void set_lr(double lr) noexcept { params_.lr = lr; }
  /// Number of step() calls since init() / reset() (or as set_state() restored it): the t of
  /// the bias corrections.
  long step_count() const noexcept { return step_; }
  /// The hyper-parameters (with the current learning rate).
  const AdamParams& params() const noexcept { return params_; }
  /// The running average m of the gradient.
  const Vector& first_moment() const noexcept { return m_; }
  /// The running average v of the squared gradient.
  const Vector& second_moment() const noexcept { return v_; }
  /// For checkpoints: restore the moments and the step counter.
  void set_state(const Vector& m, const Vector& v, long step) noexcept {
    m_ = m;
    v_ = v;
    step_ = step;
  }

  /// One update of `param` (n entries) with gradient `grad`.
  void step(Scalar* param, const Scalar* grad) noexcept {
    ++step_;
    const Eigen::Index n = m_.size();
    Eigen::Map<Vector> p(param, n);
    Eigen::Map<const Vector> g(grad, n);
    const Scalar b1 = static_cast<Scalar>(params_.beta1);
    const Scalar b2 = static_cast<Scalar>(params_.beta2);
    const Scalar one_minus_b1 = static_cast<Scalar>(1.0 - params_.beta1);
    const Scalar one_minus_b2 = static_cast<Scalar>(1.0 - params_.beta2);
    const double bias_correction1 = 1.0 - std::pow(params_.beta1, double(step_));
    const double bias_correction2 = 1.0 - std::pow(params_.beta2, double(step_));
    const Scalar step_size = static_cast<Scalar>(params_.lr / bias_correction1);
    const Scalar bc2_sqrt = static_cast<Scalar>(std::sqrt(bias_correction2));
    const Scalar eps = static_cast<Scalar>(params_.eps);
    m_.array() = m_.array() * b1 + g.array() * one_minus_b1;
    v_.array() = v_.array() * b2 + (g.array() * one_minus_b2) * g.array();  // addcmul order
    p.array() -= step_size * (m_.array() / (v_.array().sqrt() / bc2_sqrt + eps));
  }

 private:
  AdamParams params_;
  Vector m_, v_;
  long step_ = 0;
};

/// Global L2 norm of a gradient array (accumulated in double).
template <typename Scalar>
double gradient_norm(const Scalar* grad, std::size_t n) noexcept {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += double(grad[i]) * double(grad[i]);
  return std::sqrt(s);
}

/// torch.nn.utils.clip_grad_norm_(max_norm, norm_type = 2): scale the whole gradient by
/// min(1, max_norm / (norm + 1e-6)). Returns the norm before clipping.
template <typename Scalar>
double clip_gradient_norm(Scalar* grad, std::size_t n, double max_norm) noexcept {
  const double norm = gradient_norm(grad, n);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    const Scalar c = static_cast<Scalar>(coef);
    for (std::size_t i = 0; i < n; ++i) grad[i] *= c;
  }
  return norm;
}

}  // namespace learning
}  // namespace aeromanip
