// Quaternion/rotation utilities: checked normalisation, the paper's geodesic angle, and the
// 6-/9-number vectorisations (column order pinned).
#include <catch2/catch.hpp>
#include <cmath>

#include "aeromanip/geometry/rotation.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

TEMPLATE_TEST_CASE("normalize_quaternion rejects zero, tiny and non-finite input", "[rotation]",
                   float, double) {
  using S = TestType;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  SECTION("zero") {
    const auto r = normalize_quaternion(Quaternion<S>(S(0), S(0), S(0), S(0)));
    CHECK_FALSE(r.valid);
    CHECK(r.q.coeffs() == Quaternion<S>::Identity().coeffs());
  }
  SECTION("tiny (norm^2 below epsilon)") {
    const S t = std::sqrt(std::numeric_limits<S>::epsilon()) / S(4);
    CHECK_FALSE(normalize_quaternion(Quaternion<S>(t, S(0), S(0), S(0))).valid);
  }
  SECTION("NaN and Inf") {
    CHECK_FALSE(normalize_quaternion(Quaternion<S>(nan, S(0), S(0), S(1))).valid);
    CHECK_FALSE(normalize_quaternion(Quaternion<S>(S(1), inf, S(0), S(0))).valid);
  }
  SECTION("valid input: unit norm, canonical sign, same rotation") {
    for (int i = 0; i < 1000; ++i) {
      const Quaternion<S> u = aeromanip_test::random_quaternion<S>();
      const S scale = aeromanip_test::uniform<S>(S(0.01), S(100)) * (i % 2 ? S(1) : S(-1));
      const auto r = normalize_quaternion(Quaternion<S>(u.coeffs() * scale));
      REQUIRE(r.valid);
      CHECK(r.q.norm() == Approx(S(1)).epsilon(4 * std::numeric_limits<S>::epsilon()));
      CHECK(r.q.w() >= S(0));
      CHECK_NEAR_MAT(r.q.toRotationMatrix(), u.toRotationMatrix(),
                     16 * std::numeric_limits<S>::epsilon());
    }
  }
}

TEMPLATE_TEST_CASE("geodesic_angle equals 2 acos(|q1.q2|) and the AngleAxis angle", "[rotation]",
                   float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (int i = 0; i < 2000; ++i) {
    const Quaternion<S> a = aeromanip_test::random_quaternion<S>();
    const Quaternion<S> b = aeromanip_test::random_quaternion<S>();
    const S ang = geodesic_angle(a, b);
    const S acos_form = S(2) * std::acos(std::min(S(1), std::abs(a.dot(b))));
    // acos loses digits near |dot| = 1 (derivative -> infinity): compare where it is
    // well-conditioned, |dot| < 0.99, and with a bound of eps / sqrt(1 - dot^2).
    if (std::abs(a.dot(b)) < S(0.99)) CHECK(ang == Approx(acos_form).epsilon(64 * eps));
    const Eigen::AngleAxis<S> aa(a.conjugate() * b);
    CHECK(ang ==
          Approx(aa.angle() > kPi<S> ? S(2) * kPi<S> - aa.angle() : aa.angle()).epsilon(64 * eps));
    CHECK(ang >= S(0));
    CHECK(ang <= kPi<S> + 4 * eps);
    // symmetric, and sign-invariant in both arguments
    CHECK(geodesic_angle(b, a) == Approx(ang).epsilon(4 * eps));
    Quaternion<S> mb;
    mb.coeffs() = -b.coeffs();
    CHECK(geodesic_angle(a, mb) == Approx(ang).epsilon(4 * eps));
    // the matrix version agrees
    CHECK(geodesic_angle(a.toRotationMatrix(), b.toRotationMatrix()) ==
          Approx(ang).epsilon(256 * eps).margin(64 * eps));
  }
}

TEMPLATE_TEST_CASE("geodesic_angle keeps relative accuracy for tiny angles", "[rotation]", float,
                   double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (S delta : {S(1e-7), S(1e-5), S(1e-3), S(1e-2)}) {
    for (int i = 0; i < 100; ++i) {
      const Quaternion<S> a = aeromanip_test::random_quaternion<S>();
      const Quaternion<S> b =
          a * so3_exp_quat(Vector3<S>(aeromanip_test::random_axis<S>() * delta));
      INFO("delta " << delta);
      // Each quaternion carries ~eps absolute rounding, so the angle is known to ~4 eps absolute:
      // the atan2 form reaches that bound; the acos form would be off by ~sqrt(eps).
      CHECK(geodesic_angle(a, b) == Approx(delta).margin(16 * eps));
    }
  }
  // Zero up to the rounding of conj(a) * a: exactly 0 when the product is evaluated without
  // fused multiply-adds, a few eps with them (-march=native contracts a*b - c*d into an fma).
  const Quaternion<S> a = aeromanip_test::random_quaternion<S>();
  CHECK(geodesic_angle(a, a) <= 16 * eps);
  CHECK(geodesic_angle(a, a) >= S(0));
}

