#pragma once
// aeromanip core configuration: assertion macro, scalar constants, finiteness helpers.
//
// Error policy (see docs/conventions.md): nothing in include/ throws or allocates on a control
// path. AEROMANIP_ASSERT is for programmer errors only (wrong sizes, violated preconditions that
// a caller can check); it is compiled out under NDEBUG and can be overridden by defining
// AEROMANIP_ASSERT before including any aeromanip header (e.g. to route into a firmware
// fault handler). Numerical trouble (NaN input, degenerate geometry) is never an assertion: it
// is handled inside the algorithm and reported through a `valid` / `degenerate` flag.

#include <Eigen/Core>
#include <cmath>
#include <limits>

#ifndef AEROMANIP_ASSERT
#ifdef NDEBUG
#define AEROMANIP_ASSERT(cond) ((void)0)
#else
#include <cstdlib>
#define AEROMANIP_ASSERT(cond) ((cond) ? (void)0 : std::abort())
#endif
#endif

namespace aeromanip {

/// pi in the requested precision.
template <typename Scalar>
constexpr Scalar kPi = Scalar(3.141592653589793238462643383279502884L);

/// Standard gravity [m/s^2]; the world z axis points up, gravity is -kGravity * e_z.
template <typename Scalar>
constexpr Scalar kGravity = Scalar(9.80665L);

/// Threshold below which rotation angles use Taylor expansions instead of closed forms.
/// sqrt(epsilon) keeps the truncation error of a 2-term series below epsilon.
template <typename Scalar>
inline Scalar small_angle_threshold() {
  using std::sqrt;
  return sqrt(std::numeric_limits<Scalar>::epsilon());
}

/// True when every coefficient of an Eigen expression is finite (no NaN, no Inf).
template <typename Derived>
inline bool all_finite(const Eigen::DenseBase<Derived>& x) {
  return x.allFinite();
}

/// True when a scalar is finite.
template <typename Scalar>
inline bool is_finite(Scalar x) {
  using std::isfinite;
  return isfinite(x);
}

/// Clamp x to [lo, hi]; NaN maps to lo so the result is always inside the interval.
template <typename Scalar>
inline Scalar clamp_finite(Scalar x, Scalar lo, Scalar hi) {
  if (!(x >= lo)) return lo;  // also catches NaN
  if (x > hi) return hi;
  return x;
}

}  // namespace aeromanip
