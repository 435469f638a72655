// Tests for control/mellinger.hpp: exact reproduction of the commanded acceleration for random
// commands inside the limits, the documented edge cases, and the attitude errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

namespace {
template <typename S>
bool is_rotation(const Matrix3<S>& R, S eps) {
  return (R.transpose() * R - Matrix3<S>::Identity()).cwiseAbs().maxCoeff() < eps &&
         std::abs(R.determinant() - S(1)) < eps;
}
}  // namespace

TEMPLATE_TEST_CASE("Mellinger decomposition reproduces the commanded acceleration", "[mellinger]",
                   float, double) {
  using S = TestType;
  MellingerParams<S> p;
  p.mass_kg = S(3);
  REQUIRE(p.valid());
  aeromanip_test::rng(11);
  int checked = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vector3<S> a = aeromanip_test::uniform_vector<S, 3>(S(-6), S(6));
    const S yaw = aeromanip_test::uniform<S>(-kPi<S>, kPi<S>);
    aeromanip_test::AllocationGuard guard;
    const auto d = mellinger_decompose(a, yaw, p);
    REQUIRE(guard.count() == 0);
    REQUIRE(d.valid);
    REQUIRE(is_rotation(d.R_WB_d, tol<S>()));
    if (d.min_thrust || d.tilt_limited || d.saturated) continue;
    ++checked;
    // T R e_z / m - g e_z = a: |a| <= ~16 m/s^2, the chain is a few products of O(1) numbers,
    // so tol() (1e3 eps) of the acceleration scale (|a| + g) bounds the round-off.
    const Vector3<S> a_back =
        d.thrust_N * d.R_WB_d.col(2) / p.mass_kg - kGravity<S> * Vector3<S>::UnitZ();
    INFO("a = " << a.transpose() << "  back = " << a_back.transpose());
    REQUIRE((a_back - a).norm() <= tol<S>() * (a.norm() + kGravity<S>));
    // Yaw (M&K eq. 7): x_C = (cos yaw, sin yaw, 0) lies in the x_B,d - z_B,d plane, on the
    // +x_B side, i.e. y_B,d . x_C = 0 and x_B,d . x_C > 0.
    const Vector3<S> x_C(std::cos(yaw), std::sin(yaw), S(0));
    REQUIRE(std::abs(d.R_WB_d.col(1).dot(x_C)) <= S(10) * tol<S>());
    REQUIRE(d.R_WB_d.col(0).dot(x_C) > S(0));
    // u1 of Mellinger (projection) equals T_d at the desired attitude.
    REQUIRE(d.thrust_projected_N(d.R_WB_d) == Approx(d.thrust_N).epsilon(tol<S>()));
  }
  REQUIRE(checked > 1000);  // most random commands are inside the limits
}

