#pragma once
// The composed flight controller: the paper's whole hierarchy (Fig. "Pipeline") in one type.
//
//   every policy tick (default 100 Hz):
//     measurement + goal -> forward kinematics -> observation o(t) (policy/observation.hpp)
//       -> outer policy (the static MLP, or any type with the same call) -> raw action in [-1, 1]
//       -> decode_action (policy/action.hpp) -> a_d, omega_d, psi_d, theta_d
//       -> mellinger_decompose (control/mellinger.hpp) -> R_WB_d, f_d          (held between ticks)
//   every inner tick (default 300 Hz):
//     measurement -> inner loop (template parameter: delay-based estimator, PID, INDI, or any
//       type satisfying is_inner_loop_v) -> body torques, joint torques
//     collective = Mellinger's u1 = f_d . z_B (the thrust vector projected on the CURRENT body
//       axis, clamped to the collective range; or |f_d| with project_thrust = false)
//     -> QuadXAllocator (control/allocation.hpp) -> four rotor thrusts
//
// Rates are gated by a tick counter (Crazyflie's RATE_DO_EXECUTE): step() is called once per
// inner-loop period, and every policy_divisor-th call (the first one included) is a policy tick.
// No clock is read; dt is the configured 1 / inner_rate_Hz.
//
// Entry points:
//   step(measurement, goal)              the deployed loop: the policy is evaluated on its ticks
//   step_with_action(measurement, raw)   the same code after the policy, with the raw action
//                                        supplied from outside (a trainer evaluating a batched
//                                        actor); `raw` is read on policy ticks only
//   policy_due()                         whether the next step is a policy tick
//   observe(measurement, goal)           the paper's observation for this goal (no state changed)
//   policy_observation(measurement, goal) the observation the policy is given on a policy tick:
//                                        observe() of the goal shifted by the goal trim
//                                        (pipeline/goal_trim.hpp), whose integrator it advances
//                                        by one policy period, in the heading frame when that is
//                                        enabled (pipeline/heading_frame.hpp: the policy's
//                                        actions are then turned back), with the base velocity
//                                        relative to the goal's when params.goal_motion says so,
//                                        turned upright under the goal's apparent gravity when
//                                        goal_motion.apparent_gravity is on (actions turned back);
//                                        with all of them off (the default) it is observe() -
//                                        call it once per policy tick
//   set_kinematic_arm(arm)               the arm model of the observation's kinematics (a
//                                        calibrated arm); the platform's nominal one by default
//   set_goal_motion(v_G, a_G)            the goal's velocity and acceleration, used when
//                                        params.goal_motion is enabled (pipeline/goal_motion.hpp:
//                                        the policy sees the flight from a frame moving with the
//                                        goal); held until changed
// step(m, g) is literally: if due, raw = policy(policy_observation(m, g));
// step_with_action(m, raw).
// Joint reference slew (Params::joint_slew_rate_rad_s > 0; off by default, the paper's
// controller): the inner loop tracks a reference that follows the policy's theta_d at a bounded
// rate (telemetry: action.theta_d_rad is the policy's, reference.theta_d the one tracked).
//
// Safety (docs/pipeline.md): nothing non-finite ever reaches an output.
//  - non-finite or rejected policy output: the last valid action is held (kPolicyRejected); before
//    the first valid action the hold is "hover here": zero acceleration and rates, the measured
//    yaw and joint angles;
//  - unusable measurement: the inner loop holds its last command (and restarts its history), the
//    collective is held (kBadMeasurement); after failsafe_ticks consecutive bad ticks the output
//    becomes the failsafe: equal rotor thrusts for the nominal hover collective, zero joint
//    torques (kFailsafe) - a defined output for the flight stack's own failsafe to take over from;
//  - disarmed: zero rotor thrust, zero motor command, zero joint torque; every integrator and
//    history is frozen; arm() restarts them cleanly (the first armed tick is a policy tick).
// Telemetry of the last tick (observation, raw and decoded action, thrust decomposition, inner
// reference and command, allocation) is readable through telemetry() without copying.
// Nothing in step() allocates, throws or reads a clock; float and double.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/control/inner_loop_tuning.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/pipeline/goal_motion.hpp"
#include "aeromanip/pipeline/goal_trim.hpp"
#include "aeromanip/pipeline/heading_frame.hpp"
#include "aeromanip/pipeline/measurement.hpp"
#include "aeromanip/pipeline/px4_setpoints.hpp"
#include "aeromanip/policy/action.hpp"
#include "aeromanip/policy/observation.hpp"

