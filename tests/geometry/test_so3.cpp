// SO(3): hat/vee, exp/log against Eigen::AngleAxis (an independent implementation), round trips
// over random, tiny and near-pi angles, and the Jacobians against central differences.
#include <catch2/catch.hpp>
#include <cmath>

#include "aeromanip/geometry/so3.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;
using aeromanip_test::tol;

namespace {

// Angles covering the interesting regimes: exact zero, deep inside the Taylor branch, around the
// branch switch, generic, and just below / at pi.
template <typename S>
std::vector<S> test_angles() {
  return {S(0),   S(1e-12), S(1e-8), S(1e-5), S(1e-3),          S(0.02),          S(0.3),
          S(0.4), S(1),     S(2),    S(3),    kPi<S> - S(1e-3), kPi<S> - S(1e-5), kPi<S>};
}

template <typename S>
Vector3<S> random_rotation_vector(S angle) {
  return aeromanip_test::random_axis<S>() * angle;
}

}  // namespace

TEMPLATE_TEST_CASE("hat and vee are inverse and hat is the cross product", "[so3]", float, double) {
  using S = TestType;
  for (int i = 0; i < 1000; ++i) {
    const Vector3<S> w = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    const Vector3<S> v = aeromanip_test::uniform_vector<S, 3>(S(-3), S(3));
    CHECK_NEAR_MAT(hat(w) * v, w.cross(v), 10 * tol<S>());
    CHECK(vee(hat(w)) == w);
    CHECK_NEAR_MAT(Matrix3<S>(hat(w) + hat(w).transpose()), Matrix3<S>::Zero(), 0);
  }
}

TEMPLATE_TEST_CASE("so3_exp matches Eigen::AngleAxis at every angle regime", "[so3]", float,
                   double) {
  using S = TestType;
  for (S angle : test_angles<S>()) {
    for (int i = 0; i < 200; ++i) {
      const Vector3<S> axis = aeromanip_test::random_axis<S>();
      const Matrix3<S> expected = Eigen::AngleAxis<S>(angle, axis).toRotationMatrix();
      INFO("angle " << angle);
      // Both are O(1) entries built from sin/cos: a few ulps apart.
      CHECK_NEAR_MAT(so3_exp(Vector3<S>(axis * angle)), expected,
                     8 * std::numeric_limits<S>::epsilon());
      const Quaternion<S> q = so3_exp_quat(Vector3<S>(axis * angle));
      CHECK(q.norm() == Approx(S(1)).epsilon(8 * std::numeric_limits<S>::epsilon()));
      CHECK_NEAR_MAT(q.toRotationMatrix(), expected, 8 * std::numeric_limits<S>::epsilon());
    }
  }
}

TEMPLATE_TEST_CASE("so3_log inverts so3_exp, accurate near 0 and near pi", "[so3]", float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (S angle : test_angles<S>()) {
    if (angle >= kPi<S>) continue;  // the axis sign is ambiguous at exactly pi (tested below)
    for (int i = 0; i < 200; ++i) {
      const Vector3<S> w = random_rotation_vector(angle);
      const Vector3<S> back = so3_log(so3_exp(w));
      INFO("angle " << angle);
      // exp rounds each entry of R to ~eps; log goes through Shepperd's quaternion and atan2,
      // whose w = cos(t/2) comes from the antisymmetric part near pi, so the angle and the axis
      // are both recovered to a small multiple of eps at every angle (no 1/(pi - t) blow-up).
      const S bound = S(64) * eps;
      CHECK_NEAR_MAT(back, w, bound);
      if (angle > S(0) && angle < S(1e-3)) {
        // relative accuracy for tiny angles
        CHECK(back.norm() == Approx(angle).epsilon(S(16) * eps));
      }
    }
  }
}

TEMPLATE_TEST_CASE("so3_exp(so3_log(R)) reproduces R for random and half-turn rotations", "[so3]",
                   float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (int i = 0; i < 2000; ++i) {
    const Matrix3<S> R = aeromanip_test::random_quaternion<S>().toRotationMatrix();
    const Vector3<S> w = so3_log(R);
    CHECK(w.norm() <= kPi<S> + S(4) * eps);
    CHECK_NEAR_MAT(so3_exp(w), R, 32 * eps);
  }
  // Exactly pi: both axis signs are valid; the rotation must be reproduced.
  for (int i = 0; i < 200; ++i) {
    const Vector3<S> axis = aeromanip_test::random_axis<S>();
    const Matrix3<S> R = Eigen::AngleAxis<S>(kPi<S>, axis).toRotationMatrix();
    const Vector3<S> w = so3_log(R);
    CHECK(w.norm() == Approx(kPi<S>).epsilon(16 * eps));
    CHECK(std::abs(w.normalized().dot(axis)) == Approx(S(1)).epsilon(64 * eps));
    CHECK_NEAR_MAT(so3_exp(w), R, 32 * eps);
  }
}

TEMPLATE_TEST_CASE("so3_log_quat treats q and -q alike", "[so3]", float, double) {
  using S = TestType;
  for (int i = 0; i < 500; ++i) {
    const Quaternion<S> q = aeromanip_test::random_quaternion<S>();
    Quaternion<S> mq;
    mq.coeffs() = -q.coeffs();
    CHECK_NEAR_MAT(so3_log_quat(q), so3_log_quat(mq), 0);
  }
}

