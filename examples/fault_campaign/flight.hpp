#pragma once
// One flight of the fault campaign (docs/faults.md): the reach task's randomised plant, sensors
// and goal distribution (learning::ReachTaskParams defaults, float as in training), the composed
// flight controller FlightController<InnerLoop, CampaignPolicy> with its default parameters (and
// the task's goal trim, heading frame and calibrated arm when those are on, as the reach task),
// wired as the reach task wires it:
//   every 300 Hz tick k:
//     m = measurement_from_readings(sensors)  -> FaultInjector::measurement(k, m)
//     CampaignPolicy::set_hold(hold_action(k)); out = controller.step(m', goal)
//     the command is checked against the actuator limits (finite, inside them)
//     FaultInjector::before_step(k, plant); Environment::step(rotor_thrust(k, out.thrust), out.tau)
//     termination: a rejected (non-finite) plant state, the end effector more than 5.5 m from
//       the goal, or the base or the end effector below the floor z = 0 of {W}.
// Seeding: std::mt19937_64 seeded with the flight's seed draws, in this order, the environment's
// reset seed (plant randomisation and sensor noise), the goal (sample_goal) and the seed of the
// fault's own noise, so one seed is the same flight for every fault and inner loop until the
// fault acts.
// Metrics (the error is |p_WE - p_WG| of the TRUE end effector after each tick's plant step):
//   pre-fault band  the largest error over the second before the injection;
//   rmse            sqrt(mean error^2) over the ticks from the injection to the end of the flight
//                   (surviving flights only);
//   recovery        the time from the fault's end (FaultInjector::end_tick()) to the first tick
//                   from which the error stays within max(1.5 x band, 5 cm) for 0.5 s (the
//                   window inside the flight); never (infinite) otherwise or when terminated.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "aeromanip/learning/reach_task.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/policy/reward.hpp"
#include "aeromanip/sim/environment.hpp"
#include "aeromanip/sim/flight_measurement.hpp"
#include "faults.hpp"

namespace fault_campaign {

/// The reach task's default parameters (what the policies were trained in).
inline const aeromanip::learning::ReachTaskParams<Scalar>& reach_params() {
  static const aeromanip::learning::ReachTaskParams<Scalar> p;
  return p;
}

/// The task, the timing and the metric definitions of a flight.
struct FlightConfig {
  /// Plant (randomisation), sensors, goal distribution, rates, the 5.5 m limit: the reach task's.
  aeromanip::learning::ReachTaskParams<Scalar> task = reach_params();
  double duration_s = 8.0;
  double inject_s = 3.0;  ///< rounded to a policy tick
  FaultParams faults;
  double pre_window_s = 1.0;  ///< the band is taken over this window before injection
  double band_factor = 1.5;   ///< recovered: error <= max(band_factor x band, band_floor_m)
  double band_floor_m = 0.05;
  double recovery_hold_s = 0.5;  ///< ... for this long
  double floor_z_m = 0.0;        ///< base or end effector below: crashed
  /// The limits every command is checked against; empty: those of the plant's platform.
  std::optional<ActuatorLimits> limits;