namespace aeromanip {

/// What happened in one step(); several flags may be set at once (a bit set).
enum class FlightFlag : std::uint32_t {
  kPolicyEvaluated = 1u << 0,      ///< this was a policy tick and its action was taken
  kPolicyRejected = 1u << 1,       ///< policy tick, but the action was non-finite: last one held
  kActionClipped = 1u << 2,        ///< the raw action left [-1, 1] and was clipped
  kBadMeasurement = 1u << 3,       ///< measurement unusable: inner command and collective held
  kBadGoal = 1u << 4,              ///< non-finite goal: the policy was not evaluated
  kInnerLoopStarting = 1u << 5,    ///< the inner loop has no estimator history yet
  kInnerLoopSaturated = 1u << 6,   ///< a body or joint torque hit its limit
  kAllocationSaturated = 1u << 7,  ///< the mixer had to give up part of the wrench
  kThrustLimited = 1u << 8,        ///< Mellinger's tilt, minimum or maximum thrust limit active
  kDegenerateAttitude = 1u << 9,   ///< Euler map near gimbal lock or yaw along the thrust axis
  kDisarmed = 1u << 10,            ///< outputs are zero
  kFailsafe = 1u << 11,            ///< too many bad measurements: the failsafe output
};

/// Bit set of FlightFlag.
struct FlightStatus {
  /// OR of the FlightFlag values set.
  std::uint32_t bits = 0;
  /// True when flag f is set.
  bool has(FlightFlag f) const noexcept { return (bits & static_cast<std::uint32_t>(f)) != 0u; }
  /// Sets flag f (the others are kept).
  void set(FlightFlag f) noexcept { bits |= static_cast<std::uint32_t>(f); }
};

namespace detail {
template <typename...>
using pipeline_void_t = void;

template <typename P, typename S, int N, typename = void>
struct outer_policy_check : std::false_type {};

template <typename P, typename S, int N>
struct outer_policy_check<
    P, S, N,
    pipeline_void_t<
        decltype(std::declval<P&>()
                     .update(
                         std::declval<const Eigen::Matrix<S, ObservationLayout<N>::kSize, 1>&>())
                     .action),
        decltype(std::declval<P&>()
                     .update(
                         std::declval<const Eigen::Matrix<S, ObservationLayout<N>::kSize, 1>&>())
                     .valid),
        decltype(std::declval<P&>().reset())>> {
  using Out = decltype(std::declval<P&>().update(
      std::declval<const Eigen::Matrix<S, ObservationLayout<N>::kSize, 1>&>()));
  using A = typename std::decay<decltype(std::declval<Out&>().action)>::type;
  static constexpr bool value = A::RowsAtCompileTime == ActionLayout<N>::kSize &&
                                A::ColsAtCompileTime == 1 &&
                                std::is_same<typename A::Scalar, S>::value;
};

template <typename Params, typename = void>
struct has_dt_nominal : std::false_type {};
template <typename Params>
struct has_dt_nominal<Params, pipeline_void_t<decltype(std::declval<const Params&>().dt_nominal_s)>>
    : std::true_type {};

template <typename Params, typename = void>
struct has_actuator_model : std::false_type {};
template <typename Params>
struct has_actuator_model<Params,
                          pipeline_void_t<decltype(std::declval<Params&>().base_actuator_tau_s),
                                          decltype(std::declval<Params&>().joint_actuator_tau_s)>>
    : std::true_type {};

template <typename Params, typename = void>
struct has_validate : std::false_type {};
template <typename Params>
struct has_validate<Params, pipeline_void_t<decltype(std::declval<const Params&>().validate())>>
    : std::true_type {};
}  // namespace detail

/// True when P can be the outer policy of a FlightController with scalar S and N joints:
/// `P::update(const Matrix<S, 27 + 2N, 1>&)` returns an object with `.action` (a column vector
/// of 7 + N normalised actions in [-1, 1]) and `.valid`, and `P::reset()` exists. MlpPolicy
/// (policy/mlp.hpp) with its default identity output scaling satisfies it.
template <typename P, typename S, int N>
constexpr bool is_outer_policy_v = detail::outer_policy_check<P, S, N>::value;

/// Placeholder policy for a FlightController that only receives actions from outside
/// (step_with_action): step() is not available with it.
template <typename Scalar, int N>
struct ExternalPolicy {
  /// What update() returns: never a valid action.
  struct Output {
    /// All NaN.
    Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1> action;
    /// Always false.
    bool valid;
  };
  /// Never called by a FlightController; returns an invalid, all-NaN action.
  Output update(const Eigen::Matrix<Scalar, ObservationLayout<N>::kSize, 1>&) noexcept {
    return {Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1>::Constant(
                std::numeric_limits<Scalar>::quiet_NaN()),
            false};
  }
  /// Nothing to reset.
  void reset() noexcept {}
};

/// Everything a FlightController is configured with (see the header comment); independent of
/// the outer policy type. Build it with FlightController<...>::default_params().
template <typename InnerLoop>
struct FlightControllerParams {
  /// Floating-point type, the inner loop's.
  using Scalar = typename InnerLoop::Scalar;
  /// Number of arm joints, the inner loop's.
  static constexpr int N = InnerLoop::kJoints;