TEMPLATE_TEST_CASE("Mellinger edge cases", "[mellinger]", float, double) {
  using S = TestType;
  MellingerParams<S> p;
  const S g = kGravity<S>;
  SECTION("thrust vector near zero or pointing down -> level, minimum thrust") {
    for (const S az : {-g, -g - S(1e-6), S(-20)}) {
      const auto d = mellinger_decompose(Vector3<S>(0, 0, az), S(0.4), p);
      REQUIRE(d.valid);
      REQUIRE(d.min_thrust);
      REQUIRE(d.thrust_N == Approx(p.thrust_min_N));
      REQUIRE(d.R_WB_d.col(2).isApprox(Vector3<S>::UnitZ(), tol<S>()));
      REQUIRE(euler_zyx_from_rotation(d.R_WB_d)(2) == Approx(S(0.4)));
    }
    // Pointing down with a horizontal part: tilted at most max_tilt, never inverted.
    const auto d = mellinger_decompose(Vector3<S>(5, 0, -30), S(0), p);
    REQUIRE(d.min_thrust);
    REQUIRE(d.R_WB_d(2, 2) >= std::cos(p.max_tilt_rad) - tol<S>());
  }
  SECTION("maximum tilt keeps the vertical component and the horizontal direction") {
    const Vector3<S> a(30, -40, 0);  // 79 deg demanded
    const auto d = mellinger_decompose(a, S(0), p);
    REQUIRE(d.tilt_limited);
    const Vector3<S> z = d.R_WB_d.col(2);
    REQUIRE(std::acos(z.z()) == Approx(p.max_tilt_rad).epsilon(S(10) * tol<S>()));
    REQUIRE(d.thrust_vector_W_N.z() == Approx(p.mass_kg * g).epsilon(tol<S>()));
    REQUIRE(std::atan2(z.y(), z.x()) == Approx(std::atan2(a.y(), a.x())).epsilon(tol<S>()));
  }
  SECTION("collective saturation keeps the direction") {
    const auto d = mellinger_decompose(Vector3<S>(1, 0, 40), S(0), p);
    REQUIRE(d.saturated);
    REQUIRE(d.thrust_N == p.thrust_max_N);
  }
  SECTION("desired yaw aligned with the thrust axis") {
    MellingerParams<S> q = p;
    q.max_tilt_rad = kPi<S> / S(2) - S(1e-3);  // allow an almost horizontal thrust axis
    // Strong acceleration along x_C = (cos yaw, sin yaw): z_B,d almost equals x_C.
    const S yaw = S(0.3);
    const Vector3<S> a = S(2000) * Vector3<S>(std::cos(yaw), std::sin(yaw), 0);
    const auto d = mellinger_decompose(a, yaw, q);
    REQUIRE(d.yaw_degenerate);
    REQUIRE(d.R_WB_d.allFinite());
    REQUIRE(is_rotation(d.R_WB_d, tol<S>()));
    // The body y axis stays along y_C: the yaw intent is kept through the other construction.
    REQUIRE(d.R_WB_d.col(1).dot(Vector3<S>(-std::sin(yaw), std::cos(yaw), 0)) > S(0.99));
  }
  SECTION("non-finite input -> level hover at yaw_d, invalid") {
    const S nan = std::numeric_limits<S>::quiet_NaN();
    const auto d = mellinger_decompose(Vector3<S>(nan, 0, 0), S(0.2), p);
    REQUIRE_FALSE(d.valid);
    REQUIRE(d.R_WB_d.allFinite());
    REQUIRE(d.thrust_N == Approx(p.mass_kg * g));
    const auto e = mellinger_decompose(Vector3<S>(0, 0, 0), std::numeric_limits<S>::infinity(), p);
    REQUIRE_FALSE(e.valid);
    REQUIRE(e.R_WB_d.isApprox(Matrix3<S>::Identity()));
  }
  SECTION("absurdly large finite input: a rotation, the collective saturated, direction kept") {
    // Without the scaling, float's |f|^2 overflows from about 1e19 N: a degenerate attitude
    // (determinant 0) at 1e20 m/s^2 and NaN near the largest float.
    const S big[] = {S(1e7), S(1e20), std::numeric_limits<S>::max() / S(2)};
    const auto ref = mellinger_decompose(Vector3<S>(S(1e6), S(-1e6), S(1e6)), S(0.3), p);
    for (const S a : big) {
      INFO("a = " << a);
      const auto d = mellinger_decompose(Vector3<S>(a, -a, a), S(0.3), p);
      REQUIRE(d.valid);
      REQUIRE(d.R_WB_d.allFinite());
      REQUIRE(is_rotation(d.R_WB_d, tol<S>()));
      REQUIRE(d.saturated);
      REQUIRE(d.thrust_N == p.thrust_max_N);
      REQUIRE((d.R_WB_d - ref.R_WB_d).cwiseAbs().maxCoeff() < tol<S>());
    }
  }
  SECTION("invalid params are rejected at configuration time") {
    MellingerParams<S> q = p;
    q.max_tilt_rad = kPi<S>;
    REQUIRE_FALSE(q.valid());
    q = p;
    q.thrust_min_N = S(0);
    REQUIRE_FALSE(q.valid());
  }
}

TEMPLATE_TEST_CASE("Mellinger attitude errors", "[mellinger]", float, double) {
  using S = TestType;
  aeromanip_test::rng(12);
  for (int k = 0; k < 200; ++k) {
    const Matrix3<S> R_d = aeromanip_test::random_quaternion<S>().toRotationMatrix();
    // Small rotation phi in {B}: R = R_d exp(phi) gives e_R = phi + O(|phi|^3) (vee of sin).
    const Vector3<S> phi = aeromanip_test::uniform_vector<S, 3>(S(-0.01), S(0.01));
    const Matrix3<S> R = R_d * so3_exp(phi);
    const Vector3<S> w_d = aeromanip_test::uniform_vector<S, 3>(S(-1), S(1));
    const auto e = mellinger_attitude_errors(R, R_d, Vector3<S>::Zero().eval(), w_d);
    REQUIRE((e.e_R - phi).norm() <= S(1e-6) + S(10) * tol<S>());
    REQUIRE((e.e_omega + R.transpose() * R_d * w_d).norm() <= tol<S>());
  }
}
