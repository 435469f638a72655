#pragma once
// The faults of the fault_campaign app (docs/faults.md), each a perturbation of one flight at a
// fixed injection tick, applied at one of three places of the deployed loop:
//   sensor side  FaultInjector::measurement(): what the flight controller receives;
//   action side  FaultInjector::hold_action(): the policy's output frozen (CampaignPolicy);
//   plant side   FaultInjector::before_step() (payload, wind) and rotor_thrust() (a weak rotor).
// The definitions, with ticks of the 300 Hz inner loop (t_inject = the injection tick):
//   none          nothing (the reference flight);
//   dropout       for 100 ms (30 ticks) from t_inject the pose p_WB, q_WB and the velocity v_WB
//                 (all from motion capture) are frozen at the last value received before
//                 t_inject; gyro and encoders stay live;
//   latency       from t_inject on, the whole measurement arrives 20 ms (6 ticks) late, on top
//                 of the sensors' own latencies;
//   rotor         from t_inject on, rotor 0 (PX4 order: front right) delivers 80 % of its thrust
//                 command (the command is scaled by 0.8 before the plant);
//   payload       at t_inject the gripper grasps a 1.0 kg sphere (twice the randomisation's
//                 maximum), replacing the episode's payload;
//   gust          for 1 s from t_inject a 5 N wind force along +x of {W} acts at the base (a
//                 step up and a step down; the plant's mean wind is restored afterwards);
//   encoder_noise from t_inject on, the joint-angle and joint-rate errors have 5 times their
//                 nominal standard deviation (Gaussian noise added to the measurement);
//   stuck_action  for 0.5 s (50 policy ticks) from t_inject the policy's last action before
//                 t_inject is flown instead of its new outputs;
//   nan_burst     for 50 ms (15 ticks) from t_inject every field of the measurement is NaN
//                 (the source's valid flag stays set: only the values betray it).
// Transient faults end at t_inject + duration; permanent ones (latency, rotor, payload,
// encoder_noise) and none "end" at t_inject, which is where their recovery time is counted from.
// The app side of the project: allocates only at construction, deterministic for a seed.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/measurement.hpp"
#include "aeromanip/sim/plant.hpp"
#include "aeromanip/sim/random.hpp"
#include "aeromanip/sim/sensors.hpp"