  PlatformParams<Scalar, N> platform;  ///< arm kinematics, rotors (thrust curve, limits)
  ActionParams<Scalar, N> action;      ///< physical ranges of the decoded action
  /// Mass and collective-thrust limits of the thrust decomposition.
  MellingerParams<Scalar> mellinger;
  /// The inner loop's parameters; their dt_nominal_s (if any) must be 1 / inner_rate_Hz.
  typename InnerLoop::Params inner;
  /// Rotor geometry and thrust range of the mixer.
  QuadXAllocatorParams<Scalar> allocation;
  Scalar inner_rate_Hz = Scalar(300);   ///< step() is called at this rate
  Scalar policy_rate_Hz = Scalar(100);  ///< must divide inner_rate_Hz (1, 2, 3, ... ticks)
  bool project_thrust = true;           ///< collective = f_d . z_B (Mellinger's u1)
  int failsafe_ticks = 30;              ///< consecutive bad-measurement ticks before failsafe
  /// Tell the inner loop the torque the rotors actually produced over the last period (the
  /// mixer's achieved torque through the rotor lag, InnerLoopMeasurement::applied_*) instead of
  /// letting it assume its own saturated command: differs when the mixer gives up yaw or
  /// roll/pitch (docs/pipeline.md).
  bool feed_back_achieved_torque = true;
  /// Integral action around the policy (pipeline/goal_trim.hpp): disabled by default, the
  /// paper's controller. When enabled, the policy is given the goal shifted by the integrated
  /// error of its own observation.
  GoalTrimParams<Scalar> goal_trim;
  /// The policy's view turned about the vertical to a fixed goal heading
  /// (pipeline/heading_frame.hpp): disabled by default, the paper's world frame.
  HeadingFrameParams<Scalar> heading_frame;
  /// Rate limit of the joint reference [rad/s]; 0 (the default) is off: the paper's controller,
  /// where the inner loop tracks the policy's theta_d as given. When positive, the inner loop
  /// tracks a reference that moves toward theta_d by at most joint_slew_rate_rad_s / inner_rate_Hz
  /// per tick, starting from the measured joint angles at the first tick after arm(), like a
  /// servo's profile velocity: a policy then cannot use the joint-angle command as a torque
  /// switch (commanding the ends of the range in turn, the joints at their torque limits).
  Scalar joint_slew_rate_rad_s = Scalar(0);
  /// The goal's motion (set_goal_motion) seen from a frame that moves with the goal
  /// (pipeline/goal_motion.hpp): disabled by default, the paper's controller, which observes the
  /// base velocity in {W} and commands the policy's acceleration as it is.
  GoalMotionParams<Scalar> goal_motion;

  /// Inner ticks per policy tick (inner_rate_Hz / policy_rate_Hz rounded).
  int policy_divisor() const noexcept {
    using std::floor;
    return static_cast<int>(floor(inner_rate_Hz / policy_rate_Hz + Scalar(0.5)));
  }
  /// Inner-loop period 1 / inner_rate_Hz [s], the dt every step() uses.
  Scalar dt_s() const noexcept { return Scalar(1) / inner_rate_Hz; }

  /// nullptr when the whole configuration is consistent, otherwise what is wrong.
  const char* validate() const {
    using std::abs;
    if (!platform.valid()) return "flight controller: platform parameters invalid";
    if (!action.valid()) return "flight controller: action ranges invalid";
    if (!action.valid_for(platform.arm))
      return "flight controller: action joint ranges exceed the arm's joint limits";
    if (const char* m = mellinger.validate()) return m;
    if (const char* m = validate_inner()) return m;
    if (const char* m = allocation.validate()) return m;
    if (const char* m = goal_trim.validate()) return m;
    if (const char* m = heading_frame.validate()) return m;
    if (const char* m = goal_motion.validate()) return m;
    if (!is_finite(joint_slew_rate_rad_s) || joint_slew_rate_rad_s < Scalar(0))
      return "flight controller: joint_slew_rate_rad_s must be finite and >= 0 (0: off)";
    if (!is_finite(inner_rate_Hz) || !(inner_rate_Hz > Scalar(0)))
      return "flight controller: inner_rate_Hz must be positive";
    if (!is_finite(policy_rate_Hz) || !(policy_rate_Hz > Scalar(0)) ||
        policy_rate_Hz > inner_rate_Hz)
      return "flight controller: policy_rate_Hz must be in (0, inner_rate_Hz]";
    const Scalar ratio = inner_rate_Hz / policy_rate_Hz;
    if (abs(ratio - Scalar(policy_divisor())) > Scalar(1e-4) * ratio)
      return "flight controller: inner_rate_Hz must be an integer multiple of policy_rate_Hz";
    if (failsafe_ticks < 1) return "flight controller: failsafe_ticks must be >= 1";
    if constexpr (detail::has_dt_nominal<typename InnerLoop::Params>::value) {
      // The inner loop's filters are designed for dt_nominal_s: it must be the period the
      // loop actually runs at.
      if (abs(inner.dt_nominal_s * inner_rate_Hz - Scalar(1)) > Scalar(1e-4))
        return "flight controller: inner.dt_nominal_s differs from 1 / inner_rate_Hz";
    }
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }

