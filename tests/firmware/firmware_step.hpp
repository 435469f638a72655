#pragma once
// The firmware step: one recorded measurement sample in, the actuator commands out, in float.
// This is the single entry point a flight-controller port calls at the inner-loop rate (300 Hz);
// it owns the whole float control path, the library's composed controller
// FlightController<DelayEstimatorController<float, 3>, policy> (pipeline/flight_controller.hpp),
// which runs by tick count, no clock:
//   every 3rd tick (100 Hz): observation (33) -> outer policy -> decode_action ->
//                            mellinger_decompose
//   every tick   (300 Hz): DelayEstimatorController -> QuadXAllocator
// Both the host replay and the Cortex-M7 image (QEMU mps2-an500) compile this same source, so
// their commands differ only by libm and floating-point contraction (docs/firmware.md).
//
// The actor (the small 33-64-64-10 fixture or the paper-size 33-512-256-128-10 network) is chosen
// at compile time: AEROMANIP_FW_PAPER_ACTOR selects the paper-size one (its weights come from the
// header that policy_tools export-header generates from tests/data/policy/paper_f32.amlp).
//
// Action source: the shipped fixture actors carry random weights (they verify the evaluator, they
// do not fly), so the controller's outer policy runs the actor on every policy tick, on the
// controller's own observation, and returns it (policy_action below), but hands the controller
// the action of a documented outer stimulus (firmware_step.cpp), so the port is exercised and
// compared in full. A trained actor is the controller's policy itself:
// FlightController<DelayEstimatorController<float, 3>, Actor>.
//
// Units and frames as in docs/conventions.md: {W} z up, quaternion (w, x, y, z), SI units.
// No heap, no exceptions, no I/O.
#include <cstdint>

namespace aeromanip_fw {

/// One measurement at the inner-loop rate (what the flight controller's estimator outputs), plus
/// the current end-effector goal. Plain floats so that it can be written to and read from a file
/// as 25 little-endian float32 values in this order.
struct FirmwareSample {
  float p_WB_m[3];           ///< base position in {W}
  float q_WB[4];             ///< base attitude (w, x, y, z)
  float v_WB_m_s[3];         ///< base velocity in {W}
  float omega_B_rad_s[3];    ///< gyro rates in {B}
  float theta_rad[3];        ///< joint angles
  float theta_dot_rad_s[3];  ///< joint rates
  float goal_p_WG_m[3];      ///< end-effector goal position in {W}
  float goal_rpy_rad[3];     ///< end-effector goal roll, pitch, yaw
};
constexpr int kSampleFloats = 25;
static_assert(sizeof(FirmwareSample) == sizeof(float) * kSampleFloats, "no padding");

/// What the step returns.
struct FirmwareCommands {
  float rotor_thrust_N[4];   ///< quad-X allocation output
  float joint_torque_Nm[3];  ///< inner-loop joint torques
  float policy_action[10];   ///< the actor's clamped action of the last policy tick
  float flown_action[10];    ///< the decoded physical action being tracked (a_d, omega_d, psi_d,
                             ///< theta_d; the controller's telemetry().action.physical)
  std::uint32_t status;      ///< bit field, see kStatus* below
};
constexpr int kCommandFloats = 27;
static_assert(sizeof(FirmwareCommands) == sizeof(float) * (kCommandFloats + 1), "no padding");

constexpr std::uint32_t kStatusPolicyTick = 1u << 0;   ///< this tick ran the 100 Hz part
constexpr std::uint32_t kStatusPolicyValid = 1u << 1;  ///< actor output valid (last policy tick)
constexpr std::uint32_t kStatusObservationValid = 1u
                                                  << 2;  ///< observation valid (last policy tick)
constexpr std::uint32_t kStatusInitFailed = 1u << 6;     ///< actor goldens did not reproduce
/// Bits kStatusFlightShift and up: this tick's FlightStatus (aeromanip::FlightFlag bits).
constexpr int kStatusFlightShift = 8;

/// Loads the actor and resets every controller; false when the actor's exported goldens do not
/// reproduce on this target (then do not fly). Call once before the first step, and again to
/// restart from the freshly initialised state.
bool firmware_init() noexcept;

/// One 300 Hz tick. Non-finite input never yields a non-finite command (the flight controller's
/// holds and failsafe, flagged in the status bits).
FirmwareCommands firmware_step(const FirmwareSample& sample) noexcept;

/// Name of the compiled-in actor ("small 33-64-64-10" or "paper 33-512-256-128-10").
const char* firmware_actor_name() noexcept;

/// The 100 Hz part alone (observation -> actor), for instruction counts per policy step:
/// returns the actor's output valid flag.
bool firmware_policy_only(const FirmwareSample& sample, float action_out[10]) noexcept;

}  // namespace aeromanip_fw
