#pragma once
// Running mean / variance normalisation as rl_games' RunningMeanStd, for observations (one
// statistic per feature) and for values (a single statistic):
// - state in double: mean = 0, var = 1, count = 1 at construction;
// - update with a batch of n samples (features x n): the batch mean and the batch variance with
//   Bessel's correction (torch.var's default), merged by the parallel-moments formula
//     delta = m_b - m, c' = c + n, m' = m + delta n / c',
//     var' = (var c + var_b n + delta^2 c n / c') / c'
//   (batch moments are computed here in double, two-pass; torch reduces a float batch in float);
// - normalise: clamp((x - float(mean)) / sqrt(float(var) + eps), -clip, clip), eps = 1e-5,
//   clip = 5, computed in Scalar after casting the statistics (exactly the evaluator's
//   ObservationNormalizer, so an exported policy reproduces it bit for bit);
// - denormalise (values only): sqrt(float(var) + eps) clamp(y, -clip, clip) + float(mean).
// Buffers are sized at init(); update() and apply() do not allocate.

#include <Eigen/Core>
#include <cmath>

namespace aeromanip {
namespace learning {

/// rl_games' RunningMeanStd (see the header comment): running mean and variance in double,
/// merged per batch, and the normalisation an exported policy reproduces.
class RunningMeanStd {
 public:
  /// One statistic per feature.
  using Vector = Eigen::VectorXd;

  /// size features (>= 1), normalisation eps > 0 and clip > 0; mean 0, var 1, count 1.
  /// Allocates (init time); false for bad arguments.
  bool init(int size, double eps = 1e-5, double clip = 5.0) {
    if (size < 1 || !(eps > 0.0) || !(clip > 0.0)) return false;
    mean_.setZero(size);
    var_.setOnes(size);
    batch_mean_.setZero(size);
    batch_var_.setZero(size);
    count_ = 1.0;
    eps_ = eps;
    clip_ = clip;
    return true;
  }
  /// Back to mean 0, var 1, count 1 (size, eps and clip kept).
  void reset() noexcept {
    mean_.setZero();
    var_.setOnes();
    count_ = 1.0;
  }

  /// Number of features.
  int size() const noexcept { return int(mean_.size()); }
  /// Running mean per feature.
  const Vector& mean() const noexcept { return mean_; }
  /// Running variance per feature.
  const Vector& var() const noexcept { return var_; }
  /// Number of samples merged so far, plus the initial 1.
  double count() const noexcept { return count_; }
  /// eps of sqrt(var + eps).
  double eps() const noexcept { return eps_; }
  /// Symmetric clamp of the normalised value.
  double clip() const noexcept { return clip_; }
  /// For checkpoints: restore the statistics (mean and var of size() entries).
  void set_state(const Vector& mean, const Vector& var, double count) noexcept {
    mean_ = mean;
    var_ = var;
    count_ = count;
  }

  /// Merge a batch (size() x n, n >= 2) into the running statistics.
  template <typename Derived>
  void update(const Eigen::MatrixBase<Derived>& X) noexcept {
    const Eigen::Index n = X.cols();
    if (n < 2) return;
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      double s = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) s += double(X(i, j));
      const double m = s / double(n);
      double ss = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        const double d = double(X(i, j)) - m;
        ss += d * d;
      }
      batch_mean_(i) = m;
      batch_var_(i) = ss / double(n - 1);
    }
    const double bc = double(n);
    const double tot = count_ + bc;
    for (Eigen::Index i = 0; i < mean_.size(); ++i) {
      const double delta = batch_mean_(i) - mean_(i);
      const double m2 = var_(i) * count_ + batch_var_(i) * bc + delta * delta * count_ * bc / tot;
      mean_(i) = mean_(i) + delta * bc / tot;
      var_(i) = m2 / tot;
    }
    count_ = tot;
  }

  /// out = clamp((X - mean) / sqrt(var + eps), -clip, clip), element-wise, in Scalar.
  template <typename DX, typename DO>
  void normalize(const Eigen::MatrixBase<DX>& X, Eigen::MatrixBase<DO>& out) const noexcept {
    using Scalar = typename DO::Scalar;
    using std::sqrt;
    const Scalar clip = static_cast<Scalar>(clip_);
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Scalar m = static_cast<Scalar>(mean_(i));
      const Scalar d = sqrt(static_cast<Scalar>(var_(i)) + static_cast<Scalar>(eps_));
      for (Eigen::Index j = 0; j < X.cols(); ++j) {
        const Scalar v = (static_cast<Scalar>(X(i, j)) - m) / d;
        out(i, j) = v < -clip ? -clip : (v > clip ? clip : v);
      }
    }
  }

  /// out = sqrt(var + eps) * clamp(Y, -clip, clip) + mean, element-wise, in Scalar.
  template <typename DY, typename DO>
  void denormalize(const Eigen::MatrixBase<DY>& Y, Eigen::MatrixBase<DO>& out) const noexcept {
    using Scalar = typename DO::Scalar;
    using std::sqrt;
    const Scalar clip = static_cast<Scalar>(clip_);
    for (Eigen::Index i = 0; i < Y.rows(); ++i) {
      const Scalar m = static_cast<Scalar>(mean_(i));
      const Scalar d = sqrt(static_cast<Scalar>(var_(i)) + static_cast<Scalar>(eps_));
      for (Eigen::Index j = 0; j < Y.cols(); ++j) {
        const Scalar y = static_cast<Scalar>(Y(i, j));
        out(i, j) = d * (y < -clip ? -clip : (y > clip ? clip : y)) + m;
      }
    }
  }

 private:
  Vector mean_, var_, batch_mean_, batch_var_;
  double count_ = 1.0;
  double eps_ = 1e-5;
  double clip_ = 5.0;
};

}  // namespace learning
}  // namespace aeromanip