 private:
  const char* validate_inner() const {
    if constexpr (detail::has_validate<typename InnerLoop::Params>::value) {
      return inner.validate();
    } else {
      return inner.valid() ? nullptr : "flight controller: inner-loop parameters invalid";
    }
  }
};

/// Turn the delay-based estimator of `p` into the paper's law as written: H-hat from the raw
/// command tau(t - L) (no first-order actuator model on the base or the joints, no achieved
/// torque of the mixer fed back). Returns false, changing nothing, when p's inner loop has no
/// actuator model (PID, INDI). docs/inner_loop.md measures both forms.
template <typename InnerLoop>
bool set_paper_literal_estimator(FlightControllerParams<InnerLoop>& p) noexcept {
  if constexpr (detail::has_actuator_model<typename InnerLoop::Params>::value) {
    using S = typename InnerLoop::Scalar;
    p.feed_back_achieved_torque = false;
    p.inner.base_actuator_tau_s = S(0);
    p.inner.joint_actuator_tau_s = S(0);
    return true;
  } else {
    (void)p;
    return false;
  }
}

/// The composed flight controller of this header's comment: observation, outer policy, action
/// decoding and Mellinger on policy ticks; the InnerLoop (delay-based estimator, PID, INDI or
/// any is_inner_loop_v type) and the quad-X mixer on every tick. OuterPolicy satisfies
/// is_outer_policy_v (ExternalPolicy when actions come from outside). Call step() or
/// step_with_action() once per inner-loop period. No heap, no exceptions, no clock.
template <typename InnerLoop, typename OuterPolicy>
class FlightController {
  static_assert(is_inner_loop_v<InnerLoop>,
                "InnerLoop must satisfy the inner-loop interface (control/inner_loop.hpp)");

 public:
  /// Floating-point type, the inner loop's.
  using Scalar = typename InnerLoop::Scalar;
  /// Number of arm joints.
  static constexpr int kJoints = InnerLoop::kJoints;
  /// Number of arm joints (short name).
  static constexpr int N = kJoints;
  static_assert(is_outer_policy_v<OuterPolicy, Scalar, N>,
                "OuterPolicy must map the observation to a normalised action (see "
                "is_outer_policy_v)");
  /// What the flight stack gives every tick.
  using Measurement = FlightMeasurement<Scalar, N>;
  /// A normalised policy action, 7 + N numbers in [-1, 1] (clipped when outside).
  using RawAction = Eigen::Matrix<Scalar, ActionLayout<N>::kSize, 1>;
  /// A packed observation, 27 + 2N numbers.
  using ObservationVector = Eigen::Matrix<Scalar, ObservationLayout<N>::kSize, 1>;
  /// One value per rotor (PX4 order).
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  /// One value per arm joint.
  using JointVector = Eigen::Matrix<Scalar, N, 1>;

  /// The configuration.
  using Params = FlightControllerParams<InnerLoop>;

  /// Parameters from the platform: the shared inner-loop tuning at the given inner rate
  /// (InnerLoop::default_params), the default action ranges, Mellinger and allocation from the
  /// platform. Policy 100 Hz over inner 300 Hz by default; (100, 100) is the paper's hardware.
  static Params default_params(const PlatformParams<Scalar, N>& platform,
                               Scalar policy_rate_Hz = Scalar(100),
                               Scalar inner_rate_Hz = Scalar(300),
                               InnerLoopTuning<Scalar> tuning = InnerLoopTuning<Scalar>()) {
    Params p;
    p.platform = platform;
    p.action = default_action_params(platform.arm);
    p.mellinger = mellinger_params_from_platform(platform);
    tuning.dt_s = Scalar(1) / inner_rate_Hz;
    p.inner = InnerLoop::default_params(platform, tuning);
    p.allocation = allocator_params_from_platform(platform);
    p.inner_rate_Hz = inner_rate_Hz;
    p.policy_rate_Hz = policy_rate_Hz;
    return p;
  }

  /// Everything one tick produced, for logging (readable without copying).
  struct Telemetry {
    std::uint64_t tick = 0;              ///< steps since arming
    Observation<Scalar, N> observation;  ///< of the last policy tick
    /// The goal of the last policy_observation(), in {W}: the trimmed one the policy was given.
    SE3<Scalar> policy_goal;
    /// What was added to the policy's acceleration before Mellinger on the last policy tick (k
    /// a_G of params.goal_motion; zero when that is disabled) [m/s^2].
    Vector3<Scalar> acceleration_feedforward_W = Vector3<Scalar>::Zero();
    RawAction raw_action = RawAction::Zero();  ///< last raw action received
    DecodedAction<Scalar, N> action;           ///< the action being tracked
    ThrustDecomposition<Scalar> thrust;        ///< Mellinger, of the last policy tick
    InnerLoopReference<Scalar, N> reference;   ///< what the inner loop tracked
    InnerLoopCommand<Scalar, N> inner;         ///< what it commanded
    Scalar collective_N = Scalar(0);           ///< collective sent to the mixer
    AllocationResult<Scalar> allocation;       ///< what the mixer made of it
    /// Unusable measurements in a row up to this tick (the failsafe acts above failsafe_ticks).
    int consecutive_bad_measurements = 0;
  };

