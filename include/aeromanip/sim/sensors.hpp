#pragma once
// Sensors as the paper's platform sees them (Sec. "Hardware"): base pose from motion capture at
// 120 Hz (OptiTrack) fused with onboard IMU rates, joint angles/rates from the Dynamixel encoders.
// Each channel has configurable noise, quantisation and latency. update() is called once per
// inner-loop period (300 Hz) with the true plant state; all randomness comes from sim::Rng.
//
// Model (docs/simulation.md):
//  - mocap: a sample of the true pose is taken every 1/mocap_rate_Hz (phase accumulator), with
//    Gaussian position noise [m] and attitude noise (rotation vector, [rad]), position quantised
//    to mocap_position_quantum_m; it is delivered mocap_latency_s later (ring buffer of samples);
//  - gyro: omega_B + constant bias (drawn at reset, std gyro_bias_std_rad_s) + white noise,
//    quantised to gyro_quantum_rad_s, no latency (the flight controller's own IMU);
//  - fusion (what the flight controller outputs): attitude = latest delivered mocap attitude
//    propagated with the gyro until the next delivery (q <- q exp(gyro dt)); position = latest
//    mocap position propagated with the velocity estimate; velocity = finite difference of
//    consecutive mocap positions through a first-order low-pass (velocity_cutoff_Hz);
//  - encoders: angle quantised to the platform's encoder resolution (2 pi / 4096) plus noise,
//    rate (the servo's present velocity) quantised to joint_rate_quantum_rad_s (0.229 rpm) plus
//    noise, both delayed by joint_latency_s (bus latency), rounded to whole update periods.
// Bad input: a non-finite true state leaves every output at its last value and valid = false.
// No heap, no exceptions: histories are std::array ring buffers of kMaxDelaySteps entries.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/sim/random.hpp"
#include "aeromanip/sim/randomization.hpp"

namespace aeromanip {
namespace sim {

/// Noise, quantisation, rates and latencies of the sensors (see the header comment).
template <typename Scalar>
struct SensorParams {
  Scalar mocap_rate_Hz = Scalar(120);              ///< motion-capture frame rate
  Scalar mocap_latency_s = Scalar(0.005);          ///< delay from sampling to delivery
  Scalar mocap_position_noise_m = Scalar(5e-4);    ///< Gaussian std per axis
  Scalar mocap_attitude_noise_rad = Scalar(2e-3);  ///< Gaussian std per rotation-vector axis
  Scalar mocap_position_quantum_m = Scalar(1e-4);  ///< 0 = no quantisation
  Scalar gyro_noise_rad_s = Scalar(5e-3);          ///< white-noise std per axis
  Scalar gyro_bias_std_rad_s = Scalar(2e-3);       ///< std of the constant bias drawn at reset
  Scalar gyro_quantum_rad_s = Scalar(1.0e-3);      ///< 0 = none
  Scalar velocity_cutoff_Hz = Scalar(20);          ///< low-pass on the mocap velocity
  Scalar joint_angle_noise_rad = Scalar(0);        ///< on top of the encoder quantisation
  Scalar joint_angle_quantum_rad =
      Scalar(2) * kPi<Scalar> / Scalar(4096);    ///< encoder resolution (2 pi / 4096)
  Scalar joint_rate_noise_rad_s = Scalar(0.01);  ///< Gaussian std of the rate
  Scalar joint_rate_quantum_rad_s =
      Scalar(0.229) * Scalar(2) * kPi<Scalar> / Scalar(60);  ///< present-velocity unit (0.229 rpm)
  Scalar joint_latency_s = Scalar(0.003);                    ///< bus latency of angles and rates

