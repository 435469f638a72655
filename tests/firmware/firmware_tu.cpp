// Firmware translation unit: instantiates the control-path code in float with
// -fno-exceptions -fno-rtti. check_symbols.cmake fails if its object references the heap or
// exception throwing. Each floor adds the entry points a firmware port would call.
#include "aeromanip/aeromanip.hpp"

namespace fw {

using namespace aeromanip;

// Extern "C" entry points keep the instantiations in the object file.
extern "C" float fw_geometry(const float* in, float* out) {
  const Vector3<float> w(in[0], in[1], in[2]);
  const Matrix3<float> R = so3_exp(w);
  const Vector3<float> back = so3_log(R);
  const Vector3<float> rpy = euler_zyx_from_rotation(R);
  const Matrix3<float> R2 = rotation_from_euler_zyx(rpy);
  const auto n = normalize_quaternion(Quaternion<float>(in[3], in[4], in[5], in[6]));
  const Vector6<float> r6 = rotation_to_6d(R2);
  const SE3<float> T(R, w);
  const Vector6<float> xi = (T * T.inverse()).log();
  for (int i = 0; i < 6; ++i) out[i] = r6(i) + xi(i);
  const auto rates = body_rates_to_euler_rates(rpy, w);
  return back.sum() + geodesic_angle(n.q, Quaternion<float>(R)) + rates.rpy_dot.sum() +
         so3_left_jacobian_inverse(w).sum() + so3_right_jacobian(w).sum();
}

extern "C" float fw_kinematics(const float* in, float* out) {
  static const ArmModel<float, 3> arm = default_arm<float>();
  const SE3<float> T_WB(Quaternion<float>(in[0], in[1], in[2], in[3]).normalized(),
                        Vector3<float>(in[4], in[5], in[6]));
  const Eigen::Vector3f q(in[7], in[8], in[9]);
  const auto f = forward_kinematics(arm, T_WB, q);
  const auto J = end_effector_jacobians(f);
  const auto tw = end_effector_twist(f, Vector3<float>(in[10], in[11], in[12]),
                                     Vector3<float>(in[13], in[14], in[15]), q);
  for (int i = 0; i < 3; ++i) out[i] = f.T_WE.translation()(i) + tw.v_WE(i);
  return J.J_E_q.sum() + J.J_E_base.sum();
}

}  // namespace fw

// Policy floor: observation o(t) and action decoding (policy/observation.hpp, policy/action.hpp).
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/observation.hpp"

namespace fw {

using namespace aeromanip;

// in: q_WB (w, x, y, z) [0..3], p_WB [4..6], v_WB [7..9], omega_B [10..12], theta [13..15],
// theta_dot [16..18], goal p [19..21], goal rpy [22..24], raw network output [25..34].
// out: o(t) [0..32], decoded physical action [33..42]. Returns valid/clipped bits.
extern "C" int fw_policy_io(const float* in, float* out) {
  static const ArmModel<float, 3> arm = default_arm<float>();
  static const ActionParams<float, 3> action_params = default_action_params(arm);
  PolicyState<float, 3> s;
  s.T_WB = SE3<float>(Quaternion<float>(in[0], in[1], in[2], in[3]).normalized(),
                      Vector3<float>(in[4], in[5], in[6]));
  s.v_WB = Vector3<float>(in[7], in[8], in[9]);
  s.omega_B = Vector3<float>(in[10], in[11], in[12]);
  s.theta_rad = Vector3<float>(in[13], in[14], in[15]);
  s.theta_dot_rad_s = Vector3<float>(in[16], in[17], in[18]);
  const SE3<float> T_WG = goal_from_position_rpy(Vector3<float>(in[19], in[20], in[21]),
                                                 Vector3<float>(in[22], in[23], in[24]));
  const Observation<float, 3> ob = build_observation(arm, s, T_WG);
  for (int i = 0; i < ObservationLayout<3>::kSize; ++i) out[i] = ob.o(i);
  const Eigen::Matrix<float, ActionLayout<3>::kSize, 1> raw =
      Eigen::Map<const Eigen::Matrix<float, ActionLayout<3>::kSize, 1>>(in + 25);
  const DecodedAction<float, 3> a = decode_action(action_params, raw);
  for (int i = 0; i < ActionLayout<3>::kSize; ++i)
    out[ObservationLayout<3>::kSize + i] = a.physical(i);
  return (ob.valid ? 1 : 0) | (a.valid ? 2 : 0) | (a.clipped ? 4 : 0);
}

}  // namespace fw