  /// The commands of one tick, ready for actuators.
  struct Output {
    Vector4 rotor_thrust_N = Vector4::Zero();  ///< PX4 rotor order (kinematics/platform.hpp)
    Vector4 motor_command = Vector4::Zero();   ///< rotor speed / max speed in [0, 1]
    /// Joint torques [N m] (zero when disarmed or in failsafe).
    JointVector joint_torque_Nm = JointVector::Zero();
    Scalar collective_thrust_N = Scalar(0);                 ///< achieved by the rotor thrusts
    Vector3<Scalar> torque_B_Nm = Vector3<Scalar>::Zero();  ///< achieved, {B} FLU
    Px4Setpoints<Scalar> px4;                               ///< normalised, FRD
    /// Flags of what happened in this tick.
    FlightStatus status;
  };

  /// The policy is referenced, not copied (a paper-size actor is ~0.75 MB); it must outlive
  /// the controller. params.validate() must be nullptr (asserted): check it at init time.
  FlightController(const Params& params, OuterPolicy& policy)
      : p_(params),
        inner_(params.inner),
        alloc_(params.allocation),
        policy_(&policy),
        px4_(alloc_.effectiveness(), params.allocation.thrust_max_N),
        trim_(params.goal_trim) {
    init();
  }

  /// For actions supplied from outside only (step_with_action()); step() needs a policy.
  explicit FlightController(const Params& params)
      : p_(params),
        inner_(params.inner),
        alloc_(params.allocation),
        policy_(nullptr),
        px4_(alloc_.effectiveness(), params.allocation.thrust_max_N),
        trim_(params.goal_trim) {
    init();
  }

  /// Start flying: every history and integrator starts fresh, the next step is a policy tick.
  void arm() noexcept {
    restart();
    armed_ = true;
  }
  /// Stop: zero outputs from the next step on, everything frozen (and reset on arm()).
  void disarm() noexcept {
    armed_ = false;
    restart();
  }
  /// True between arm() and disarm().
  bool armed() const noexcept { return armed_; }

  /// True when the next step() / step_with_action() is a policy tick.
  bool policy_due() const noexcept { return armed_ && phase_ == 0; }

  /// The observation the policy sees for this measurement and goal (invalid when either is
  /// unusable).
  Observation<Scalar, N> observe(const Measurement& m, const SE3<Scalar>& T_WG) const noexcept {
    if (!m.usable()) return Observation<Scalar, N>{};
    return build_observation(kin_arm_, m.policy_state(), T_WG);
  }

  /// The observation the policy is given on a policy tick (see the header comment): observe()
  /// of the goal shifted by the goal trim (after one period of its integrator), in the heading
  /// frame when that is enabled, with the base velocity relative to the goal's
  /// (set_goal_motion) when params().goal_motion.relative_velocity; with all three disabled,
  /// exactly observe(). Call once per policy tick (step() does): with the heading frame on, the
  /// next policy tick's action is turned back by the turn of this call.
  Observation<Scalar, N> policy_observation(const Measurement& m,
                                            const SE3<Scalar>& T_WG) noexcept {
    tel_.policy_goal = T_WG;
    if (!p_.goal_trim.enabled && !p_.heading_frame.enabled && !p_.goal_motion.relative_velocity &&
        !p_.goal_motion.apparent_gravity)
      return observe(m, T_WG);
    if (!m.usable() || !T_WG.is_finite()) return Observation<Scalar, N>{};
    PolicyState<Scalar, N> s = m.policy_state();
    if (!s.is_finite()) return Observation<Scalar, N>{};
    if (p_.goal_motion.relative_velocity) s.v_WB -= motion_.v_WG;
    const ArmFrames<Scalar, N> f = forward_kinematics(kin_arm_, s.T_WB, s.theta_rad);
    if (!f.valid) return Observation<Scalar, N>{};
    SE3<Scalar> goal = trim_.update(f.T_WE, T_WG, dt_policy_);  // T_WG when disabled
    tel_.policy_goal = goal;
    SE3<Scalar> T_WE = f.T_WE;
    if (p_.goal_motion.apparent_gravity) {  // turned upright first, then to the heading
      tilt_ =
          GravityTilt<Scalar>::from_acceleration(p_.goal_motion.acceleration_gain * motion_.a_WG);
      s.T_WB = tilt_.apply(s.T_WB);
      s.v_WB = tilt_.apply(s.v_WB);
      T_WE = tilt_.apply(T_WE);
      goal = tilt_.apply(goal);
    }
    if (!p_.heading_frame.enabled) return build_observation(s, T_WE, goal);
    bool ok = false;
    const HeadingTurn<Scalar> t =
        HeadingTurn<Scalar>::to_heading(goal.rotation(), p_.heading_frame.goal_heading_rad, &ok);
    if (ok) turn_ = t;  // a goal without a heading (x axis vertical) keeps the last turn
    s.T_WB = turn_.apply(s.T_WB);
    s.v_WB = turn_.apply(s.v_WB);
    return build_observation(s, turn_.apply(T_WE), turn_.apply(goal));
  }

