// ZYX Euler angles: against an AngleAxis product, round trips over random and near-gimbal-lock
// rotations, the documented lock behaviour, and the Euler-rate maps against finite differences.
#include <catch2/catch.hpp>
#include <cmath>

#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/rotation.hpp"
#include "support/alloc_counter.hpp"
#include "support/matchers.hpp"

using namespace aeromanip;

TEMPLATE_TEST_CASE("rotation_from_euler_zyx is Rz(yaw) Ry(pitch) Rx(roll)", "[euler]", float,
                   double) {
  using S = TestType;
  for (int i = 0; i < 1000; ++i) {
    const Vector3<S> rpy = aeromanip_test::uniform_vector<S, 3>(S(-4), S(4));
    const Matrix3<S> expected = (Eigen::AngleAxis<S>(rpy(2), Vector3<S>::UnitZ()) *
                                 Eigen::AngleAxis<S>(rpy(1), Vector3<S>::UnitY()) *
                                 Eigen::AngleAxis<S>(rpy(0), Vector3<S>::UnitX()))
                                    .toRotationMatrix();
    CHECK_NEAR_MAT(rotation_from_euler_zyx(rpy), expected, 16 * std::numeric_limits<S>::epsilon());
  }
}

TEMPLATE_TEST_CASE("Euler angles round-trip away from the lock", "[euler]", float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  for (int i = 0; i < 3000; ++i) {
    const Vector3<S> rpy(aeromanip_test::uniform<S>(-kPi<S>, kPi<S>),
                         aeromanip_test::uniform<S>(S(-1.5), S(1.5)),
                         aeromanip_test::uniform<S>(-kPi<S>, kPi<S>));
    const Vector3<S> back = euler_zyx_from_rotation(rotation_from_euler_zyx(rpy));
    // |cos(pitch)| >= cos(1.5) = 0.07: roll/yaw conditioning eps / cos(pitch) <= 14 eps.
    for (int k = 0; k < 3; ++k) {
      CHECK(std::abs(wrap_angle(back(k) - rpy(k))) <= S(256) * eps);
    }
  }
}

TEMPLATE_TEST_CASE("euler_zyx_from_rotation reproduces R everywhere, including the lock", "[euler]",
                   float, double) {
  using S = TestType;
  const S eps = std::numeric_limits<S>::epsilon();
  SECTION("random rotations") {
    for (int i = 0; i < 3000; ++i) {
      const Matrix3<S> R = aeromanip_test::random_quaternion<S>().toRotationMatrix();
      const Vector3<S> rpy = euler_zyx_from_rotation(R);
      CHECK(std::abs(rpy(1)) <= kPi<S> / S(2) + eps);
      CHECK(std::abs(rpy(0)) <= kPi<S> + eps);
      CHECK(std::abs(rpy(2)) <= kPi<S> + eps);
      CHECK_NEAR_MAT(rotation_from_euler_zyx(rpy), R, 32 * eps);
    }
  }
  SECTION("near and at pitch = +-pi/2") {
    for (S sign : {S(1), S(-1)}) {
      for (S gap : {S(0), S(1e-12), S(1e-9), S(1e-6), S(1e-4), S(1e-2)}) {
        for (int i = 0; i < 100; ++i) {
          const Vector3<S> rpy_in(aeromanip_test::uniform<S>(-kPi<S>, kPi<S>),
                                  sign * (kPi<S> / S(2) - gap),
                                  aeromanip_test::uniform<S>(-kPi<S>, kPi<S>));
          const Matrix3<S> R = rotation_from_euler_zyx(rpy_in);
          const Vector3<S> rpy = euler_zyx_from_rotation(R);
          INFO("sign " << sign << " gap " << gap);
          // The extraction uses only well-conditioned combinations: R reproduced to round-off.
          CHECK_NEAR_MAT(rotation_from_euler_zyx(rpy), R, 32 * eps);
        }
      }
    }
  }
  SECTION("exactly at the lock roll is 0 and yaw carries the vertical rotation") {
    Matrix3<S> R;
    // pitch = +pi/2: R = [0, sin(r - y), cos(r - y); 0, cos(r - y), -sin(r - y); -1, 0, 0]
    const S d = S(0.3);                   // roll - yaw
    R << S(0), std::sin(d), std::cos(d),  //
        S(0), std::cos(d), -std::sin(d),  //
        S(-1), S(0), S(0);
    const Vector3<S> rpy = euler_zyx_from_rotation(R);
    CHECK(rpy(0) == S(0));
    CHECK(rpy(1) == Approx(kPi<S> / S(2)));
    CHECK(rpy(2) == Approx(-d));
    CHECK_NEAR_MAT(rotation_from_euler_zyx(rpy), R, 8 * eps);
    // pitch = -pi/2: R = [0, -sin(r + y), -cos(r + y); 0, cos(r + y), -sin(r + y); 1, 0, 0]
    Matrix3<S> R2;
    R2 << S(0), -std::sin(d), -std::cos(d),  //
        S(0), std::cos(d), -std::sin(d),     //
        S(1), S(0), S(0);
    const Vector3<S> rpy2 = euler_zyx_from_rotation(R2);
    CHECK(rpy2(0) == S(0));
    CHECK(rpy2(1) == Approx(-kPi<S> / S(2)));
    CHECK(rpy2(2) == Approx(d));
    CHECK_NEAR_MAT(rotation_from_euler_zyx(rpy2), R2, 8 * eps);
  }
}

