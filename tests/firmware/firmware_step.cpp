// The float control path of the firmware port (see firmware_step.hpp): the library's composed
// FlightController<DelayEstimatorController<float, 3>, policy> with its default parameters
// (policy 100 Hz, inner loop 300 Hz). Compiled for the host replay and for the Cortex-M7 image
// from this one source.
#include "firmware_step.hpp"

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/pipeline/measurement.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/observation.hpp"

#ifdef AEROMANIP_FW_PAPER_ACTOR
#include "paper_policy_f32.hpp"  // generated at build time by policy_tools export-header
namespace actor_data = paper_policy_f32;
#else
#include "../data/policy/small_policy_f32.hpp"
namespace actor_data = small_policy_f32;
#endif

namespace aeromanip_fw {
namespace {

using namespace aeromanip;
constexpr int kJoints = 3;

#ifdef AEROMANIP_FW_PAPER_ACTOR
using Actor = MlpPolicy<float, Activation::kElu, 33, 512, 256, 128, 10>;
constexpr const char* kActorName = "paper 33-512-256-128-10";
#else
using Actor = MlpPolicy<float, Activation::kElu, 33, 64, 64, 10>;
constexpr const char* kActorName = "small 33-64-64-10";
#endif

// Outer stimulus flown in place of the (untrained) actor: a PD law that holds the base where the
// end effector, in the fixed posture kStimulusTheta and at the goal yaw, sits on the goal
// position: a_d = kKp (p_d - p) - kKd v (omega_n = 2 rad/s, zeta = 0.8), omega_d = 0,
// psi_d = goal yaw, theta_d = kStimulusTheta. decode_action clips a_d to its +-4 m/s^2 range.
constexpr float kKp = 4.0f;
constexpr float kKd = 3.2f;
constexpr float kStimulusTheta[kJoints] = {0.3f, -0.5f, 0.2f};

// The outer policy the flight controller flies: the compiled-in actor runs on every policy tick
// on the controller's own observation (its output is returned and compared), and the action
// handed back is the stimulus' (the fixture actors cannot fly). It reads the sample of the
// current tick for the stimulus (set by firmware_step before the controller's step).
struct StimulusPolicy {
  struct Output {
    Eigen::Matrix<float, 10, 1> action;
    bool valid;
  };
  Output update(const Eigen::Matrix<float, 33, 1>& o) noexcept;
  void reset() noexcept;
  const FirmwareSample* sample = nullptr;
  Eigen::Matrix<float, 10, 1> actor_action = Eigen::Matrix<float, 10, 1>::Zero();
  bool actor_valid = false;
};

using Controller = FlightController<DelayEstimatorController<float, kJoints>, StimulusPolicy>;

// Everything the control path keeps between ticks, in static storage (the paper actor alone is
// ~0.75 MB: never on the stack). Built once at start-up (in this order); firmware_init() re-arms.
Actor g_actor;
StimulusPolicy g_policy;
Controller g_fc(Controller::default_params(default_platform<float>(), 100.0f, 300.0f), g_policy);
bool g_actor_ok = false;
bool g_observation_valid = false;
FirmwareCommands g_last{};

FlightMeasurement<float, kJoints> measurement(const FirmwareSample& s) noexcept {
  FlightMeasurement<float, kJoints> m;
  m.p_WB = Vector3<float>(s.p_WB_m[0], s.p_WB_m[1], s.p_WB_m[2]);
  m.q_WB = Quaternion<float>(s.q_WB[0], s.q_WB[1], s.q_WB[2], s.q_WB[3]);
  m.v_WB = Vector3<float>(s.v_WB_m_s[0], s.v_WB_m_s[1], s.v_WB_m_s[2]);
  m.omega_B = Vector3<float>(s.omega_B_rad_s[0], s.omega_B_rad_s[1], s.omega_B_rad_s[2]);
  m.theta_rad = Eigen::Vector3f(s.theta_rad[0], s.theta_rad[1], s.theta_rad[2]);
  m.theta_dot_rad_s =
      Eigen::Vector3f(s.theta_dot_rad_s[0], s.theta_dot_rad_s[1], s.theta_dot_rad_s[2]);
  m.valid = true;
  return m;
}

SE3<float> goal_pose(const FirmwareSample& s) noexcept {
  return goal_from_position_rpy(
      Vector3<float>(s.goal_p_WG_m[0], s.goal_p_WG_m[1], s.goal_p_WG_m[2]),
      Vector3<float>(s.goal_rpy_rad[0], s.goal_rpy_rad[1], s.goal_rpy_rad[2]));
}

// The stimulus' physical action [a_d, omega_d, psi_d, theta_d] (see kKp above).
Eigen::Matrix<float, 10, 1> stimulus_action(const FirmwareSample& s) noexcept {
  using L = ActionLayout<kJoints>;
  const float yaw = s.goal_rpy_rad[2];
  const Eigen::Vector3f theta_d(kStimulusTheta[0], kStimulusTheta[1], kStimulusTheta[2]);
  const SE3<float> T_yaw(rotation_from_euler_zyx(Vector3<float>(0.0f, 0.0f, yaw)),
                         Vector3<float>::Zero());
  const ArmFrames<float, kJoints> f =
      forward_kinematics(g_fc.params().platform.arm, T_yaw, theta_d);
  const Vector3<float> p_d =
      Vector3<float>(s.goal_p_WG_m[0], s.goal_p_WG_m[1], s.goal_p_WG_m[2]) - f.T_WE.translation();
  const Vector3<float> p(s.p_WB_m[0], s.p_WB_m[1], s.p_WB_m[2]);
  const Vector3<float> v(s.v_WB_m_s[0], s.v_WB_m_s[1], s.v_WB_m_s[2]);
  Eigen::Matrix<float, 10, 1> x = Eigen::Matrix<float, 10, 1>::Zero();
  x.segment<3>(L::kAccel) = kKp * (p_d - p) - kKd * v;
  x(L::kYaw) = yaw;
  x.segment<kJoints>(L::kJoints) = theta_d;
  return x;
}

StimulusPolicy::Output StimulusPolicy::update(const Eigen::Matrix<float, 33, 1>& o) noexcept {
  const Actor::Output a = g_actor.update(o);
  actor_action = a.action;
  actor_valid = a.valid;
  Output out;
  out.action = encode_action(g_fc.params().action, stimulus_action(*sample));
  out.valid = out.action.allFinite();
  return out;
}

void StimulusPolicy::reset() noexcept {
  g_actor.reset();
  actor_action.setZero();
  actor_valid = false;
}

}  // namespace

const char* firmware_actor_name() noexcept { return kActorName; }

bool firmware_init() noexcept {
  g_actor_ok = actor_data::load(g_actor);
  g_fc.arm();  // every history restarts, the next step is a policy tick (resets the actor)
  g_observation_valid = false;
  g_last = FirmwareCommands{};
  return g_actor_ok;
}

bool firmware_policy_only(const FirmwareSample& sample, float action_out[10]) noexcept {
  const Observation<float, kJoints> ob = g_fc.observe(measurement(sample), goal_pose(sample));
  const Actor::Output out = g_actor.update(ob.o);
  for (int i = 0; i < 10; ++i) action_out[i] = out.action(i);
  return out.valid;
}

FirmwareCommands firmware_step(const FirmwareSample& s) noexcept {
  FirmwareCommands c = g_last;
  const bool policy_tick = g_fc.policy_due();
  g_policy.sample = &s;
  const Controller::Output& o = g_fc.step(measurement(s), goal_pose(s));
  g_policy.sample = nullptr;
  if (policy_tick) {
    g_observation_valid = g_fc.telemetry().observation.valid;
    for (int i = 0; i < 10; ++i) c.policy_action[i] = g_policy.actor_action(i);
  }
  for (int i = 0; i < 10; ++i) c.flown_action[i] = g_fc.telemetry().action.physical(i);
  for (int i = 0; i < 4; ++i) c.rotor_thrust_N[i] = o.rotor_thrust_N(i);
  for (int i = 0; i < kJoints; ++i) c.joint_torque_Nm[i] = o.joint_torque_Nm(i);
  c.status = o.status.bits << kStatusFlightShift;
  if (policy_tick) c.status |= kStatusPolicyTick;
  if (g_policy.actor_valid && g_observation_valid) c.status |= kStatusPolicyValid;
  if (g_observation_valid) c.status |= kStatusObservationValid;
  if (!g_actor_ok) c.status |= kStatusInitFailed;
  g_last = c;
  return c;
}

}  // namespace aeromanip_fw