  /// Replace the arm model of the observation's forward kinematics (a calibrated arm: e.g. the
  /// measured link lengths of this airframe); params().platform.arm by default. The inner loop
  /// keeps its own parameters. Kept across arm() / disarm(). Returns false (and changes
  /// nothing) for an invalid model or one whose joint limits the action ranges exceed.
  bool set_kinematic_arm(const ArmModel<Scalar, N>& arm) noexcept {
    if (!arm.valid() || !p_.action.valid_for(arm)) return false;
    kin_arm_ = arm;
    return true;
  }
  /// The arm model of the observation's forward kinematics.
  const ArmModel<Scalar, N>& kinematic_arm() const noexcept { return kin_arm_; }
  /// The goal's velocity and acceleration in {W}, used when params().goal_motion is enabled
  /// (ignored otherwise): the next policy ticks observe the base velocity relative to v_WG and
  /// add acceleration_gain x a_WG to the policy's acceleration. Held until changed, across arm()
  /// and disarm(). Non-finite input sets both to zero (a goal at rest: the paper's observation)
  /// and returns false.
  bool set_goal_motion(const Vector3<Scalar>& v_WG, const Vector3<Scalar>& a_WG) noexcept {
    motion_.v_WG = v_WG;
    motion_.a_WG = a_WG;
    if (motion_.is_finite()) return true;
    motion_ = GoalMotion<Scalar>{};
    return false;
  }
  /// The goal motion in use (zero unless set_goal_motion() was given one).
  const GoalMotion<Scalar>& goal_motion() const noexcept { return motion_; }
  /// The goal trim (its offsets; zero unless params().goal_trim.enabled).
  const GoalTrim<Scalar>& goal_trim() const noexcept { return trim_; }
  /// Zero the goal trim (arm() does too). The trim is held, not forgotten, while the error is
  /// outside its active region, so a flight stack that jumps to a new, unrelated goal calls this
  /// with the jump; a goal that moves continuously keeps it.
  void reset_goal_trim() noexcept { trim_.reset(); }
  /// The turn of the heading frame in use (identity unless params().heading_frame.enabled).
  const HeadingTurn<Scalar>& heading_turn() const noexcept { return turn_; }

  /// The deployed loop: call once per inner-loop period.
  const Output& step(const Measurement& m, const SE3<Scalar>& T_WG) noexcept {
    static_assert(!std::is_same<OuterPolicy, ExternalPolicy<Scalar, N>>::value,
                  "step() needs a policy: use step_with_action() or pass a policy");
    bool bad_goal = false;
    RawAction raw = RawAction::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    if (policy_due()) {
      tel_.observation = policy_observation(m, T_WG);
      bad_goal = !T_WG.is_finite();
      if (tel_.observation.valid) {
        const auto out = policy_->update(tel_.observation.o);
        if (out.valid) raw = out.action;
      }
    }
    step_with_action(m, raw);
    if (bad_goal) out_.status.set(FlightFlag::kBadGoal);
    return out_;
  }