  /// nullptr when consistent, otherwise what is wrong.
  const char* validate() const {
    if (!(duration_s > 0) || !(inject_s > pre_window_s) || !(inject_s < duration_s))
      return "flight: need 0 < pre_window < inject < duration";
    if (!(band_factor >= 1) || !(band_floor_m >= 0) || !(recovery_hold_s > 0))
      return "flight: recovery definition invalid";
    if (faults.rotor_index < 0 || faults.rotor_index > 3) return "flight: rotor index not 0..3";
    if (const char* m = task.validate()) return m;
    return nullptr;
  }
};

/// What one flight gave.
struct FlightResult {
  bool survived = true;
  std::string termination;  ///< empty, "non_finite", "too_far" or "floor"
  double terminated_at_s = std::numeric_limits<double>::quiet_NaN();
  bool terminated_before_injection = false;
  double band_m = std::numeric_limits<double>::quiet_NaN();  ///< pre-fault band
  double rmse_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN unless survived
  double recovery_s = std::numeric_limits<double>::infinity();
  long violations = 0;  ///< ticks with a command outside the limits or non-finite
  std::string first_violation;
  long bad_measurement_ticks = 0;  ///< ticks the controller flagged kBadMeasurement
  long failsafe_ticks = 0;         ///< ticks it flew its failsafe output
  long held_policy_ticks = 0;      ///< policy ticks with a frozen action (stuck_action)
};

/// What a flight's observer sees after each tick.
struct TickView {
  long tick;
  const Measurement& true_measurement;  ///< from the sensors
  const Measurement& measurement;       ///< what the controller received
  const Vector4& thrust_sent_N;         ///< to the plant (after the rotor fault)
  double error_m;                       ///< end-effector position error after the step
};

struct NoObserver {
  template <class Controller>
  void operator()(const TickView&, const Controller&,
                  const aeromanip::sim::Environment<Scalar, 3>&) const {}
};

/// Fly one flight (see the header comment) with the given policy. The observer is called after
/// every tick with (TickView, controller, environment).
template <class InnerLoop, class Observer = NoObserver>
FlightResult fly(const FlightConfig& cfg, FaultKind fault, CampaignPolicy& policy,
                 std::uint64_t seed, Observer&& observer = Observer()) {
  using namespace aeromanip;
  using Controller = FlightController<InnerLoop, CampaignPolicy>;
  const learning::ReachTaskParams<Scalar>& tp = cfg.task;
  const double rate = double(tp.inner_rate_Hz);
  const long divisor = long(std::lround(double(tp.inner_rate_Hz / tp.policy_rate_Hz)));
  const long ticks = ticks_of(cfg.duration_s, rate);
  const long inject = ticks_of(cfg.inject_s * double(tp.policy_rate_Hz), 1.0) * divisor;
  const long pre = ticks_of(cfg.pre_window_s, rate);

  std::mt19937_64 rng(seed);
  sim::Environment<Scalar, 3> env(tp.plant, tp.sensors);
  env.reset(rng());
  const SampledGoal<Scalar> goal = sample_goal(tp.goal, rng);
  FaultInjector faults(fault, cfg.faults, inject, rate, tp.sensors, rng());

  typename Controller::Params cp =
      Controller::default_params(tp.plant.platform, tp.policy_rate_Hz, tp.inner_rate_Hz);
  tp.configure(cp);  // the controller beyond the paper's, as the reach task has it
  Controller fc(cp, policy);
  if (tp.controller_knows_arm) fc.set_kinematic_arm(env.plant().platform().arm);
  fc.arm();
  const ActuatorLimits limits =
      cfg.limits ? *cfg.limits : ActuatorLimits::of(env.plant().platform());

  FlightResult r;
  std::vector<double> error(std::size_t(ticks), std::numeric_limits<double>::quiet_NaN());
  const Vector3<Scalar> p_WG = goal.T_WG.translation();
  for (long k = 0; k < ticks; ++k) {
    const Measurement m_true = sim::measurement_from_readings(env.readings());
    const Measurement m = faults.measurement(k, m_true);
    policy.set_hold(faults.hold_action(k));
    const typename Controller::Output& out = fc.step(m, goal.T_WG);
    if (out.status.has(FlightFlag::kBadMeasurement)) ++r.bad_measurement_ticks;
    if (out.status.has(FlightFlag::kFailsafe)) ++r.failsafe_ticks;
    const std::string bad = check_command(out.rotor_thrust_N, out.joint_torque_Nm, limits);
    if (!bad.empty()) {
      if (r.violations == 0) {
        char b[64];
        std::snprintf(b, sizeof b, "tick %ld (t = %.4f s): ", k, double(k) / rate);
        r.first_violation = b + bad;
      }
      ++r.violations;
    }
    faults.before_step(k, env.plant());
    const Vector4 thrust = faults.rotor_thrust(k, out.rotor_thrust_N);
    const sim::StepStatus st = env.step(thrust, out.joint_torque_Nm);
    const SE3<Scalar> T_WE = env.plant().end_effector_pose();
    const double e = double((T_WE.translation() - p_WG).norm());
    error[std::size_t(k)] = e;
    observer(TickView{k, m_true, m, thrust, e}, static_cast<const Controller&>(fc),
             static_cast<const sim::Environment<Scalar, 3>&>(env));
    const char* why = nullptr;
    if (st == sim::StepStatus::kStateRejected || !std::isfinite(e)) {
      why = "non_finite";
    } else if (e > double(tp.reward.max_ee_goal_distance_m)) {
      why = "too_far";
    } else if (double(env.plant().state().p_WB.z()) < cfg.floor_z_m ||
               double(T_WE.translation().z()) < cfg.floor_z_m) {
      why = "floor";
    }
    if (why != nullptr) {
      r.survived = false;
      r.termination = why;
      r.terminated_at_s = double(k + 1) / rate;
      r.terminated_before_injection = k < inject;
      break;
    }
  }
  r.held_policy_ticks = policy.held_updates();

  double band = 0;
  for (long k = inject - pre; k < inject; ++k) band = std::max(band, error[std::size_t(k)]);
  r.band_m = band;
  if (r.survived) {
    double s = 0;
    for (long k = inject; k < ticks; ++k) s += error[std::size_t(k)] * error[std::size_t(k)];
    r.rmse_m = std::sqrt(s / double(ticks - inject));
    const double threshold = std::max(cfg.band_factor * band, cfg.band_floor_m);
    const long rec =
        recovery_ticks(error, faults.end_tick(), threshold, ticks_of(cfg.recovery_hold_s, rate));
    if (rec >= 0) r.recovery_s = double(rec) / rate;
  }
  return r;
}

}  // namespace fault_campaign
