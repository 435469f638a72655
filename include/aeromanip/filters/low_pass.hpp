#pragma once
// Discrete low-pass filters on fixed-size vectors, shared by the delay-based estimator
// controller (control/delay_estimator_controller.hpp) and INDI (control/indi.hpp), which must
// pass the differentiated rates and the applied torque through the SAME filter (Smeur, de Croon,
// Chu, "Adaptive incremental nonlinear dynamic inversion for attitude control of micro air
// vehicles", JGCD 2016): a low-pass delays a signal by its group delay, and only an identical
// delay on both terms of Hhat = tau(t-L) - Mbar eta_dd(t-L) keeps them aligned in time.
//
// Both filters run at a fixed rate: coefficients are computed from (cutoff_Hz, dt_s) by
// configure() at set-up time. cutoff_Hz <= 0 means "pass-through" (no filtering). The
// second-order filter is a Butterworth (Q = 1/sqrt(2)) discretised by the bilinear transform
// with frequency pre-warping, in direct form II transposed; the first-order filter is the exact
// ZOH discretisation y += (1 - exp(-2 pi fc dt)) (u - y). configure() zeroes the state; reset(x)
// sets the state to the steady state for a constant input x (no start-up transient). A non-finite
// input is rejected: the state and the output are kept, update() returns false. The caller decides
// what that means. No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/core/config.hpp"

namespace aeromanip {

/// Which low-pass a controller uses on its acceleration and actuator-feedback paths.
enum class LowPassKind { kFirstOrder, kButterworth2 };

/// Exact-ZOH first-order low-pass on N channels.
template <typename Scalar, int N>
class FirstOrderLowPass {
 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  /// Sets the coefficient; false (filter becomes pass-through) if the arguments are not finite
  /// or dt_s <= 0. cutoff_Hz <= 0 is a valid pass-through.
  bool configure(Scalar cutoff_Hz, Scalar dt_s) noexcept {
    using std::expm1;
    if (!is_finite(cutoff_Hz) || !is_finite(dt_s) || !(dt_s > Scalar(0))) {
      alpha_ = Scalar(1);
      return false;
    }
    alpha_ =
        cutoff_Hz > Scalar(0) ? -expm1(-Scalar(2) * kPi<Scalar> * cutoff_Hz * dt_s) : Scalar(1);
    return true;
  }
  /// Set the output (and state) to x.
  void reset(const Vector& x = Vector::Zero()) noexcept { y_ = x; }
  /// One step; false (state kept) for non-finite input.
  bool update(const Vector& u) noexcept {
    if (!u.allFinite()) return false;
    y_ += alpha_ * (u - y_);
    return true;
  }
  /// The filtered value.
  const Vector& output() const noexcept { return y_; }

 private:
  Scalar alpha_ = Scalar(1);
  Vector y_ = Vector::Zero();
};

/// Second-order Butterworth low-pass (bilinear, pre-warped) on N channels.
template <typename Scalar, int N>
class Butterworth2LowPass {
 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  /// Coefficients for cutoff_Hz at sample time dt_s. cutoff_Hz <= 0: pass-through. The cutoff
  /// must be below Nyquist; it is clamped to 0.45 / dt_s (returns false when clamped or when
  /// the arguments are not finite / dt_s <= 0, the latter giving a pass-through).
  bool configure(Scalar cutoff_Hz, Scalar dt_s) noexcept {
    using std::sqrt;
    using std::tan;
    y_.setZero();
    s1_.setZero();
    s2_.setZero();
    if (!is_finite(cutoff_Hz) || !is_finite(dt_s) || !(dt_s > Scalar(0))) {
      set_pass_through();
      return false;
    }
    if (!(cutoff_Hz > Scalar(0))) {
      set_pass_through();
      return true;
    }
    bool ok = true;
    const Scalar f_max = Scalar(0.45) / dt_s;
    if (cutoff_Hz > f_max) {
      cutoff_Hz = f_max;
      ok = false;
    }
    const Scalar K = tan(kPi<Scalar> * cutoff_Hz * dt_s);  // pre-warped analogue cutoff
    const Scalar Q = Scalar(1) / sqrt(Scalar(2));
    const Scalar norm = Scalar(1) / (Scalar(1) + K / Q + K * K);
    b0_ = K * K * norm;
    b1_ = Scalar(2) * b0_;
    b2_ = b0_;
    a1_ = Scalar(2) * (K * K - Scalar(1)) * norm;
    a2_ = (Scalar(1) - K / Q + K * K) * norm;
    return ok;
  }

  /// Steady state for the constant input x (DC gain 1).
  void reset(const Vector& x = Vector::Zero()) noexcept {
    y_ = x;
    // Direct form II transposed steady state: s1 = (b1+b2-a1-a2) x ... solved for y = x.
    s2_ = (b2_ - a2_) * x;
    s1_ = (b1_ - a1_) * x + s2_;
  }

  /// One step; false (state kept) for non-finite input.
  bool update(const Vector& u) noexcept {
    if (!u.allFinite()) return false;
    y_ = b0_ * u + s1_;
    s1_ = b1_ * u - a1_ * y_ + s2_;
    s2_ = b2_ * u - a2_ * y_;
    return true;
  }
  /// The filtered value.
  const Vector& output() const noexcept { return y_; }

 private:
  void set_pass_through() noexcept {
    b0_ = Scalar(1);
    b1_ = b2_ = a1_ = a2_ = Scalar(0);
  }
  Scalar b0_ = Scalar(1), b1_ = Scalar(0), b2_ = Scalar(0), a1_ = Scalar(0), a2_ = Scalar(0);
  Vector y_ = Vector::Zero(), s1_ = Vector::Zero(), s2_ = Vector::Zero();
};

/// Either filter, chosen at configuration time (a switch, not virtual dispatch).
template <typename Scalar, int N>
class LowPass {
 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;
  /// Select the filter kind and set its coefficients; false (pass-through) on invalid arguments.
  bool configure(LowPassKind kind, Scalar cutoff_Hz, Scalar dt_s) noexcept {
    kind_ = kind;
    return kind == LowPassKind::kFirstOrder ? first_.configure(cutoff_Hz, dt_s)
                                            : second_.configure(cutoff_Hz, dt_s);
  }
  /// Set the output (and state) of both filters to x.
  void reset(const Vector& x = Vector::Zero()) noexcept {
    first_.reset(x);
    second_.reset(x);
  }
  /// One step of the selected filter; false (state kept) for non-finite input.
  bool update(const Vector& u) noexcept {
    return kind_ == LowPassKind::kFirstOrder ? first_.update(u) : second_.update(u);
  }
  /// The filtered value of the selected filter.
  const Vector& output() const noexcept {
    return kind_ == LowPassKind::kFirstOrder ? first_.output() : second_.output();
  }

 private:
  LowPassKind kind_ = LowPassKind::kButterworth2;
  FirstOrderLowPass<Scalar, N> first_;
  Butterworth2LowPass<Scalar, N> second_;
};

}  // namespace aeromanip