// policy/mlp: a small static MLP policy (33-64-64-10, ELU) filled from the generated
// constexpr header (no file system), then normalise + forward + clamp + rescale.
#include "../data/policy/small_policy_f32.hpp"
#include "aeromanip/policy/mlp.hpp"

namespace fw {
namespace {
aeromanip::MlpPolicy<float, aeromanip::Activation::kElu, 33, 64, 64, 10> g_fw_policy;
}  // namespace

// Returns false when the exported goldens do not reproduce: the policy is then rejected and every
// step returns the centre of the action range flagged invalid.
extern "C" bool fw_policy_mlp_init() { return small_policy_f32::load(g_fw_policy); }

// obs[33] raw observation -> action[10]; returns 1 when valid, 0 when the last good action was
// held (non-finite observation).
extern "C" int fw_policy_mlp_step(const float* obs, float* action) {
  const Eigen::Map<const Eigen::Matrix<float, 33, 1>> o(obs);
  const auto out = g_fw_policy.update(o);
  for (int i = 0; i < 10; ++i) action[i] = out.action(i);
  return out.valid ? 1 : 0;
}
}  // namespace fw

// The same small policy with bfloat16 weights (half the flash), from its generated header.
#include "../data/policy/small_policy_bf16.hpp"

namespace fw {
namespace {
aeromanip::MlpPolicyBf16<aeromanip::Activation::kElu, 33, 64, 64, 10> g_fw_policy_bf16;
}  // namespace

extern "C" bool fw_policy_bf16_init() { return small_policy_bf16::load(g_fw_policy_bf16); }

extern "C" int fw_policy_bf16_step(const float* obs, float* action) {
  const Eigen::Map<const Eigen::Matrix<float, 33, 1>> o(obs);
  const auto out = g_fw_policy_bf16.update(o);
  for (int i = 0; i < 10; ++i) action[i] = out.action(i);
  return out.valid ? 1 : 0;
}
}  // namespace fw

// ---- control/: Mellinger -> delay-estimator inner loop -> quad-X allocation -> motors,
// plus the two baselines, all in float.
#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/control/pid.hpp"