  /// nullptr when valid, otherwise a message.
  const char* validate(Scalar update_dt_s, int max_delay_steps) const {
    const auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
    if (!is_finite(update_dt_s) || !(update_dt_s > Scalar(0))) return "sensor update dt invalid";
    if (!is_finite(mocap_rate_Hz) || !(mocap_rate_Hz > Scalar(0))) return "mocap rate invalid";
    if (!nonneg(mocap_latency_s) || !nonneg(joint_latency_s)) return "latency negative";
    if (mocap_latency_s / update_dt_s > Scalar(max_delay_steps - 2) ||
        joint_latency_s / update_dt_s > Scalar(max_delay_steps - 2))
      return "latency longer than the sensor ring buffer";
    if (!nonneg(mocap_position_noise_m) || !nonneg(mocap_attitude_noise_rad) ||
        !nonneg(mocap_position_quantum_m) || !nonneg(gyro_noise_rad_s) ||
        !nonneg(gyro_bias_std_rad_s) || !nonneg(gyro_quantum_rad_s) ||
        !nonneg(joint_angle_noise_rad) || !nonneg(joint_angle_quantum_rad) ||
        !nonneg(joint_rate_noise_rad_s) || !nonneg(joint_rate_quantum_rad_s))
      return "noise or quantum negative";
    if (!is_finite(velocity_cutoff_Hz) || !(velocity_cutoff_Hz > Scalar(0)))
      return "velocity cutoff invalid";
    return nullptr;
  }
};

/// What the controllers read.
template <typename Scalar, int N>
struct SensorReadings {
  Vector3<Scalar> p_WB = Vector3<Scalar>::Zero();            ///< fused base position in {W}
  Quaternion<Scalar> q_WB = Quaternion<Scalar>::Identity();  ///< fused attitude, {B} -> {W}
  Vector3<Scalar> v_WB = Vector3<Scalar>::Zero();            ///< filtered base velocity in {W}
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();         ///< gyro
  Eigen::Matrix<Scalar, N, 1> q = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< encoder joint angles
  Eigen::Matrix<Scalar, N, 1> q_dot = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< servo joint rates
  bool mocap_fresh = false;  ///< a new mocap frame was delivered in this update
  bool valid = false;        ///< false when the last true state was not finite (outputs held)
};

/// The sensors of the platform, updated once per inner-loop period (see the header comment).
template <typename Scalar, int N = 3, int kMaxDelaySteps = 32>
class SensorSuite {
 public:
  using Readings = SensorReadings<Scalar, N>;  ///< the outputs
  using State = PlantState<Scalar, N>;         ///< the true state read

  /// params.validate(update_dt_s, kMaxDelaySteps) must be nullptr (asserted).
  SensorSuite(const SensorParams<Scalar>& params, Scalar update_dt_s)
      : p_(params), dt_(update_dt_s) {
    AEROMANIP_ASSERT(params.validate(update_dt_s, kMaxDelaySteps) == nullptr);
    reset(0, State());
  }

  /// Fresh state: the outputs equal the true state (no history), new bias drawn.
  void reset(std::uint64_t seed, const State& x) noexcept {
    rng_.seed_with(seed ^ 0x5e5e5e5e5e5e5e5eULL);
    for (int k = 0; k < 3; ++k) bias_(k) = p_.gyro_bias_std_rad_s * rng_.template normal<Scalar>();
    out_ = Readings();
    out_.p_WB = x.p_WB;
    out_.q_WB = x.q_WB;
    out_.v_WB = x.v_WB;
    out_.omega_B = x.omega_B;
    out_.q = x.q;
    out_.q_dot = x.q_dot;
    out_.valid = x.finite();
    for (auto& m : mocap_) m = MocapSample{x.p_WB, x.q_WB, Scalar(-1)};
    for (auto& j : joints_) j = JointSample{x.q, x.q_dot};
    mocap_head_ = 0;
    joint_head_ = 0;
    delivered_time_ = Scalar(-1);
    t_ = Scalar(0);
    phase_ = Scalar(1);  // take a mocap sample on the first update
    last_mocap_p_ = x.p_WB;
    have_last_mocap_ = false;
    v_filt_ = x.v_WB;
  }

