#pragma once
// One figure-eight trial: a randomised plant hovers at the path start, the goal then moves along
// the lemniscate at the condition's speed while the composed flight controller (RL policy over
// one inner loop) tracks it with the end effector, grasping the payload at the pick-up point and
// releasing it at the drop-off point. The loop is the training loop's
// (learning/reach_task.hpp): every 300 Hz tick the sensor readings become the measurement, the
// controller steps (the policy on its 100 Hz ticks), the plant steps with the rotor thrusts and
// joint torques. Errors and the grasp test use the TRUE end-effector position.
// docs/figure_eight.md states the grasp rule, the metrics and the success definition.
// App side: allocates (the trace), never on a flight path.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/sim/environment.hpp"
#include "aeromanip/sim/flight_measurement.hpp"
#include "path.hpp"
#include "scenario.hpp"

#ifdef AEROMANIP_WITH_MUJOCO
#include "mujoco_plant.hpp"
#endif

namespace figure_eight {

using Actor = aeromanip::CompactActorf;
/// The hand-written outer loop (scenario outer_loop "model_based").
using ModelBasedOuter = aeromanip::ModelBasedOuterLoop<float, 3>;

/// Grasp state of a trace sample.
enum class GraspState : int { kBefore = 0, kHolding = 1, kReleased = 2, kMissed = 3 };

struct TraceSample {
  float t_s;
  Eigen::Vector3f goal, ee;
  float error_m;
  int grasp;
};

struct TrialResult {
  bool terminated = false;
  std::string termination;                                   ///< why ("" when it flew to the end)
  double rmse_m = std::numeric_limits<double>::quiet_NaN();  ///< over the moving part
  /// The RMSE split along the path (rmse^2 = along^2 + cross^2): the error's component along the
  /// path's tangent at the goal (positive: the goal ahead of the gripper, i.e. lag) and the rest.
  double along_track_rmse_m = std::numeric_limits<double>::quiet_NaN();
  double cross_track_rmse_m = std::numeric_limits<double>::quiet_NaN();  ///< normal to the path
  /// Mean of the along-track component over the moving part: how far the gripper trails.
  double lag_mean_m = std::numeric_limits<double>::quiet_NaN();
  double max_error_m = std::numeric_limits<double>::quiet_NaN();
  bool grasped = false;
  double grasp_time_s = std::numeric_limits<double>::quiet_NaN();
  double grasp_error_m = std::numeric_limits<double>::quiet_NaN();  ///< at the grasp tick
  double drop_error_m = std::numeric_limits<double>::quiet_NaN();   ///< at the release tick
  bool success = false;
  std::vector<TraceSample> trace;  ///< at the policy rate, when asked for
};

/// Everything fixed for one trial besides the inner loop.
struct TrialSetup {
  const Scenario* scenario = nullptr;
  const Lemniscate* path = nullptr;
  Condition condition;
  std::uint64_t seed = 0;
  bool record_trace = false;
};

constexpr double kInnerRateHz = 300.0;
constexpr double kPolicyRateHz = 100.0;
constexpr double kTooFarM = 5.5;  ///< the reach task's termination distance
constexpr double kGroundM = 0.1;  ///< base below this height: crashed
constexpr double kPi = 3.14159265358979323846;

/// The plant parameters of a trial: default randomisation (link lengths, motor lag, joint
/// stiffness/damping) without the payload at reset, and an initial state near the path start.
template <typename S>
aeromanip::sim::PlantParams<S, 3> plant_params(const Lemniscate& path) {
  using namespace aeromanip;
  sim::PlantParams<S, 3> pp;
  pp.control_dt_s = S(1.0 / kInnerRateHz);
  auto& r = pp.randomization;
  r.payload_at_reset = false;
  // Base placed so that the gripper of the level, unrotated vehicle with the arm at the centre
  // of its joint ranges is at the path start.
  const PlatformParams<double, 3> nominal = default_platform<double>();
  Eigen::Vector3d q_mid;
  for (int i = 0; i < 3; ++i) {
    const auto& j = nominal.arm.joints[static_cast<std::size_t>(i)];
    q_mid(i) = 0.5 * (j.lower_rad + j.upper_rad);
  }
  const Eigen::Vector3d p_BE =
      forward_kinematics(nominal.arm, SE3<double>(), q_mid).T_WE.translation();
  const Eigen::Vector3d base = path.position(0.0) - p_BE;
  r.position_centre_m = base.cast<S>();
  r.position_half_range_m = Vector3<S>::Constant(S(0.05));
  r.roll_pitch_half_range_rad = S(0.03);
  r.yaw_half_range_rad = S(0.1);
  r.velocity_half_range_m_s = S(0.05);
  r.rate_half_range_rad_s = S(0.05);
  r.joint_range_fraction = S(0.05);
  r.joint_rate_half_range_rad_s = S(0.05);
  return pp;
}

/// Our multibody plant with its sensors, in float like the training loop.
class OursPlant {
 public:
  explicit OursPlant(const Lemniscate& path)
      : env_(plant_params<float>(path), aeromanip::sim::SensorParams<float>()) {}
  /// A fresh trial: set_wind() persists across Plant::reset(), so the wind is cleared first.
  bool reset(std::uint64_t seed, std::string&) {
    env_.plant().set_wind(Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero());
    env_.reset(seed);
    return true;
  }
  aeromanip::FlightMeasurement<float, 3> measurement() const {
    return aeromanip::sim::measurement_from_readings(env_.readings());
  }
  bool step(const Eigen::Vector4f& thrust_N, const Eigen::Vector3f& joint_torque_Nm) {
    return env_.step(thrust_N, joint_torque_Nm) != aeromanip::sim::StepStatus::kStateRejected;
  }
  Eigen::Vector3d ee_position() const {
    return env_.plant().end_effector_pose().translation().cast<double>();
  }
  double base_height() const { return double(env_.plant().state().p_WB.z()); }
  /// The trial's (randomised) arm.
  aeromanip::ArmModel<float, 3> arm() const { return env_.plant().platform().arm; }
  void grasp(double kg) { env_.plant().grasp(float(kg)); }
  void release() { env_.plant().release(); }
  void set_wind(const Eigen::Vector3d& f) {
    env_.plant().set_wind(f.cast<float>(), Eigen::Vector3f::Zero());
  }