namespace fault_campaign {

using Scalar = float;
constexpr int kJoints = 3;
using Measurement = aeromanip::FlightMeasurement<Scalar, kJoints>;
using Plant = aeromanip::sim::Plant<Scalar, kJoints>;
using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
using JointVector = Eigen::Matrix<Scalar, kJoints, 1>;

enum class FaultKind {
  kNone,
  kDropout,
  kLatency,
  kRotor,
  kPayload,
  kGust,
  kEncoderNoise,
  kStuckAction,
  kNanBurst,
};

/// Every fault, in the order of the table.
inline const std::array<FaultKind, 9>& all_faults() {
  static const std::array<FaultKind, 9> k = {
      FaultKind::kNone,         FaultKind::kDropout,     FaultKind::kLatency,
      FaultKind::kRotor,        FaultKind::kPayload,     FaultKind::kGust,
      FaultKind::kEncoderNoise, FaultKind::kStuckAction, FaultKind::kNanBurst};
  return k;
}

inline const char* fault_name(FaultKind k) {
  switch (k) {
    case FaultKind::kNone:
      return "none";
    case FaultKind::kDropout:
      return "dropout";
    case FaultKind::kLatency:
      return "latency";
    case FaultKind::kRotor:
      return "rotor";
    case FaultKind::kPayload:
      return "payload";
    case FaultKind::kGust:
      return "gust";
    case FaultKind::kEncoderNoise:
      return "encoder_noise";
    case FaultKind::kStuckAction:
      return "stuck_action";
    case FaultKind::kNanBurst:
      return "nan_burst";
  }
  return "?";
}

/// The fault of a name (false when there is none of that name).
inline bool parse_fault(const std::string& name, FaultKind* out) {
  for (FaultKind k : all_faults())
    if (name == fault_name(k)) {
      *out = k;
      return true;
    }
  return false;
}

/// The magnitudes and durations of the faults (the defaults are the definitions above).
struct FaultParams {
  double dropout_s = 0.100;
  double latency_s = 0.020;
  int rotor_index = 0;
  double rotor_efficiency = 0.8;
  double payload_kg = 1.0;
  Eigen::Vector3d gust_force_W_N = Eigen::Vector3d(5.0, 0.0, 0.0);
  double gust_s = 1.0;
  double encoder_noise_factor = 5.0;
  double stuck_s = 0.5;
  double nan_s = 0.050;
};

/// A one-line description of a fault with these parameters (for the app's output).
inline std::string fault_description(FaultKind k, const FaultParams& p) {
  char b[160];
  switch (k) {
    case FaultKind::kNone:
      std::snprintf(b, sizeof b, "no fault (reference)");
      break;
    case FaultKind::kDropout:
      std::snprintf(b, sizeof b, "pose and velocity frozen for %.0f ms", 1e3 * p.dropout_s);
      break;
    case FaultKind::kLatency:
      std::snprintf(b, sizeof b, "+%.0f ms measurement latency from injection", 1e3 * p.latency_s);
      break;
    case FaultKind::kRotor:
      std::snprintf(b, sizeof b, "rotor %d at %.0f %% efficiency from injection", p.rotor_index,
                    100 * p.rotor_efficiency);
      break;
    case FaultKind::kPayload:
      std::snprintf(b, sizeof b, "%.2f kg payload grasped at injection", p.payload_kg);
      break;
    case FaultKind::kGust:
      std::snprintf(b, sizeof b, "%.1f N wind force (%.1f, %.1f, %.1f) for %.2f s",
                    p.gust_force_W_N.norm(), p.gust_force_W_N.x(), p.gust_force_W_N.y(),
                    p.gust_force_W_N.z(), p.gust_s);
      break;
    case FaultKind::kEncoderNoise:
      std::snprintf(b, sizeof b, "joint angle and rate noise std x%.0f from injection",
                    p.encoder_noise_factor);
      break;
    case FaultKind::kStuckAction:
      std::snprintf(b, sizeof b, "policy action frozen for %.2f s", p.stuck_s);
      break;
    case FaultKind::kNanBurst:
      std::snprintf(b, sizeof b, "every measurement field NaN for %.0f ms", 1e3 * p.nan_s);
      break;
  }
  return b;
}

/// Whether the fault lasts from its injection to the end of the flight.
inline bool fault_is_permanent(FaultKind k) {
  return k == FaultKind::kLatency || k == FaultKind::kRotor || k == FaultKind::kPayload ||
         k == FaultKind::kEncoderNoise;
}

/// Duration of a transient fault [s] (0 for permanent faults and none).
inline double fault_duration_s(FaultKind k, const FaultParams& p) {
  switch (k) {
    case FaultKind::kDropout:
      return p.dropout_s;
    case FaultKind::kGust:
      return p.gust_s;
    case FaultKind::kStuckAction:
      return p.stuck_s;
    case FaultKind::kNanBurst:
      return p.nan_s;
    default:
      return 0.0;
  }
}

/// Whole ticks of a duration at a rate.
inline long ticks_of(double seconds, double rate_Hz) { return std::lround(seconds * rate_Hz); }

/// One flight's fault (see the header comment). Call measurement() on EVERY tick (it keeps the
/// history the latency fault reads), before_step() before every plant step and rotor_thrust() on
/// the commands sent to it.
class FaultInjector {
 public:
  /// inject_tick: the first faulted inner tick; the sensor parameters give the nominal encoder
  /// noise; seed: the noise of the encoder fault.
  FaultInjector(FaultKind kind, const FaultParams& params, long inject_tick, double inner_rate_Hz,
                const aeromanip::sim::SensorParams<Scalar>& sensors, std::uint64_t seed)
      : kind_(kind), p_(params), inject_(inject_tick), rng_(seed ^ 0x6661756c74ULL) {
    duration_ticks_ = ticks_of(fault_duration_s(kind, params), inner_rate_Hz);
    latency_ticks_ = ticks_of(params.latency_s, inner_rate_Hz);
    history_.assign(std::size_t(latency_ticks_ + 1), Measurement());
    // Nominal encoder errors: angle = Gaussian noise + quantisation (uniform, std q / sqrt(12));
    // rate = Gaussian noise (its quantum is below it). Adding independent Gaussian noise of std
    // sqrt(f^2 - 1) x nominal makes the total f x nominal.
    const double q = double(sensors.joint_angle_quantum_rad);
    const double a = double(sensors.joint_angle_noise_rad);
    nominal_angle_std_ = std::sqrt(a * a + q * q / 12.0);
    nominal_rate_std_ = double(sensors.joint_rate_noise_rad_s);
    const double f = params.encoder_noise_factor;
    const double extra = f > 1.0 ? std::sqrt(f * f - 1.0) : 0.0;
    added_angle_std_ = extra * nominal_angle_std_;
    added_rate_std_ = extra * nominal_rate_std_;
  }