  /// The same loop after the policy: `raw` (normalised action, 7 + N numbers) is taken on
  /// policy ticks and ignored on the others.
  const Output& step_with_action(const Measurement& m, const RawAction& raw) noexcept {
    Output& o = out_;
    o.status = FlightStatus{};
    if (!armed_) return disarmed_output();
    InnerLoopMeasurement<Scalar, N> im;
    const bool usable = m.to_inner_loop(&im);
    const bool policy_tick = phase_ == 0;
    if (usable) {
      bad_ticks_ = 0;
    } else {
      im.R_WB.setConstant(std::numeric_limits<Scalar>::quiet_NaN());  // the inner loop holds
      ++bad_ticks_;
      o.status.set(FlightFlag::kBadMeasurement);
    }
    tel_.consecutive_bad_measurements = bad_ticks_;

    if (policy_tick) {
      tel_.raw_action = raw;
      if (usable && raw.allFinite()) {
        tel_.action = decode_action(p_.action, raw);
        if (p_.heading_frame.enabled) turn_back(tel_.action);
        if (p_.goal_motion.apparent_gravity) tilt_back(tel_.action);
        have_action_ = true;
        o.status.set(FlightFlag::kPolicyEvaluated);
        if (tel_.action.clipped) o.status.set(FlightFlag::kActionClipped);
      } else {
        o.status.set(FlightFlag::kPolicyRejected);
        if (!have_action_ && usable) {
          hover_action(m);
          have_action_ = true;
        }
      }
      if (have_action_) {
        Vector3<Scalar> a_cmd = tel_.action.a_d_W_m_s2;
        if (p_.goal_motion.acceleration_gain > Scalar(0)) {  // gated: off is the paper's, exactly
          tel_.acceleration_feedforward_W = p_.goal_motion.acceleration_gain * motion_.a_WG;
          a_cmd += tel_.acceleration_feedforward_W;
        }
        tel_.thrust = mellinger_decompose(a_cmd, tel_.action.psi_d_rad, p_.mellinger);
        tel_.reference.R_WB_d = tel_.thrust.R_WB_d;
        tel_.reference.omega_B_d = tel_.action.omega_d_B_rad_s;
        tel_.reference.theta_d = tel_.action.theta_d_rad;
        have_reference_ = true;
      }
    }

    if (bad_ticks_ > p_.failsafe_ticks || !have_reference_) {
      // Failsafe (or no usable data since arming): level hover collective, no torques.
      o.status.set(FlightFlag::kFailsafe);
      const Scalar hover = clamp_finite(p_.mellinger.mass_kg * kGravity<Scalar>,
                                        p_.mellinger.thrust_min_N, p_.mellinger.thrust_max_N);
      tel_.collective_N = hover;
      Vector4 w;
      w << hover, Vector3<Scalar>::Zero();
      tel_.allocation = alloc_.allocate(w);
      finish(JointVector::Zero());
      advance_phase();
      return o;
    }

    if (p_.joint_slew_rate_rad_s > Scalar(0)) slew_joint_reference(usable, im);
    if (p_.feed_back_achieved_torque && usable && have_applied_) {
      im.applied_valid = true;
      im.applied_torque_B_Nm = applied_.mean();
      im.applied_joint_torque_Nm = applied_joint_;
    }
    tel_.inner = inner_.update(tel_.reference, im, dt_);
    if (usable) {
      const Scalar T =
          p_.project_thrust ? tel_.thrust.thrust_projected_N(im.R_WB) : tel_.thrust.thrust_N;
      tel_.collective_N = clamp_finite(T, p_.mellinger.thrust_min_N, p_.mellinger.thrust_max_N);
    }  // else: the last collective is held, like the inner command
    Vector4 w;
    w << tel_.collective_N, tel_.inner.torque_B_Nm;
    tel_.allocation = alloc_.allocate(w);
    applied_.step(Vector3<Scalar>(tel_.allocation.wrench_achieved.template tail<3>()), dt_);
    applied_joint_ = tel_.inner.joint_torque_Nm;
    have_applied_ = true;

    if (tel_.inner.status == InnerLoopStatus::kStarting)
      o.status.set(FlightFlag::kInnerLoopStarting);
    if (tel_.inner.saturated) o.status.set(FlightFlag::kInnerLoopSaturated);
    if (tel_.allocation.saturated) o.status.set(FlightFlag::kAllocationSaturated);
    if (tel_.thrust.tilt_limited || tel_.thrust.min_thrust || tel_.thrust.saturated)
      o.status.set(FlightFlag::kThrustLimited);
    if (tel_.inner.degenerate || tel_.thrust.yaw_degenerate)
      o.status.set(FlightFlag::kDegenerateAttitude);
    finish(tel_.inner.joint_torque_Nm);
    advance_phase();
    return o;
  }

  /// The configuration given at construction.
  const Params& params() const noexcept { return p_; }
  /// The intermediate values of the last tick.
  const Telemetry& telemetry() const noexcept { return tel_; }
  /// The output of the last tick (what step() or step_with_action() returned).
  const Output& output() const noexcept { return out_; }
  /// The inner loop, for its own getters (e.g. an estimator's lumped estimate).
  const InnerLoop& inner_loop() const noexcept { return inner_; }
  /// The map from the achieved wrench to the normalised PX4 setpoints in Output::px4.
  const Px4SetpointScaling<Scalar>& px4_scaling() const noexcept { return px4_; }

 private:
  void init() noexcept {
    AEROMANIP_ASSERT(p_.validate() == nullptr);
    AEROMANIP_ASSERT(alloc_.valid());
    divisor_ = p_.policy_divisor() < 1 ? 1 : p_.policy_divisor();
    dt_ = p_.dt_s();
    dt_policy_ = dt_ * Scalar(divisor_);
    kin_arm_ = p_.platform.arm;
    armed_ = false;
    restart();
  }

  // The inner tick's place in the policy period: 0 on policy ticks (a counter that wraps, not a
  // modulo of a tick count: no 64-bit division on a 32-bit target).
  void advance_phase() noexcept {
    if (++phase_ >= divisor_) phase_ = 0;
  }

  // The rate-limited joint reference (joint_slew_rate_rad_s > 0): the reference the inner loop
  // tracks moves toward the held action's theta_d (the target) by at most the rate times dt,
  // from the measured angles after arm().
  void slew_joint_reference(bool usable, const InnerLoopMeasurement<Scalar, N>& im) noexcept {
    const JointVector& target = tel_.action.theta_d_rad;
    if (!slew_started_) {
      slew_reference_ = usable ? im.theta : target;
      slew_started_ = true;
    }
    const Scalar step = p_.joint_slew_rate_rad_s * dt_;
    for (int j = 0; j < N; ++j)
      slew_reference_(j) += std::min(step, std::max(-step, target(j) - slew_reference_(j)));
    tel_.reference.theta_d = slew_reference_;
  }

  void restart() noexcept {
    slew_started_ = false;
    inner_.reset();
    alloc_.reset();
    if (policy_ != nullptr) policy_->reset();
    phase_ = 0;
    bad_ticks_ = 0;
    have_action_ = false;
    have_reference_ = false;
    have_applied_ = false;
    applied_.set_time_constants(Vector3<Scalar>::Constant(p_.platform.rotor.tau_up_s));
    applied_.reset();
    applied_joint_.setZero();
    trim_.reset();
    turn_ = HeadingTurn<Scalar>();
    tilt_ = GravityTilt<Scalar>();
    tel_ = Telemetry{};
    out_ = Output{};
  }

