// symmetric_eigenvalues() (geometry/symmetric_eigen.hpp) against matrices of known spectrum
// (Q diag(d) Q^T with a random orthogonal Q from Gram-Schmidt) and against closed forms.
#include <Eigen/LU>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "aeromanip/geometry/symmetric_eigen.hpp"

using namespace aeromanip;

namespace {

// A random orthogonal matrix: Gram-Schmidt (twice, for float's sake) of a Gaussian one.
template <typename S, int K>
Eigen::Matrix<S, K, K> random_orthogonal(std::mt19937_64& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, K, K> M;
  for (int r = 0; r < K; ++r)
    for (int c = 0; c < K; ++c) M(r, c) = n(g);
  for (int pass = 0; pass < 2; ++pass)
    for (int c = 0; c < K; ++c) {
      for (int k = 0; k < c; ++k) M.col(c) -= M.col(k).dot(M.col(c)) * M.col(k);
      M.col(c) /= M.col(c).norm();
    }
  return M.template cast<S>();
}

template <typename S, int K>
void check_known_spectra(int trials) {
  std::mt19937_64 g(1000 + K);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int t = 0; t < trials; ++t) {
    Eigen::Matrix<double, K, 1> d;
    for (int i = 0; i < K; ++i) d(i) = u(g);
    if (t % 4 == 1) d(K - 1) = d(0);               // a repeated eigenvalue
    if (t % 4 == 2) d *= 1e-3;                     // a small matrix
    if (t % 4 == 3) d(0) = std::abs(d(0)) * 1e-6;  // a spread of six decades
    const Eigen::Matrix<S, K, K> Q = random_orthogonal<S, K>(g);
    const Eigen::Matrix<double, K, K> Qd = Q.template cast<double>();
    // The reference spectrum is that of the matrix as rounded to S (built in double from the
    // rounded Q, then rounded once): its eigenvalues differ from d by the rounding of A only.
    const Eigen::Matrix<S, K, K> A = (Qd * d.asDiagonal() * Qd.transpose()).template cast<S>();
    std::sort(d.data(), d.data() + K);
    const Eigen::Matrix<S, K, 1> ev = symmetric_eigenvalues<S, K>(A);
    // Bound: the rounding of Q (orthogonal to ~K eps) and of A (eps |A|) move the eigenvalues
    // by ~K eps |d|_max (Weyl); the method adds a few eps |A|. 20 K eps |d|_max covers both.
    const double bound =
        20.0 * K * double(std::numeric_limits<S>::epsilon()) * d.cwiseAbs().maxCoeff();
    for (int i = 0; i < K; ++i) {
      INFO("K " << K << " trial " << t << " eigenvalue " << i);
      REQUIRE(std::abs(double(ev(i)) - d(i)) <= bound);
    }
    for (int i = 1; i < K; ++i) REQUIRE(ev(i - 1) <= ev(i));  // ascending
  }
}

}  // namespace

TEMPLATE_TEST_CASE("symmetric_eigenvalues: known spectra of sizes 1 to 9", "[geometry][eigen]",
                   float, double) {
  using S = TestType;
  check_known_spectra<S, 1>(4);
  check_known_spectra<S, 2>(40);
  check_known_spectra<S, 3>(40);
  check_known_spectra<S, 4>(40);
  check_known_spectra<S, 6>(40);
  check_known_spectra<S, 9>(40);
}

TEMPLATE_TEST_CASE("symmetric_eigenvalues: closed forms, symmetric part, non-finite input",
                   "[geometry][eigen]", float, double) {
  using S = TestType;
  // 2x2 [[a, b], [b, c]]: (a + c) / 2 -+ hypot((a - c) / 2, b).
  const S a = S(2), b = S(-0.7), c = S(0.5);
  Eigen::Matrix<S, 2, 2> M;
  M << a, b, b, c;
  const auto e2 = symmetric_eigenvalues<S, 2>(M);
  const S mid = (a + c) / S(2), rad = std::hypot((a - c) / S(2), b);
  CHECK(e2(0) == Approx(mid - rad).epsilon(S(10) * std::numeric_limits<S>::epsilon()));
  CHECK(e2(1) == Approx(mid + rad).epsilon(S(10) * std::numeric_limits<S>::epsilon()));
  // Diagonal input comes back sorted, exactly.
  Eigen::Matrix<S, 3, 3> D = Eigen::Matrix<S, 3, 1>(S(3), S(-1), S(2)).asDiagonal();
  CHECK(symmetric_eigenvalues<S, 3>(D) == Eigen::Matrix<S, 3, 1>(S(-1), S(2), S(3)));
  // Only the symmetric part counts: adding an antisymmetric matrix changes nothing.
  Eigen::Matrix<S, 3, 3> W;
  W << 0, S(1), S(-2), S(-1), 0, S(0.5), S(2), S(-0.5), 0;
  Eigen::Matrix<S, 3, 3> P;
  P << S(4), S(1), S(0.5), S(1), S(3), S(-0.2), S(0.5), S(-0.2), S(2);
  CHECK(
      (symmetric_eigenvalues<S, 3>(P) - symmetric_eigenvalues<S, 3>(Eigen::Matrix<S, 3, 3>(P + W)))
          .cwiseAbs()
          .maxCoeff() <= S(8) * std::numeric_limits<S>::epsilon() * S(6));
  // Trace and determinant of P agree with the eigenvalues' sum and product.
  const auto ep = symmetric_eigenvalues<S, 3>(P);
  CHECK(ep.sum() == Approx(P.trace()).epsilon(S(20) * std::numeric_limits<S>::epsilon()));
  CHECK(ep.prod() == Approx(P.determinant()).epsilon(S(50) * std::numeric_limits<S>::epsilon()));
  // Non-finite input: all-NaN eigenvalues (callers test ev > 0 and refuse).
  P(1, 2) = P(2, 1) = std::numeric_limits<S>::quiet_NaN();
  CHECK(symmetric_eigenvalues<S, 3>(P).array().isNaN().all());
}