  FaultKind kind() const { return kind_; }
  long inject_tick() const { return inject_; }
  /// Ticks a transient fault lasts (0 for permanent faults and none).
  long duration_ticks() const { return duration_ticks_; }
  /// The tick the recovery time is counted from (see the header comment).
  long end_tick() const { return inject_ + duration_ticks_; }
  /// Whether the fault acts on this tick.
  bool active(long tick) const {
    if (kind_ == FaultKind::kNone || tick < inject_) return false;
    return fault_is_permanent(kind_) || tick < inject_ + duration_ticks_;
  }
  /// Latency of the latency fault in ticks.
  long latency_ticks() const { return latency_ticks_; }
  /// Standard deviations of the noise the encoder fault adds (angle [rad], rate [rad/s]).
  double added_angle_std() const { return added_angle_std_; }
  double added_rate_std() const { return added_rate_std_; }
  double nominal_angle_std() const { return nominal_angle_std_; }
  double nominal_rate_std() const { return nominal_rate_std_; }

  /// What the flight controller receives on this tick instead of `m`.
  Measurement measurement(long tick, const Measurement& m) {
    const std::size_t n = history_.size();
    history_[std::size_t(tick) % n] = m;  // this tick's true measurement
    Measurement out = m;
    if (tick < inject_) frozen_ = m;  // the last one received before the injection
    if (!active(tick)) return out;
    switch (kind_) {
      case FaultKind::kDropout:
        out.p_WB = frozen_.p_WB;
        out.q_WB = frozen_.q_WB;
        out.v_WB = frozen_.v_WB;
        break;
      case FaultKind::kLatency:
        out = history_[std::size_t(std::max(tick - latency_ticks_, 0L)) % n];
        break;
      case FaultKind::kEncoderNoise:
        for (int i = 0; i < kJoints; ++i) {
          out.theta_rad(i) += Scalar(added_angle_std_ * rng_.normal<double>());
          out.theta_dot_rad_s(i) += Scalar(added_rate_std_ * rng_.normal<double>());
        }
        break;
      case FaultKind::kNanBurst: {
        const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
        out.p_WB.setConstant(nan);
        out.q_WB.coeffs().setConstant(nan);
        out.v_WB.setConstant(nan);
        out.omega_B.setConstant(nan);
        out.theta_rad.setConstant(nan);
        out.theta_dot_rad_s.setConstant(nan);
        break;
      }
      default:
        break;
    }
    return out;
  }

  /// Whether the policy's output is to be frozen on this tick (stuck_action).
  bool hold_action(long tick) const { return kind_ == FaultKind::kStuckAction && active(tick); }

  /// Plant-side events, called before the plant step of this tick.
  void before_step(long tick, Plant& plant) {
    if (kind_ == FaultKind::kPayload && tick == inject_) plant.grasp(Scalar(p_.payload_kg));
    if (kind_ == FaultKind::kGust) {
      if (tick == inject_) {
        wind_mean_W_ = plant.params().wind.mean_force_W;
        wind_moment_B_ = plant.params().wind.mean_moment_B;
        plant.set_wind(p_.gust_force_W_N.cast<Scalar>() + wind_mean_W_, wind_moment_B_);
      } else if (tick == inject_ + duration_ticks_) {
        plant.set_wind(wind_mean_W_, wind_moment_B_);
      }
    }
  }

  /// The rotor thrusts the plant receives for the commanded ones.
  Vector4 rotor_thrust(long tick, const Vector4& cmd) const {
    Vector4 t = cmd;
    if (kind_ == FaultKind::kRotor && active(tick))
      t(p_.rotor_index) *= Scalar(p_.rotor_efficiency);
    return t;
  }

 private:
  FaultKind kind_;
  FaultParams p_;
  long inject_;
  long duration_ticks_ = 0;
  long latency_ticks_ = 0;
  std::vector<Measurement> history_;
  Measurement frozen_;
  aeromanip::sim::Rng rng_;
  double nominal_angle_std_ = 0, nominal_rate_std_ = 0;
  double added_angle_std_ = 0, added_rate_std_ = 0;
  aeromanip::Vector3<Scalar> wind_mean_W_ = aeromanip::Vector3<Scalar>::Zero();
  aeromanip::Vector3<Scalar> wind_moment_B_ = aeromanip::Vector3<Scalar>::Zero();
};

/// The outer policy the campaign's flight controllers fly: any policy (MlpPolicy, the
/// model-based outer loop) behind one type, with the stuck-action fault built in: while
/// set_hold(true), update() returns the last valid output instead of evaluating the policy.
class CampaignPolicy {
 public:
  using ObservationVector = Eigen::Matrix<Scalar, aeromanip::ObservationLayout<kJoints>::kSize, 1>;
  using ActionVector = Eigen::Matrix<Scalar, aeromanip::ActionLayout<kJoints>::kSize, 1>;
  struct Output {
    ActionVector action;
    bool valid;
  };