  /// One update period: sample, delay, fuse. Returns the readings.
  const Readings& update(const State& x) noexcept {
    using std::exp;
    out_.mocap_fresh = false;
    if (!x.finite()) {
      out_.valid = false;
      return out_;
    }
    out_.valid = true;
    // Gyro (no latency).
    Vector3<Scalar> gyro;
    for (int k = 0; k < 3; ++k)
      gyro(k) =
          quantize(x.omega_B(k) + bias_(k) + p_.gyro_noise_rad_s * rng_.template normal<Scalar>(),
                   p_.gyro_quantum_rad_s);
    out_.omega_B = gyro;
    // Mocap sampling at 120 Hz.
    phase_ += dt_ * p_.mocap_rate_Hz;
    if (phase_ >= Scalar(1)) {
      phase_ -= Scalar(1);
      if (phase_ >= Scalar(1)) phase_ = Scalar(0);
      MocapSample s;
      for (int k = 0; k < 3; ++k)
        s.p(k) = quantize(x.p_WB(k) + p_.mocap_position_noise_m * rng_.template normal<Scalar>(),
                          p_.mocap_position_quantum_m);
      Vector3<Scalar> dphi;
      for (int k = 0; k < 3; ++k)
        dphi(k) = p_.mocap_attitude_noise_rad * rng_.template normal<Scalar>();
      s.q = (x.q_WB * so3_exp_quat(dphi)).normalized();
      s.t = t_;
      mocap_head_ = (mocap_head_ + 1) % kMaxDelaySteps;
      mocap_[static_cast<std::size_t>(mocap_head_)] = s;
    }
    // Deliver the newest sample whose latency has elapsed.
    const MocapSample* best = nullptr;
    for (int i = 0; i < kMaxDelaySteps; ++i) {
      const MocapSample& s =
          mocap_[static_cast<std::size_t>((mocap_head_ - i + kMaxDelaySteps) % kMaxDelaySteps)];
      if (s.t >= Scalar(0) && s.t + p_.mocap_latency_s <= t_ + Scalar(1e-6) * dt_) {
        best = &s;
        break;
      }
    }
    const Scalar a_v =
        Scalar(1) - exp(-Scalar(2) * kPi<Scalar> * p_.velocity_cutoff_Hz / p_.mocap_rate_Hz);
    if (best && best->t > delivered_time_) {
      if (have_last_mocap_ && best->t > last_mocap_t_) {
        const Vector3<Scalar> v_fd = (best->p - last_mocap_p_) / (best->t - last_mocap_t_);
        v_filt_ += a_v * (v_fd - v_filt_);
      }
      last_mocap_p_ = best->p;
      last_mocap_t_ = best->t;
      have_last_mocap_ = true;
      delivered_time_ = best->t;
      out_.p_WB = best->p;
      out_.q_WB = best->q;
      out_.mocap_fresh = true;
    } else {
      // Propagate between frames with the gyro and the velocity estimate.
      out_.q_WB = (out_.q_WB * so3_exp_quat(Vector3<Scalar>(gyro * dt_))).normalized();
      out_.p_WB += v_filt_ * dt_;
    }
    out_.v_WB = v_filt_;
    // Encoders with bus latency.
    JointSample js;
    for (int i = 0; i < N; ++i) {
      js.q(i) = quantize(x.q(i), p_.joint_angle_quantum_rad) +
                p_.joint_angle_noise_rad * rng_.template normal<Scalar>();
      js.q_dot(i) =
          quantize(x.q_dot(i) + p_.joint_rate_noise_rad_s * rng_.template normal<Scalar>(),
                   p_.joint_rate_quantum_rad_s);
    }
    joint_head_ = (joint_head_ + 1) % kMaxDelaySteps;
    joints_[static_cast<std::size_t>(joint_head_)] = js;
    using std::lround;
    const int d = static_cast<int>(lround(p_.joint_latency_s / dt_));
    const JointSample& jd =
        joints_[static_cast<std::size_t>((joint_head_ - d + kMaxDelaySteps) % kMaxDelaySteps)];
    out_.q = jd.q;
    out_.q_dot = jd.q_dot;
    t_ += dt_;
    return out_;
  }

  /// The outputs of the last update().
  const Readings& readings() const noexcept { return out_; }
  /// The gyro bias drawn at reset [rad/s].
  const Vector3<Scalar>& gyro_bias() const noexcept { return bias_; }
  /// The parameters.
  const SensorParams<Scalar>& params() const noexcept { return p_; }

 private:
  struct MocapSample {
    Vector3<Scalar> p;
    Quaternion<Scalar> q;
    Scalar t;
  };
  struct JointSample {
    Eigen::Matrix<Scalar, N, 1> q;
    Eigen::Matrix<Scalar, N, 1> q_dot;
  };
  static Scalar quantize(Scalar x, Scalar quantum) noexcept {
    using std::round;
    if (!(quantum > Scalar(0))) return x;
    return quantum * round(x / quantum);
  }

  SensorParams<Scalar> p_;
  Scalar dt_;
  Rng rng_;
  Vector3<Scalar> bias_ = Vector3<Scalar>::Zero();
  Readings out_;
  std::array<MocapSample, static_cast<std::size_t>(kMaxDelaySteps)> mocap_;
  std::array<JointSample, static_cast<std::size_t>(kMaxDelaySteps)> joints_;
  int mocap_head_ = 0;
  int joint_head_ = 0;
  Scalar delivered_time_ = Scalar(-1);
  Scalar t_ = Scalar(0);
  Scalar phase_ = Scalar(1);
  Vector3<Scalar> last_mocap_p_ = Vector3<Scalar>::Zero();
  Scalar last_mocap_t_ = Scalar(0);
  bool have_last_mocap_ = false;
  Vector3<Scalar> v_filt_ = Vector3<Scalar>::Zero();
};

}  // namespace sim
}  // namespace aeromanip
