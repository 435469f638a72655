// sim::SensorSuite: 120 Hz mocap rate, latency, quantisation, noise statistics, gyro fusion,
// encoder delay, bad input.
#include <catch2/catch.hpp>
#include <cmath>

#include "aeromanip/geometry/rotation.hpp"
#include "aeromanip/sim/sensors.hpp"
#include "support/alloc_counter.hpp"

using namespace aeromanip;
using namespace aeromanip::sim;

namespace {
template <typename S>
SensorParams<S> noiseless() {
  SensorParams<S> p;
  p.mocap_position_noise_m = S(0);
  p.mocap_attitude_noise_rad = S(0);
  p.mocap_position_quantum_m = S(0);
  p.gyro_noise_rad_s = S(0);
  p.gyro_bias_std_rad_s = S(0);
  p.gyro_quantum_rad_s = S(0);
  p.joint_rate_noise_rad_s = S(0);
  return p;
}
}  // namespace

TEMPLATE_TEST_CASE("Mocap at 120 Hz with latency, gyro propagation between frames",
                   "[sim][sensors]", float, double) {
  using S = TestType;
  const S dt = S(1) / S(300);
  auto p = noiseless<S>();
  p.mocap_latency_s = S(0.01);  // 3 update periods
  SensorSuite<S, 3> sensors(p, dt);
  PlantState<S, 3> x;
  x.v_WB = Vector3<S>(S(1), S(0), S(0));
  x.omega_B = Vector3<S>(S(0), S(0), S(0.5));
  sensors.reset(1, x);
  int fresh = 0;
  aeromanip_test::AllocationGuard guard;
  for (int k = 0; k < 300; ++k) {
    const S t = S(k) * dt;
    x.p_WB = Vector3<S>(t, S(0), S(0));
    x.q_WB = Quaternion<S>(Eigen::AngleAxis<S>(S(0.5) * t, Vector3<S>::UnitZ()));
    const auto& r = sensors.update(x);
    REQUIRE(r.valid);
    if (r.mocap_fresh) {
      ++fresh;
      // Delivered frame is the true position of a sample taken >= latency ago (and < latency
      // + one mocap period).
      const S age = t - r.p_WB.x();
      CHECK(age >= p.mocap_latency_s - S(1e-5));
      CHECK(age < p.mocap_latency_s + S(1) / p.mocap_rate_Hz + S(1e-5));
    }
    if (k > 10) {
      // Between frames the attitude is propagated with the gyro: the remaining error is the
      // latency times the rate (0.01 s * 0.5 rad/s = 5 mrad), not the frame age.
      CHECK(geodesic_angle(r.q_WB, x.q_WB) <= S(0.5) * (p.mocap_latency_s + S(2) * dt) + S(1e-4));
    }
  }
  if (aeromanip_test::allocation_counting_enabled()) CHECK(guard.count() == 0);
  // 1 s at 300 Hz updates: exactly 120 frames sampled, the first delivered after the latency.
  CHECK(fresh >= 118);
  CHECK(fresh <= 120);
  // Velocity estimate from mocap differences converges to the true 1 m/s.
  CHECK(sensors.readings().v_WB.x() == Approx(1).epsilon(S(1e-3)));
}

TEST_CASE("Encoders quantise and delay, noise has the configured statistics", "[sim][sensors]") {
  const double dt = 1.0 / 300;
  SensorParams<double> p;
  p.joint_latency_s = 2 * dt;
  p.gyro_quantum_rad_s = 0;
  SensorSuite<double, 3> sensors(p, dt);
  PlantState<double, 3> x;
  sensors.reset(4, x);
  double sum = 0, sum2 = 0;
  const int n = 6000;
  std::array<double, 3> q_hist{};
  for (int k = 0; k < n; ++k) {
    x.q = Eigen::Vector3d(0.001 * k, -0.3, 0.2);
    const auto& r = sensors.update(x);
    const double g = r.omega_B.x() - sensors.gyro_bias().x();
    sum += g;
    sum2 += g * g;
    if (k >= 2) {
      // Angle: the value two updates ago, rounded to 2 pi / 4096.
      const double expect =
          p.joint_angle_quantum_rad *
          std::round(q_hist[static_cast<std::size_t>((k - 2) % 3)] / p.joint_angle_quantum_rad);
      CHECK(r.q(0) == Approx(expect).margin(1e-12));
      const double steps = r.q_dot(1) / p.joint_rate_quantum_rad_s;
      CHECK(std::abs(steps - std::round(steps)) < 1e-9);
    }
    q_hist[static_cast<std::size_t>(k % 3)] = x.q(0);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  // 6000 samples: the sample std is within ~2 % (1-sigma 0.9 %) of the configured 5e-3 rad/s.
  CHECK(sd == Approx(p.gyro_noise_rad_s).epsilon(0.04));
  CHECK(std::abs(mean) < 4 * p.gyro_noise_rad_s / std::sqrt(n));
}

TEST_CASE("Sensors: non-finite state keeps the outputs and clears valid, bad params are named",
          "[sim][sensors][bad-input]") {
  SensorSuite<double, 3> sensors(SensorParams<double>(), 1.0 / 300);
  PlantState<double, 3> x;
  x.p_WB = Eigen::Vector3d(1, 2, 3);
  sensors.reset(2, x);
  for (int k = 0; k < 10; ++k) sensors.update(x);
  const auto good = sensors.readings();
  x.v_WB.x() = std::nan("");
  const auto& r = sensors.update(x);
  CHECK_FALSE(r.valid);
  CHECK(r.p_WB == good.p_WB);
  x.v_WB.x() = 0;
  CHECK(sensors.update(x).valid);
  SensorParams<double> bad;
  bad.mocap_latency_s = 1.0;
  CHECK(bad.validate(1.0 / 300, 32) != nullptr);
  bad = SensorParams<double>();
  bad.gyro_noise_rad_s = -1;
  CHECK(bad.validate(1.0 / 300, 32) != nullptr);
  CHECK(SensorParams<double>().validate(1.0 / 300, 32) == nullptr);
}
