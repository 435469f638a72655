#pragma once
// Eigenvalues of a small symmetric matrix by the cyclic Jacobi method, for the set-up-time
// checks of the library (inertia validity, the delay-based estimator's stability over a design
// range): fixed size, no heap, no exceptions, float and double.
//
// Each sweep applies one plane rotation per off-diagonal pair (p, q), chosen so that it zeroes
// A(p, q) (t = sgn(theta) / (|theta| + hypot(theta, 1)), theta = (A(q,q) - A(p,p)) / (2 A(p,q)));
// the off-diagonal mass falls quadratically once it is small, so a K <= 9 matrix converges in a
// handful of sweeps. The sweeps stop when the off-diagonal Frobenius norm is below machine
// epsilon times the whole norm (or after 50); the eigenvalues are then the diagonal, sorted
// ascending, accurate to a few epsilon times ||A||. Only the symmetric part (A + A^T) / 2 is
// used; non-finite input gives all-NaN eigenvalues.
//
// Eigen's SelfAdjointEigenSolver gives the same numbers, but instantiating it for fixed sizes
// costs several seconds of compile time per size and scalar in GCC (13 s for the 4x4 float and
// double pair), paid in every translation unit that validates an arm model.

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace aeromanip {

/// Eigenvalues of the symmetric part of A, ascending (see the header comment).
template <typename Scalar, int K>
inline Eigen::Matrix<Scalar, K, 1> symmetric_eigenvalues(
    const Eigen::Matrix<Scalar, K, K>& A_in) noexcept {
  static_assert(K >= 1, "a matrix has at least one row");
  using std::abs;
  using std::hypot;
  using std::sqrt;
  if (!A_in.allFinite())
    return Eigen::Matrix<Scalar, K, 1>::Constant(std::numeric_limits<Scalar>::quiet_NaN());
  Eigen::Matrix<Scalar, K, K> A = Scalar(0.5) * (A_in + A_in.transpose());
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  for (int sweep = 0; sweep < 50; ++sweep) {
    Scalar off = Scalar(0), total = Scalar(0);
    for (int r = 0; r < K; ++r)
      for (int c = 0; c < K; ++c) {
        const Scalar a2 = A(r, c) * A(r, c);
        total += a2;
        if (r != c) off += a2;
      }
    if (!(off > eps * eps * total)) break;  // converged
    for (int p = 0; p < K - 1; ++p)
      for (int q = p + 1; q < K; ++q) {
        const Scalar apq = A(p, q);
        if (apq == Scalar(0)) continue;
        const Scalar theta = (A(q, q) - A(p, p)) / (Scalar(2) * apq);
        const Scalar t =
            (theta >= Scalar(0) ? Scalar(1) : Scalar(-1)) / (abs(theta) + hypot(theta, Scalar(1)));
        const Scalar c = Scalar(1) / sqrt(t * t + Scalar(1));
        const Scalar s = t * c;
        for (int k = 0; k < K; ++k) {  // A J
          const Scalar akp = A(k, p), akq = A(k, q);
          A(k, p) = c * akp - s * akq;
          A(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < K; ++k) {  // J^T (A J)
          const Scalar apk = A(p, k), aqk = A(q, k);
          A(p, k) = c * apk - s * aqk;
          A(q, k) = s * apk + c * aqk;
        }
      }
  }
  Eigen::Matrix<Scalar, K, 1> ev = A.diagonal();
  for (int i = 1; i < K; ++i) {  // insertion sort, ascending
    const Scalar x = ev(i);
    int j = i - 1;
    while (j >= 0 && ev(j) > x) {
      ev(j + 1) = ev(j);
      --j;
    }
    ev(j + 1) = x;
  }
  return ev;
}

}  // namespace aeromanip
