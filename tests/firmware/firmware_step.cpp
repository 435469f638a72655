// The float control path of the firmware port (see firmware_step.hpp). Compiled for the host
// replay and for the Cortex-M7 image from this one source.
#include "firmware_step.hpp"

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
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
constexpr int kTicksPerPolicyStep = 3;  // 300 Hz inner loop, 100 Hz policy
constexpr float kInnerDt_s = 1.0f / 300.0f;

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

// Everything the control path keeps between ticks, in static storage (the paper actor alone is
// ~0.75 MB: never on the stack). Objects are built once at start-up; firmware_init() resets them.
struct ControlPath {
  PlatformParams<float, kJoints> platform = default_platform<float>();
  ActionParams<float, kJoints> action_params = default_action_params(platform.arm);
  MellingerParams<float> mellinger;
  DelayEstimatorController<float, kJoints> inner{default_delay_estimator_params(platform)};
  QuadXAllocator<float> allocator{allocator_params_from_platform(platform)};
  std::uint32_t tick = 0;
  bool actor_ok = false;
  InnerLoopReference<float, kJoints> reference;
  float thrust_N = 0.0f;
  FirmwareCommands last{};
  ControlPath() noexcept { mellinger.mass_kg = platform.total_mass_kg(); }
};

ControlPath g_path;
Actor g_actor;

PolicyState<float, kJoints> policy_state(const FirmwareSample& s) noexcept {
  PolicyState<float, kJoints> ps;
  ps.T_WB = SE3<float>(Quaternion<float>(s.q_WB[0], s.q_WB[1], s.q_WB[2], s.q_WB[3]).normalized(),
                       Vector3<float>(s.p_WB_m[0], s.p_WB_m[1], s.p_WB_m[2]));
  ps.v_WB = Vector3<float>(s.v_WB_m_s[0], s.v_WB_m_s[1], s.v_WB_m_s[2]);
  ps.omega_B = Vector3<float>(s.omega_B_rad_s[0], s.omega_B_rad_s[1], s.omega_B_rad_s[2]);
  ps.theta_rad = Eigen::Vector3f(s.theta_rad[0], s.theta_rad[1], s.theta_rad[2]);
  ps.theta_dot_rad_s =
      Eigen::Vector3f(s.theta_dot_rad_s[0], s.theta_dot_rad_s[1], s.theta_dot_rad_s[2]);
  return ps;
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
  const ArmFrames<float, kJoints> f = forward_kinematics(g_path.platform.arm, T_yaw, theta_d);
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

}  // namespace

const char* firmware_actor_name() noexcept { return kActorName; }

bool firmware_init() noexcept {
  g_path.actor_ok = actor_data::load(g_actor);
  g_path.inner.reset();
  g_path.allocator.reset();
  g_path.tick = 0;
  g_path.reference = InnerLoopReference<float, kJoints>();
  g_path.thrust_N = g_path.mellinger.mass_kg * kGravity<float>;
  g_path.last = FirmwareCommands{};
  return g_path.actor_ok;
}

bool firmware_policy_only(const FirmwareSample& sample, float action_out[10]) noexcept {
  const Observation<float, kJoints> ob =
      build_observation(g_path.platform.arm, policy_state(sample), goal_pose(sample));
  const Actor::Output out = g_actor.update(ob.o);
  for (int i = 0; i < 10; ++i) action_out[i] = out.action(i);
  return out.valid;
}

FirmwareCommands firmware_step(const FirmwareSample& s) noexcept {
  FirmwareCommands c = g_path.last;
  c.status &= ~(kStatusPolicyTick | kStatusInnerValid | kStatusAllocSaturated);
  if (!g_path.actor_ok) c.status |= kStatusInitFailed;

  // 100 Hz: observation -> actor, stimulus -> decode -> Mellinger (held for three ticks).
  if (g_path.tick % kTicksPerPolicyStep == 0) {
    c.status |= kStatusPolicyTick;
    c.status &= ~(kStatusPolicyValid | kStatusObservationValid | kStatusMellingerValid);
    const Observation<float, kJoints> ob =
        build_observation(g_path.platform.arm, policy_state(s), goal_pose(s));
    if (ob.valid) c.status |= kStatusObservationValid;
    const Actor::Output pa = g_actor.update(ob.o);
    if (pa.valid && ob.valid) c.status |= kStatusPolicyValid;
    for (int i = 0; i < 10; ++i) c.policy_action[i] = pa.action(i);

    const Eigen::Matrix<float, 10, 1> raw = encode_action(g_path.action_params, stimulus_action(s));
    const DecodedAction<float, kJoints> a = decode_action(g_path.action_params, raw);
    const ThrustDecomposition<float> d =
        mellinger_decompose(a.a_d_W_m_s2, a.psi_d_rad, g_path.mellinger);
    if (d.valid && a.valid) {
      c.status |= kStatusMellingerValid;
      g_path.reference.R_WB_d = d.R_WB_d;
      g_path.reference.omega_B_d = a.omega_d_B_rad_s;
      g_path.reference.theta_d = a.theta_d_rad;
      g_path.thrust_N = d.thrust_N;
      for (int i = 0; i < 10; ++i) c.flown_action[i] = a.physical(i);
    }
  }

  // 300 Hz: inner loop -> allocation.
  InnerLoopMeasurement<float, kJoints> m;
  m.R_WB =
      Quaternion<float>(s.q_WB[0], s.q_WB[1], s.q_WB[2], s.q_WB[3]).normalized().toRotationMatrix();
  m.omega_B = Vector3<float>(s.omega_B_rad_s[0], s.omega_B_rad_s[1], s.omega_B_rad_s[2]);
  m.theta = Eigen::Vector3f(s.theta_rad[0], s.theta_rad[1], s.theta_rad[2]);
  m.theta_dot = Eigen::Vector3f(s.theta_dot_rad_s[0], s.theta_dot_rad_s[1], s.theta_dot_rad_s[2]);
  const InnerLoopCommand<float, kJoints> u = g_path.inner.update(g_path.reference, m, kInnerDt_s);
  if (u.valid) c.status |= kStatusInnerValid;
  Eigen::Vector4f w;
  w << g_path.thrust_N, u.torque_B_Nm;
  const AllocationResult<float>& r = g_path.allocator.allocate(w);
  if (r.saturated) c.status |= kStatusAllocSaturated;
  for (int i = 0; i < 4; ++i) c.rotor_thrust_N[i] = r.thrust_N(i);
  for (int i = 0; i < kJoints; ++i) c.joint_torque_Nm[i] = u.joint_torque_Nm(i);

  ++g_path.tick;
  g_path.last = c;
  return c;
}

}  // namespace aeromanip_fw