 private:
  aeromanip::sim::Environment<float, 3> env_;
};

#ifdef AEROMANIP_WITH_MUJOCO
/// MuJoCo 2.2.2 simulating the same (randomised) vehicle, in double; the sensor model is ours.
class MujocoPlantAdapter {
 public:
  explicit MujocoPlantAdapter(const Lemniscate& path)
      : params_(plant_params<double>(path)),
        ref_(params_),
        sensors_(aeromanip::sim::SensorParams<double>(), params_.control_dt_s) {}
  bool reset(std::uint64_t seed, std::string& error) {
    ref_.reset(seed);
    mj_.reset(new aeromanip::mujoco_adapter::MujocoPlant<3>(ref_));
    if (!mj_->ok()) {
      error = "MuJoCo model: " + mj_->error();
      return false;
    }
    state_ = mj_->state();
    sensors_.reset(seed, state_);
    return true;
  }
  aeromanip::FlightMeasurement<float, 3> measurement() const {
    return aeromanip::sim::measurement_from_readings(sensors_.readings()).template cast<float>();
  }
  bool step(const Eigen::Vector4f& thrust_N, const Eigen::Vector3f& joint_torque_Nm) {
    mj_->step(thrust_N.cast<double>(), joint_torque_Nm.cast<double>());
    state_ = mj_->state();
    if (!state_.finite()) return false;
    sensors_.update(state_);
    return true;
  }
  Eigen::Vector3d ee_position() const {
    using namespace aeromanip;
    const SE3<double> T_WB(state_.q_WB.normalized(), state_.p_WB);
    return forward_kinematics(ref_.model().arm, T_WB, state_.q).T_WE.translation();
  }
  double base_height() const { return state_.p_WB.z(); }
  /// The trial's (randomised) arm, in the controller's float.
  aeromanip::ArmModel<float, 3> arm() const { return ref_.model().arm.template cast<float>(); }
  void grasp(double kg) {
    mj_->grasp(aeromanip::sim::sphere_payload<double>(kg, params_.payload_radius_m,
                                                      params_.payload_offset_E));
  }
  void release() { mj_->release(); }
  void set_wind(const Eigen::Vector3d& f) { mj_->set_wind(f, Eigen::Vector3d::Zero()); }