namespace fw_control {
using namespace aeromanip;

// in: a_W_d(3), yaw_d, quaternion w,x,y,z (4), omega_B(3), theta(3), theta_dot(3), theta_d(3),
// omega_B_d(3), dt; out: four rotor thrusts [N], three joint torques [N m]. Returns status.
extern "C" int fw_control_step(const float* in, float* out) {
  static const PlatformParams<float, 3> plat = default_platform<float>();
  static DelayEstimatorController<float, 3> tde(default_delay_estimator_params(plat));
  static CascadedPidController<float, 3> pid(default_pid_params(plat));
  static IndiController<float, 3> indi(default_indi_params(plat));
  static QuadXAllocator<float> alloc(allocator_params_from_platform(plat));
  static FirstOrderMotors<float, 4> motors(motor_params_from_platform(plat));
  MellingerParams<float> mp;
  mp.mass_kg = plat.total_mass_kg();
  const auto d = mellinger_decompose(Vector3<float>(in[0], in[1], in[2]), in[3], mp);
  InnerLoopReference<float, 3> ref;
  ref.R_WB_d = d.R_WB_d;
  ref.omega_B_d = Vector3<float>(in[20], in[21], in[22]);
  ref.theta_d = Eigen::Vector3f(in[17], in[18], in[19]);
  InnerLoopMeasurement<float, 3> m;
  m.R_WB = Quaternion<float>(in[4], in[5], in[6], in[7]).normalized().toRotationMatrix();
  m.omega_B = Vector3<float>(in[8], in[9], in[10]);
  m.theta = Eigen::Vector3f(in[11], in[12], in[13]);
  m.theta_dot = Eigen::Vector3f(in[14], in[15], in[16]);
  const float dt = in[23];
  const auto c = tde.update(ref, m, dt);
  const auto c_pid = pid.update(ref, m, dt);
  const auto c_indi = indi.update(ref, m, dt);
  Eigen::Vector4f w;
  w << d.thrust_N, c.torque_B_Nm;
  const auto& r = alloc.allocate(w);
  const auto& t = motors.step(r.thrust_N, dt);
  for (int i = 0; i < 4; ++i) out[i] = t(i);
  for (int i = 0; i < 3; ++i)
    out[4 + i] = c.joint_torque_Nm(i) + 0.0f * (c_pid.torque_B_Nm(i) + c_indi.torque_B_Nm(i));
  return static_cast<int>(c.status) + (c.valid ? 0 : 16) + (r.saturated ? 32 : 0);
}
}  // namespace fw_control

// ---- pipeline/: the composed flight controller (observation -> small MLP actor -> decode ->
// Mellinger -> delay-estimator inner loop -> allocation), float, one step per 300 Hz tick.
#include "aeromanip/pipeline/flight_controller.hpp"

namespace fw_pipeline {
using namespace aeromanip;
using Actor = MlpPolicy<float, Activation::kElu, 33, 64, 64, 10>;
using Pipeline = FlightController<DelayEstimatorController<float, 3>, Actor>;
namespace {
Actor g_actor;
}  // namespace

// Builds the controller once (set-up: factories, validation) and arms it; returns false when the
// configuration or the actor's goldens are rejected.
extern "C" bool fw_pipeline_init();
// in: p_WB(3), q_WB w,x,y,z (4), v_WB(3), omega_B(3), theta(3), theta_dot(3), goal p(3), goal
// rpy(3); out: rotor thrusts (4), joint torques (3). Returns the status bits.
extern "C" unsigned fw_pipeline_step(const float* in, float* out);

Pipeline& pipeline() {
  static Pipeline p(Pipeline::default_params(default_platform<float>()), g_actor);
  return p;
}

extern "C" bool fw_pipeline_init() {
  if (!small_policy_f32::load(g_actor)) return false;
  if (pipeline().params().validate() != nullptr) return false;
  pipeline().arm();
  return true;
}

extern "C" unsigned fw_pipeline_step(const float* in, float* out) {
  FlightMeasurement<float, 3> m;
  m.p_WB = Vector3<float>(in[0], in[1], in[2]);
  m.q_WB = Quaternion<float>(in[3], in[4], in[5], in[6]);
  m.v_WB = Vector3<float>(in[7], in[8], in[9]);
  m.omega_B = Vector3<float>(in[10], in[11], in[12]);
  m.theta_rad = Eigen::Vector3f(in[13], in[14], in[15]);
  m.theta_dot_rad_s = Eigen::Vector3f(in[16], in[17], in[18]);
  const SE3<float> T_WG = goal_from_position_rpy(Vector3<float>(in[19], in[20], in[21]),
                                                 Vector3<float>(in[22], in[23], in[24]));
  const auto& o = pipeline().step(m, T_WG);
  for (int i = 0; i < 4; ++i) out[i] = o.rotor_thrust_N(i);
  for (int i = 0; i < 3; ++i) out[4 + i] = o.joint_torque_Nm(i);
  return o.status.bits;
}
}  // namespace fw_pipeline
