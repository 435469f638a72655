#pragma once
// Backward-difference differentiator: d[k] = (x[k] - x[k-1]) / dt. The first sample after
// reset() has no history and returns zero derivative with ready() false, so a controller never
// sees the spike (x[0] - 0)/dt. Non-finite x or dt_s <= 0 leaves the state unchanged and
// returns false. For ZOH-actuated plants the backward difference of a measured rate is exactly
// the mean acceleration over the last interval, i.e. the acceleration the torque applied over
// that interval produced (the pairing the delay-based estimator needs). No heap.

#include <Eigen/Core>

#include "aeromanip/core/config.hpp"
#include "aeromanip/filters/low_pass.hpp"

namespace aeromanip {

/// Backward difference d[k] = (x[k] - x[k-1]) / dt on N channels (see the header comment).
template <typename Scalar, int N>
class BackwardDifference {
 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  /// Back to the freshly constructed state (no history, zero derivative).
  void reset() noexcept {
    x_prev_.setZero();
    d_.setZero();
    ready_ = false;
    have_prev_ = false;
  }

  /// Differences x against the previous accepted sample; false (state kept) on bad input.
  bool update(const Vector& x, Scalar dt_s) noexcept {
    if (!x.allFinite() || !is_finite(dt_s) || !(dt_s > Scalar(0))) return false;
    if (ready_) {
      d_ = (x - x_prev_) / dt_s;
    } else {
      d_.setZero();
    }
    x_prev_ = x;
    have_prev_ = ready_;
    ready_ = true;
    return true;
  }

  /// The last difference (zero until two samples were seen).
  const Vector& derivative() const noexcept { return d_; }
  /// True once derivative() is an actual difference (two samples seen).
  bool valid() const noexcept { return have_prev_; }
  /// Forget the previous sample (e.g. after a time jump) without clearing the output.
  void restart() noexcept {
    ready_ = false;
    have_prev_ = false;
  }

 private:
  Vector x_prev_ = Vector::Zero();
  Vector d_ = Vector::Zero();
  bool ready_ = false;
  bool have_prev_ = false;
};

/// Backward difference followed by a low-pass (ZOH first order or Butterworth): the derivative
/// of a reference that arrives piecewise constant (100 Hz policy into a 300 Hz inner loop),
/// where a raw difference would be a spike every third step. The filter restarts at the first
/// real difference so the output has no start-up transient.
template <typename Scalar, int N>
class FilteredDerivative {
 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;
  /// Configure the low-pass; false (pass-through) on invalid arguments, see LowPass::configure().
  bool configure(LowPassKind kind, Scalar cutoff_Hz, Scalar dt_s) noexcept {
    return lpf_.configure(kind, cutoff_Hz, dt_s);
  }
  /// Back to the freshly constructed state; the configuration is kept.
  void reset() noexcept {
    diff_.reset();
    lpf_.reset();
    primed_ = false;
  }
  /// Forget history (time jump) but keep the configuration.
  void restart() noexcept { reset(); }
  /// One sample x taken dt_s after the previous one; false (state kept) on non-finite x or dt_s <=
  /// 0.
  bool update(const Vector& x, Scalar dt_s) noexcept {
    if (!diff_.update(x, dt_s)) return false;
    if (!diff_.valid()) return true;  // first sample: derivative stays zero
    if (!primed_) {
      lpf_.reset(Vector::Zero());
      primed_ = true;
    }
    return lpf_.update(diff_.derivative());
  }
  /// The filtered derivative (zero until the first real difference).
  Vector derivative() const noexcept { return primed_ ? lpf_.output() : Vector::Zero(); }

 private:
  BackwardDifference<Scalar, N> diff_;
  LowPass<Scalar, N> lpf_;
  bool primed_ = false;
};

}  // namespace aeromanip