  /// `policy` is referenced and must outlive this object.
  template <class P>
  explicit CampaignPolicy(P& policy)
      : ctx_(&policy), update_(&call_update<P>), reset_(&call_reset<P>) {}

  Output update(const ObservationVector& o) noexcept {
    if (hold_ && have_last_) {
      ++held_;
      return last_;
    }
    const Output out = update_(ctx_, o);
    if (out.valid) {
      last_ = out;
      have_last_ = true;
    }
    return out;
  }
  void reset() noexcept {
    reset_(ctx_);
    have_last_ = false;
    held_ = 0;
  }
  void set_hold(bool hold) noexcept { hold_ = hold; }
  /// Policy ticks on which the held output was returned since the last reset().
  long held_updates() const noexcept { return held_; }

 private:
  template <class P>
  static Output call_update(void* ctx, const ObservationVector& o) noexcept {
    const auto r = static_cast<P*>(ctx)->update(o);
    return Output{r.action, r.valid};
  }
  template <class P>
  static void call_reset(void* ctx) noexcept {
    static_cast<P*>(ctx)->reset();
  }
  void* ctx_;
  Output (*update_)(void*, const ObservationVector&) noexcept;
  void (*reset_)(void*) noexcept;
  Output last_{ActionVector::Zero(), false};
  bool have_last_ = false;
  bool hold_ = false;
  long held_ = 0;
};

/// The actuator limits the campaign asserts every command against.
struct ActuatorLimits {
  double thrust_min_N = 0, thrust_max_N = 0;  ///< per rotor
  JointVector torque_limit_Nm = JointVector::Zero();
  double tolerance = 1e-4;  ///< [N], [N m]: float rounding of a clamped value

  static ActuatorLimits of(const aeromanip::PlatformParams<Scalar, kJoints>& p) {
    ActuatorLimits l;
    l.thrust_min_N = double(p.rotor.thrust_min_N);
    l.thrust_max_N = double(p.rotor.thrust_max_N);
    for (int i = 0; i < kJoints; ++i)
      l.torque_limit_Nm(i) = p.joint_actuators[std::size_t(i)].torque_limit_Nm;
    return l;
  }
};

/// An empty string when every rotor thrust and joint torque command is finite and inside the
/// limits, otherwise what is wrong (the first offending command).
inline std::string check_command(const Vector4& thrust_N, const JointVector& torque_Nm,
                                 const ActuatorLimits& l) {
  char b[160];
  for (int i = 0; i < 4; ++i) {
    const double t = double(thrust_N(i));
    if (!std::isfinite(t) || t < l.thrust_min_N - l.tolerance || t > l.thrust_max_N + l.tolerance) {
      std::snprintf(b, sizeof b, "rotor %d thrust %g N outside [%g, %g] N", i, t, l.thrust_min_N,
                    l.thrust_max_N);
      return b;
    }
  }
  for (int i = 0; i < kJoints; ++i) {
    const double t = double(torque_Nm(i));
    const double lim = double(l.torque_limit_Nm(i));
    if (!std::isfinite(t) || std::abs(t) > lim + l.tolerance) {
      std::snprintf(b, sizeof b, "joint %d torque %g N m outside [%g, %g] N m", i, t, -lim, lim);
      return b;
    }
  }
  return std::string();
}

/// Recovery time [ticks] from `from` on: the first tick k >= from such that error[j] <=
/// threshold for every j in [k, k + hold_ticks), the window inside the trace; -1 when there is
/// none (never recovered within the flight). A non-finite error counts as above the threshold.
inline long recovery_ticks(const std::vector<double>& error, long from, double threshold,
                           long hold_ticks) {
  const long n = long(error.size());
  long run = 0;  // consecutive ticks within the threshold ending at k
  for (long k = std::max(from, 0L); k < n; ++k) {
    run =
        (std::isfinite(error[std::size_t(k)]) && error[std::size_t(k)] <= threshold) ? run + 1 : 0;
    if (run >= hold_ticks) return k - hold_ticks + 1 - from;
  }
  return -1;
}

}  // namespace fault_campaign