TEMPLATE_TEST_CASE("wrap_angle maps to -pi < x <= pi", "[euler]", float, double) {
  using S = TestType;
  CHECK(wrap_angle(kPi<S>) == Approx(kPi<S>));
  CHECK(wrap_angle(-kPi<S>) == Approx(kPi<S>));
  CHECK(wrap_angle(S(3) * kPi<S> / S(2)) == Approx(-kPi<S> / S(2)));
  CHECK(wrap_angle(S(0.25)) == S(0.25));
  CHECK(wrap_angle(S(-7)) == Approx(S(-7) + S(2) * kPi<S>));
  for (int i = 0; i < 1000; ++i) {
    const S a = aeromanip_test::uniform<S>(S(-50), S(50));
    const S w = wrap_angle(a);
    CHECK(w > -kPi<S>);
    CHECK(w <= kPi<S>);
    CHECK(std::cos(w) == Approx(std::cos(a)).margin(64 * std::numeric_limits<S>::epsilon()));
  }
  CHECK(std::isnan(wrap_angle(std::numeric_limits<S>::quiet_NaN())));
}

TEST_CASE("E(rpy) maps Euler rates to body rates (finite differences)", "[euler][jacobian]") {
  // omega_B from R(t): hat(omega_B) = R^T dR/dt, dR/dt by central differences along rpy_dot.
  // h = 1e-6: truncation ~h^2 = 1e-12, round-off eps/h ~ 2e-10: tolerance 1e-8.
  const double h = 1e-6;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d rpy(aeromanip_test::uniform(-3.0, 3.0),
                              aeromanip_test::uniform(-1.4, 1.4),
                              aeromanip_test::uniform(-3.0, 3.0));
    const Eigen::Vector3d rpy_dot = aeromanip_test::uniform_vector<double, 3>(-2.0, 2.0);
    const Eigen::Matrix3d Rp = rotation_from_euler_zyx(Eigen::Vector3d(rpy + h * rpy_dot));
    const Eigen::Matrix3d Rm = rotation_from_euler_zyx(Eigen::Vector3d(rpy - h * rpy_dot));
    const Eigen::Matrix3d R = rotation_from_euler_zyx(rpy);
    const Eigen::Vector3d omega_fd = vee(Eigen::Matrix3d(R.transpose() * (Rp - Rm) / (2 * h)));
    const Eigen::Matrix3d E = euler_rates_to_body_rates_matrix(rpy);
    CHECK_NEAR_MAT(E * rpy_dot, omega_fd, 1e-8);
    // inverse map
    const auto back = body_rates_to_euler_rates(rpy, Eigen::Vector3d(E * rpy_dot));
    REQUIRE(back.valid);
    CHECK_NEAR_MAT(back.rpy_dot, rpy_dot, 1e-12 / std::cos(rpy(1)));
    // E_dot along rpy_dot by central differences of E
    const Eigen::Matrix3d Ed_fd =
        (euler_rates_to_body_rates_matrix(Eigen::Vector3d(rpy + h * rpy_dot)) -
         euler_rates_to_body_rates_matrix(Eigen::Vector3d(rpy - h * rpy_dot))) /
        (2 * h);
    CHECK_NEAR_MAT(euler_rates_to_body_rates_matrix_dot(rpy, rpy_dot), Ed_fd, 1e-8);
  }
}

TEMPLATE_TEST_CASE("body_rates_to_euler_rates flags the singularity and bad input", "[euler]",
                   float, double) {
  using S = TestType;
  const Vector3<S> w(S(0.1), S(0.2), S(0.3));
  const auto lock = body_rates_to_euler_rates(Vector3<S>(S(0.2), kPi<S> / S(2), S(0.1)), w);
  CHECK_FALSE(lock.valid);
  CHECK(lock.rpy_dot == Vector3<S>::Zero());
  const auto near = body_rates_to_euler_rates(
      Vector3<S>(S(0.2), kPi<S> / S(2) - S(0.5) * euler_singularity_threshold<S>(), S(0.1)), w);
  CHECK_FALSE(near.valid);
  const auto nan =
      body_rates_to_euler_rates(Vector3<S>(std::numeric_limits<S>::quiet_NaN(), S(0), S(0)), w);
  CHECK_FALSE(nan.valid);
  const auto ok = body_rates_to_euler_rates(Vector3<S>(S(0.2), S(0.5), S(0.1)), w);
  CHECK(ok.valid);
  aeromanip_test::AllocationGuard guard;
  const auto again = body_rates_to_euler_rates(Vector3<S>(S(0.2), S(0.5), S(0.1)), w);
  const Vector3<S> rpy =
      euler_zyx_from_rotation(rotation_from_euler_zyx(Vector3<S>(S(0.1), S(0.2), S(0.3))));
  CHECK(guard.count() == 0);
  CHECK(again.valid);
  CHECK(rpy.allFinite());
}