namespace {
// Central-difference right Jacobian: column i = Log(Exp(w)^T Exp(w + h e_i)) - Log(Exp(w)^T Exp(w -
// h e_i)) / 2h.
Eigen::Matrix3d fd_right_jacobian(const Eigen::Vector3d& w, double h) {
  Eigen::Matrix3d J;
  const Eigen::Matrix3d Rt = so3_exp(w).transpose();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(i) * h;
    J.col(i) = (so3_log(Eigen::Matrix3d(Rt * so3_exp(Eigen::Vector3d(w + d)))) -
                so3_log(Eigen::Matrix3d(Rt * so3_exp(Eigen::Vector3d(w - d))))) /
               (2 * h);
  }
  return J;
}
Eigen::Matrix3d fd_left_jacobian(const Eigen::Vector3d& w, double h) {
  Eigen::Matrix3d J;
  const Eigen::Matrix3d Rt = so3_exp(w).transpose();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d::Unit(i) * h;
    J.col(i) = (so3_log(Eigen::Matrix3d(so3_exp(Eigen::Vector3d(w + d)) * Rt)) -
                so3_log(Eigen::Matrix3d(so3_exp(Eigen::Vector3d(w - d)) * Rt))) /
               (2 * h);
  }
  return J;
}
}  // namespace

TEST_CASE("SO(3) Jacobians match central differences (double)", "[so3][jacobian]") {
  // h = 1e-5: truncation O(h^2) ~ 1e-10, round-off eps/h ~ 2e-11; tolerance 1e-8.
  const double h = 1e-5;
  for (double angle : test_angles<double>()) {
    if (angle > kPi<double> - 1e-3) continue;  // FD steps would cross pi, where Log jumps
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d w = random_rotation_vector(angle);
      INFO("angle " << angle);
      CHECK_NEAR_MAT(so3_right_jacobian(w), fd_right_jacobian(w, h), 1e-8);
      CHECK_NEAR_MAT(so3_left_jacobian(w), fd_left_jacobian(w, h), 1e-8);
      CHECK_NEAR_MAT(Eigen::Matrix3d(so3_left_jacobian(w) * so3_left_jacobian_inverse(w)),
                     Eigen::Matrix3d::Identity(), 1e-12);
      CHECK_NEAR_MAT(Eigen::Matrix3d(so3_right_jacobian(w) * so3_right_jacobian_inverse(w)),
                     Eigen::Matrix3d::Identity(), 1e-12);
      CHECK_NEAR_MAT(so3_left_jacobian(w), so3_right_jacobian(Eigen::Vector3d(-w)), 1e-15);
    }
  }
}

TEST_CASE("float SO(3) functions agree with the double implementation", "[so3][float]") {
  // The float code path (and its wider Taylor branch, t^2 < 0.16) against double as reference:
  // outputs are O(1), so a few float ulps.
  for (double angle : test_angles<double>()) {
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector3d wd = random_rotation_vector(angle);
      const Eigen::Vector3f wf = wd.cast<float>();
      const Eigen::Vector3d wfd = wf.cast<double>();  // the exact float input, in double
      INFO("angle " << angle);
      const double e = 16 * static_cast<double>(std::numeric_limits<float>::epsilon());
      CHECK_NEAR_MAT(so3_exp(wf), so3_exp(wfd), e);
      CHECK_NEAR_MAT(so3_right_jacobian(wf), so3_right_jacobian(wfd), e);
      CHECK_NEAR_MAT(so3_left_jacobian(wf), so3_left_jacobian(wfd), e);
      if (angle < 3.0) {
        // Jl^-1 grows like 1/(2 pi - t) sin terms; stays O(1) for t < 3.
        CHECK_NEAR_MAT(so3_left_jacobian_inverse(wf), so3_left_jacobian_inverse(wfd), 4 * e);
      }
    }
  }
}

TEST_CASE("Taylor branches join the closed forms continuously", "[so3]") {
  // Just below and just above the switch point the coefficients agree to round-off.
  const double t2 = detail::series_threshold_sq<double>();
  const auto below = detail::rodrigues_coeffs<double>(t2 * (1 - 1e-12));
  const auto above = detail::rodrigues_coeffs<double>(t2 * (1 + 1e-12));
  CHECK(below.a == Approx(above.a).epsilon(1e-13));
  CHECK(below.b == Approx(above.b).epsilon(1e-13));
  CHECK(below.c == Approx(above.c).epsilon(1e-11));
  const double t2f = static_cast<double>(detail::series_threshold_sq<float>());
  const auto bf = detail::rodrigues_coeffs<float>(static_cast<float>(t2f * (1 - 1e-6)));
  const auto af = detail::rodrigues_coeffs<float>(static_cast<float>(t2f * (1 + 1e-6)));
  CHECK(bf.a == Approx(af.a).epsilon(1e-6));
  CHECK(bf.b == Approx(af.b).epsilon(1e-6));
  CHECK(bf.c == Approx(af.c).epsilon(1e-5));
}

TEMPLATE_TEST_CASE("SO(3) maps do not allocate and propagate NaN visibly", "[so3]", float, double) {
  using S = TestType;
  const Vector3<S> w(S(0.1), S(-0.2), S(0.3));
  aeromanip_test::AllocationGuard guard;
  const Matrix3<S> R = so3_exp(w);
  const Vector3<S> back = so3_log(R);
  const Matrix3<S> J = so3_right_jacobian(w) * so3_left_jacobian_inverse(w);
  CHECK(guard.count() == 0);
  CHECK(back.allFinite());
  CHECK(J.allFinite());
  const Vector3<S> bad(std::numeric_limits<S>::quiet_NaN(), S(0), S(0));
  CHECK_FALSE(so3_exp(bad).allFinite());
}