TEMPLATE_TEST_CASE("geodesic_angle of invalid input is NaN", "[rotation]", float, double) {
  using S = TestType;
  const Quaternion<S> z(S(0), S(0), S(0), S(0));
  const Quaternion<S> n(std::numeric_limits<S>::quiet_NaN(), S(0), S(0), S(0));
  CHECK(std::isnan(geodesic_angle(n, Quaternion<S>::Identity())));
  // zero quaternion: atan2(0, 0) = 0 by IEEE; documented as "NaN for non-finite", zero gives 0
  CHECK(geodesic_angle(z, Quaternion<S>::Identity()) == S(0));
}

TEMPLATE_TEST_CASE("rotation_to_6d takes the first two COLUMNS, column-major", "[rotation]", float,
                   double) {
  using S = TestType;
  Matrix3<S> M;
  M << S(0), S(3), S(6),  //
      S(1), S(4), S(7),   //
      S(2), S(5), S(8);   // entry value = its column-major index
  const Vector6<S> v6 = rotation_to_6d(M);
  const Vector9<S> v9 = rotation_to_9d(M);
  for (int i = 0; i < 6; ++i) CHECK(v6(i) == S(i));
  for (int i = 0; i < 9; ++i) CHECK(v9(i) == S(i));
  // A rotation whose rows differ from its columns: the 6-d vector must equal its columns.
  const Matrix3<S> R = so3_exp(Vector3<S>(S(0.3), S(-0.5), S(1.1)));
  const Vector6<S> r6 = rotation_to_6d(R);
  CHECK(r6.template head<3>() == R.col(0));
  CHECK(r6.template tail<3>() == R.col(1));
  CHECK_FALSE(r6.template head<3>().isApprox(R.row(0).transpose()));
}

TEMPLATE_TEST_CASE("rotation_from_6d inverts rotation_to_6d and rejects degenerate input",
                   "[rotation]", float, double) {
  using S = TestType;
  for (int i = 0; i < 1000; ++i) {
    const Matrix3<S> R = aeromanip_test::random_quaternion<S>().toRotationMatrix();
    const auto back = rotation_from_6d(rotation_to_6d(R));
    REQUIRE(back.valid);
    CHECK_NEAR_MAT(back.R, R, 16 * std::numeric_limits<S>::epsilon());
    // Gram-Schmidt of a perturbed, scaled input is still a proper rotation.
    Vector6<S> noisy = rotation_to_6d(R) * S(3);
    noisy += aeromanip_test::uniform_vector<S, 6>(S(-0.2), S(0.2));
    const auto g = rotation_from_6d(noisy);
    REQUIRE(g.valid);
    CHECK_NEAR_MAT(Matrix3<S>(g.R.transpose() * g.R), Matrix3<S>::Identity(),
                   16 * std::numeric_limits<S>::epsilon());
    CHECK(g.R.determinant() == Approx(S(1)).epsilon(16 * std::numeric_limits<S>::epsilon()));
  }
  Vector6<S> parallel;
  parallel << S(1), S(2), S(3), S(2), S(4), S(6);
  CHECK_FALSE(rotation_from_6d(parallel).valid);
  CHECK_FALSE(rotation_from_6d(Vector6<S>::Zero()).valid);
  Vector6<S> nan = Vector6<S>::Ones();
  nan(4) = std::numeric_limits<S>::quiet_NaN();
  const auto r = rotation_from_6d(nan);
  CHECK_FALSE(r.valid);
  CHECK(r.R == Matrix3<S>::Identity());
}

TEMPLATE_TEST_CASE("orthonormalize projects to SO(3)", "[rotation]", float, double) {
  using S = TestType;
  const Matrix3<S> R = so3_exp(Vector3<S>(S(0.2), S(0.1), S(-0.4)));
  Matrix3<S> M = R;
  M(0, 1) += S(1e-3);
  const auto o = orthonormalize(M);
  REQUIRE(o.valid);
  CHECK_NEAR_MAT(Matrix3<S>(o.R.transpose() * o.R), Matrix3<S>::Identity(),
                 16 * std::numeric_limits<S>::epsilon());
  CHECK(geodesic_angle(o.R, R) < S(2e-3));
  M(2, 2) = std::numeric_limits<S>::infinity();
  CHECK_FALSE(orthonormalize(M).valid);
}

TEMPLATE_TEST_CASE("rotation utilities do not allocate", "[rotation]", float, double) {
  using S = TestType;
  const Quaternion<S> a = aeromanip_test::random_quaternion<S>();
  const Quaternion<S> b = aeromanip_test::random_quaternion<S>();
  aeromanip_test::AllocationGuard guard;
  const S ang = geodesic_angle(a, b);
  const auto n = normalize_quaternion(a);
  const auto r = rotation_from_6d(rotation_to_6d(b.toRotationMatrix()));
  CHECK(guard.count() == 0);
  CHECK(std::isfinite(ang));
  CHECK(n.valid);
  CHECK(r.valid);
}