 private:
  aeromanip::sim::PlantParams<double, 3> params_;
  aeromanip::sim::Plant<double, 3> ref_;
  std::unique_ptr<aeromanip::mujoco_adapter::MujocoPlant<3>> mj_;
  aeromanip::sim::SensorSuite<double, 3> sensors_;
  aeromanip::sim::PlantState<double, 3> state_;
};
#endif

/// The goal pose at arc length s.
inline aeromanip::SE3<float> goal_pose(const Scenario& sc, const Lemniscate& path, double s) {
  const Eigen::Vector3d p = path.position(s);
  const OrientationSpec& o = sc.orientation;
  double yaw = o.yaw_deg * kPi / 180.0;
  if (o.mode == OrientationMode::kTangent) {
    const Eigen::Vector3d t = path.tangent(s);
    yaw += std::atan2(t.y(), t.x());
  }
  const Eigen::Vector3d rpy(o.roll_deg * kPi / 180.0, o.pitch_deg * kPi / 180.0, yaw);
  return aeromanip::goal_from_position_rpy<float>(p.cast<float>(), rpy.cast<float>());
}

/// Fly one trial with controller parameters `params` and outer loop `actor` (an RL policy or the
/// model-based outer loop) on plant `plant`.
template <class Inner, class Outer, class PlantT>
TrialResult fly_trial(const TrialSetup& setup,
                      const typename aeromanip::FlightController<Inner, Outer>::Params& params,
                      Outer& actor, PlantT& plant) {
  using namespace aeromanip;
  using Controller = FlightController<Inner, Outer>;
  const Scenario& sc = *setup.scenario;
  const Lemniscate& path = *setup.path;
  TrialResult res;
  std::string error;
  if (!plant.reset(setup.seed, error)) {
    res.terminated = true;
    res.termination = error;
    return res;
  }
  Controller fc(params, actor);
  if (sc.controller.calibrated_arm && !fc.set_kinematic_arm(plant.arm())) {
    res.terminated = true;
    res.termination = "the plant's arm is not a valid kinematic model for the controller";
    return res;
  }
  fc.arm();

  const double dt = 1.0 / kInnerRateHz;
  const double v = setup.condition.speed_m_s;
  const double length = path.total_length_m();
  const SpeedProfile speed{v, sc.trajectory.speed_ramp_s};
  const double move_s = speed.duration(length);
  const long long settle_ticks = std::llround(sc.settle_s * kInnerRateHz);
  const long long move_ticks = static_cast<long long>(std::ceil(move_s * kInnerRateHz));
  const long long ticks = settle_ticks + move_ticks + 1;
  const int decimation = static_cast<int>(std::lround(kInnerRateHz / kPolicyRateHz));
  const double t_pick = sc.settle_s + speed.passing_time(sc.payload.pick_up_fraction, length);
  const double t_drop = sc.settle_s + speed.passing_time(sc.payload.drop_off_fraction, length);
  const Eigen::Vector3d p_pick = path.position(sc.payload.pick_up_fraction * length);
  const bool with_payload = setup.condition.payload_kg > 0;
  const GustSpec& gust = sc.disturbances.gust;
  const long long delay_ticks = std::llround(sc.disturbances.latency_ms * 1e-3 * kInnerRateHz);
  const bool goal_motion_used =
      params.goal_motion.relative_velocity || params.goal_motion.acceleration_gain > 0.0f;
  std::deque<FlightMeasurement<float, 3>> delayed;

  GraspState grasp = GraspState::kBefore;
  bool wind_on = false;
  double sum_sq = 0, max_err = 0, sum_along = 0, sum_along_sq = 0;
  long long n_moving = 0;
  if (setup.record_trace) res.trace.reserve(std::size_t(ticks / decimation + 2));
  for (long long k = 0; k < ticks; ++k) {
    const double t = double(k) * dt;
    const bool moving = k >= settle_ticks;
    const double s = moving ? std::min(speed.arc_length(t - sc.settle_s), length) : 0.0;
    const SE3<float> T_WG = goal_pose(sc, path, s);
    // What the controller is given: the same goal, or the one preview_s ahead on the path.
    const double preview = sc.trajectory.preview_s;
    const double tau_cmd = t - sc.settle_s + std::max(preview, 0.0);
    const double s_cmd_raw = speed.arc_length(tau_cmd);
    const SE3<float> T_WG_cmd =
        preview > 0.0 ? goal_pose(sc, path, std::min(std::max(s_cmd_raw, 0.0), length)) : T_WG;
    // The commanded goal's motion, for controllers with params.goal_motion enabled: at rest
    // before it starts and after it stops, otherwise its speed along the path and that speed
    // squared times the curvature vector (plus the ramp's tangential acceleration); the
    // acceleration taken the controller's acceleration preview ahead.
    if (goal_motion_used) {
      const PathGoalMotion gm =
          path_goal_motion(path, speed, tau_cmd, sc.controller.goal_acceleration_preview_s);
      fc.set_goal_motion(gm.velocity.cast<float>(), gm.acceleration.cast<float>());
    }
    const Eigen::Vector3d p_E = plant.ee_position();
    const double err = (p_E - T_WG.translation().cast<double>()).norm();

    // Payload: grasped at the first tick inside the window around the goal's passage through
    // the pick-up point at which the true gripper is within the tolerance of that point;
    // released when the goal passes the drop-off point.
    if (with_payload && grasp == GraspState::kBefore) {
      if (t > t_pick + sc.payload.window_s) {
        grasp = GraspState::kMissed;
      } else if (t >= t_pick - sc.payload.window_s &&
                 (p_E - p_pick).norm() <= sc.payload.tolerance_m) {
        plant.grasp(setup.condition.payload_kg);
        grasp = GraspState::kHolding;
        res.grasped = true;
        res.grasp_time_s = t;
        res.grasp_error_m = (p_E - p_pick).norm();
      }
    }
    if (grasp == GraspState::kHolding && t >= t_drop) {
      plant.release();
      grasp = GraspState::kReleased;
      res.drop_error_m = (p_E - path.position(sc.payload.drop_off_fraction * length)).norm();
    }
    // Gust over [start, start + duration) of the moving part.
    if (gust.enabled) {
      const double tm = t - sc.settle_s;
      const bool on = moving && tm >= gust.start_s && tm < gust.start_s + gust.duration_s;
      if (on != wind_on) {
        plant.set_wind(on ? gust.force_W_N : Eigen::Vector3d::Zero());
        wind_on = on;
      }
    }

    if (moving) {
      const double along = (T_WG.translation().cast<double>() - p_E).dot(path.tangent(s));
      sum_along += along;
      sum_along_sq += along * along;
      sum_sq += err * err;
      max_err = std::max(max_err, err);
      ++n_moving;
    }
    if (setup.record_trace && k % decimation == 0)
      res.trace.push_back(
          {float(t), T_WG.translation(), p_E.cast<float>(), float(err), static_cast<int>(grasp)});
    if (!std::isfinite(err) || err > kTooFarM) {
      res.termination = "end effector beyond 5.5 m of the goal";
      res.terminated = true;
      break;
    }
    if (plant.base_height() < kGroundM) {
      res.termination = "base below 0.1 m (crashed)";
      res.terminated = true;
      break;
    }

    delayed.push_back(plant.measurement());
    while (static_cast<long long>(delayed.size()) > delay_ticks + 1) delayed.pop_front();
    const auto& out = fc.step(delayed.front(), T_WG_cmd);
    if (!out.rotor_thrust_N.allFinite() || !out.joint_torque_Nm.allFinite()) {
      res.termination = "non-finite command";
      res.terminated = true;
      break;
    }
    if (out.status.has(FlightFlag::kFailsafe)) {
      res.termination = "flight controller failsafe";
      res.terminated = true;
      break;
    }
    if (!plant.step(out.rotor_thrust_N, out.joint_torque_Nm)) {
      res.termination = "plant state not finite";
      res.terminated = true;
      break;
    }
  }
  if (!res.terminated && n_moving > 0) {
    res.rmse_m = std::sqrt(sum_sq / double(n_moving));
    res.along_track_rmse_m = std::sqrt(sum_along_sq / double(n_moving));
    res.cross_track_rmse_m = std::sqrt(std::max(0.0, sum_sq - sum_along_sq) / double(n_moving));
    res.lag_mean_m = sum_along / double(n_moving);
    res.max_error_m = max_err;
  }
  res.success =
      !res.terminated && (!with_payload || res.grasped) && res.max_error_m <= sc.max_error_m;
  return res;
}

/// Controller parameters of an inner loop by name (tde-literal: the paper's raw tau(t - L)).
template <class Inner>
typename aeromanip::FlightController<Inner, Actor>::Params controller_params(bool literal) {
  using namespace aeromanip;
  auto p = FlightController<Inner, Actor>::default_params(
      default_platform<float>(), float(kPolicyRateHz), float(kInnerRateHz));
  if (literal) set_paper_literal_estimator(p);
  return p;
}

}  // namespace figure_eight