  /// The action of the heading frame back in {W}: a_d = Rz(d)^T a_d', psi_d = psi_d' - d.
  void turn_back(DecodedAction<Scalar, N>& a) const noexcept {
    using L = ActionLayout<N>;
    a.a_d_W_m_s2 = turn_.inverse(a.a_d_W_m_s2);
    a.psi_d_rad = wrap_angle(a.psi_d_rad - turn_.angle_rad);
    a.physical.template segment<3>(L::kAccel) = a.a_d_W_m_s2;
    a.physical(L::kYaw) = a.psi_d_rad;
  }

  /// The action of the apparent-gravity frame back in {W} (pipeline/goal_motion.hpp):
  /// a_d = R_t^T a_d', psi_d = the heading of R_t^T (cos psi_d', sin psi_d', 0).
  void tilt_back(DecodedAction<Scalar, N>& a) const noexcept {
    using L = ActionLayout<N>;
    using std::atan2;
    using std::cos;
    using std::sin;
    a.a_d_W_m_s2 = tilt_.inverse(a.a_d_W_m_s2);
    const Vector3<Scalar> h =
        tilt_.inverse(Vector3<Scalar>(cos(a.psi_d_rad), sin(a.psi_d_rad), Scalar(0)));
    a.psi_d_rad = atan2(h.y(), h.x());
    a.physical.template segment<3>(L::kAccel) = a.a_d_W_m_s2;
    a.physical(L::kYaw) = a.psi_d_rad;
  }

  /// "Hover here": zero acceleration and rates, measured yaw and joints (inside the ranges).
  void hover_action(const Measurement& m) noexcept {
    using L = ActionLayout<N>;
    RawAction phys;
    phys.template segment<3>(L::kAccel).setZero();
    phys.template segment<3>(L::kBodyRate).setZero();
    const Vector3<Scalar> rpy =
        euler_zyx_from_rotation(normalize_quaternion(m.q_WB).q.toRotationMatrix());
    phys(L::kYaw) = rpy(2);
    phys.template segment<N>(L::kJoints) = m.theta_rad;
    tel_.action = decode_action(p_.action, encode_action(p_.action, phys));
  }

  const Output& disarmed_output() noexcept {
    out_.rotor_thrust_N.setZero();
    out_.motor_command.setZero();
    out_.joint_torque_Nm.setZero();
    out_.collective_thrust_N = Scalar(0);
    out_.torque_B_Nm.setZero();
    out_.px4 = Px4Setpoints<Scalar>{};
    out_.status.set(FlightFlag::kDisarmed);
    return out_;
  }

  void finish(const JointVector& joint_torque_Nm) noexcept {
    using std::sqrt;
    Output& o = out_;
    o.rotor_thrust_N = tel_.allocation.thrust_N;
    const Scalar tmax = p_.allocation.thrust_max_N;
    for (int i = 0; i < 4; ++i)
      o.motor_command(i) = sqrt(clamp_finite(o.rotor_thrust_N(i) / tmax, Scalar(0), Scalar(1)));
    o.joint_torque_Nm = joint_torque_Nm;
    o.collective_thrust_N = tel_.allocation.wrench_achieved(0);
    o.torque_B_Nm = tel_.allocation.wrench_achieved.template tail<3>();
    o.px4 = px4_.from_wrench(tel_.allocation.wrench_achieved);
  }

  Params p_;
  InnerLoop inner_;
  QuadXAllocator<Scalar> alloc_;
  OuterPolicy* policy_;
  Px4SetpointScaling<Scalar> px4_;
  GoalTrim<Scalar> trim_;
  HeadingTurn<Scalar> turn_;     ///< of the last policy_observation() (heading frame)
  GravityTilt<Scalar> tilt_;     ///< of the last policy_observation() (apparent gravity)
  GoalMotion<Scalar> motion_;    ///< set_goal_motion()
  ArmModel<Scalar, N> kin_arm_;  ///< the observation's kinematic model (set_kinematic_arm)
  int divisor_ = 3;              ///< inner ticks per policy tick
  Scalar dt_ = Scalar(1) / Scalar(300);
  Scalar dt_policy_ = Scalar(1) / Scalar(100);        ///< policy period: divisor_ x dt_
  JointVector slew_reference_ = JointVector::Zero();  ///< what the inner loop tracks (slew on)
  bool slew_started_ = false;
  bool armed_ = false;
  int phase_ = 0;  ///< inner ticks since the last policy tick, in [0, divisor_)
  int bad_ticks_ = 0;
  bool have_action_ = false;
  bool have_reference_ = false;
  bool have_applied_ = false;
  FirstOrderLagModel<Scalar, 3> applied_;  ///< achieved body torque through the rotor lag
  JointVector applied_joint_ = JointVector::Zero();
  Telemetry tel_;
  Output out_;
};

}  // namespace aeromanip
