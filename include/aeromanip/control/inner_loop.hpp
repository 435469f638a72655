#pragma once
// The one interface shared by the three inner loops (delay-based estimator controller, cascaded
// PID, INDI): reference / measurement / command structs, the input check every controller runs
// first, and a compile-time check of the interface. Nothing else lives here: the shared tuning
// procedure and nominal inertias are in control/inner_loop_tuning.hpp, the Euler torque maps in
// control/euler_torque_map.hpp.
//
// Conventions: {W} z up, {B} FLU; R_WB maps body to world; omega_B body rates in {B}; joint
// angles theta in the arm's joint order.
//
// A controller C satisfies the interface when it has: C::Scalar, C::kJoints, C::Params with
// `bool valid() const` (and `const char* validate() const`, nullptr when valid, a message
// otherwise), a constructor C(const Params&), `void reset() noexcept`, and
// `InnerLoopCommand<Scalar, kJoints> update(const InnerLoopReference&, const
// InnerLoopMeasurement&, Scalar dt_s) noexcept`. static_assert(is_inner_loop_v<C>) checks it;
// the composed flight controller (pipeline/) takes the controller as a template parameter and
// static_asserts the same trait.

#include <Eigen/Core>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/so3.hpp"

namespace aeromanip {

/// What the outer loop asks of the inner loop (held between outer-loop steps).
template <typename Scalar, int N>
struct InnerLoopReference {
  Matrix3<Scalar> R_WB_d = Matrix3<Scalar>::Identity();  ///< desired attitude (Mellinger)
  Vector3<Scalar> omega_B_d = Vector3<Scalar>::Zero();   ///< desired body rates (feedforward)
  Eigen::Matrix<Scalar, N, 1> theta_d = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< joint angles
};

/// What the sensors give at this inner-loop step.
template <typename Scalar, int N>
struct InnerLoopMeasurement {
  /// Measured attitude: rotation body to world (v_W = R_WB v_B).
  Matrix3<Scalar> R_WB = Matrix3<Scalar>::Identity();
  /// Measured body rates [rad/s] in {B}.
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();
  /// Measured joint angles [rad], in the arm's joint order.
  Eigen::Matrix<Scalar, N, 1> theta = Eigen::Matrix<Scalar, N, 1>::Zero();
  /// Measured joint rates [rad/s].
  Eigen::Matrix<Scalar, N, 1> theta_dot = Eigen::Matrix<Scalar, N, 1>::Zero();
  /// Optional: the torque actually applied since the previous update (e.g. the allocator's
  /// achieved wrench, or a torque estimate from motor telemetry). When false, the controllers
  /// feed their own saturated command (through their actuator model, if any) to the estimator.
  bool applied_valid = false;
  /// Body torque [N m] in {B} applied since the previous update; read only when applied_valid.
  Vector3<Scalar> applied_torque_B_Nm = Vector3<Scalar>::Zero();
  /// Joint torques [N m] applied since the previous update; read only when applied_valid.
  Eigen::Matrix<Scalar, N, 1> applied_joint_torque_Nm = Eigen::Matrix<Scalar, N, 1>::Zero();
};

/// Why a command is what it is.
enum class InnerLoopStatus : std::uint8_t {
  /// Normal step: fresh inputs, estimate (if any) in use.
  kOk = 0,
  kStarting,  ///< no history yet (first step after reset or after a hold): no estimate used
  kBadInput,  ///< non-finite reference or measurement: last good command held
  kBadDt,     ///< dt_s not finite or <= 0: last good command held
  kTimeJump,  ///< dt_s above Params::max_dt_s: history dropped, restarting
};

/// Torques for the base and the arm, with status flags.
template <typename Scalar, int N>
struct InnerLoopCommand {
  /// Commanded body torque [N m] in {B}, within the controller's per-axis limit.
  Vector3<Scalar> torque_B_Nm = Vector3<Scalar>::Zero();
  /// Commanded joint torques [N m], within the controller's per-joint limit.
  Eigen::Matrix<Scalar, N, 1> joint_torque_Nm = Eigen::Matrix<Scalar, N, 1>::Zero();
  bool valid = true;        ///< false when this step's inputs were rejected (command held)
  bool saturated = false;   ///< some channel hit its torque limit
  bool degenerate = false;  ///< Euler map near gimbal lock (delay-estimator controller only)
  /// Why the command is what it is (kOk in normal operation).
  InnerLoopStatus status = InnerLoopStatus::kStarting;
};

/// The input check every inner loop runs before anything else: kBadDt for a non-finite or
/// non-positive dt, kBadInput for any non-finite reference or measurement field (including the
/// applied torque when applied_valid is set), kOk otherwise. A controller answers anything but
/// kOk by holding its last good command with valid = false.
template <typename Scalar, int N>
inline InnerLoopStatus check_inner_loop_inputs(const InnerLoopReference<Scalar, N>& ref,
                                               const InnerLoopMeasurement<Scalar, N>& meas,
                                               Scalar dt_s) noexcept {
  if (!is_finite(dt_s) || !(dt_s > Scalar(0))) return InnerLoopStatus::kBadDt;
  if (!ref.R_WB_d.allFinite() || !ref.omega_B_d.allFinite() || !ref.theta_d.allFinite() ||
      !meas.R_WB.allFinite() || !meas.omega_B.allFinite() || !meas.theta.allFinite() ||
      !meas.theta_dot.allFinite() ||
      (meas.applied_valid &&
       (!meas.applied_torque_B_Nm.allFinite() || !meas.applied_joint_torque_Nm.allFinite())))
    return InnerLoopStatus::kBadInput;
  return InnerLoopStatus::kOk;
}

namespace detail {
template <typename...>
using void_t = void;

template <typename C, typename = void>
struct inner_loop_check : std::false_type {};

template <typename C>
struct inner_loop_check<
    C, void_t<typename C::Scalar, typename C::Params, decltype(C::kJoints),
              decltype(std::declval<const typename C::Params&>().valid()),
              decltype(std::declval<C&>().reset()),
              decltype(std::declval<C&>().update(
                  std::declval<const InnerLoopReference<typename C::Scalar, C::kJoints>&>(),
                  std::declval<const InnerLoopMeasurement<typename C::Scalar, C::kJoints>&>(),
                  std::declval<typename C::Scalar>()))>> {
  using S = typename C::Scalar;
  static constexpr int N = C::kJoints;
  using Ret = decltype(std::declval<C&>().update(std::declval<const InnerLoopReference<S, N>&>(),
                                                 std::declval<const InnerLoopMeasurement<S, N>&>(),
                                                 std::declval<S>()));
  static constexpr bool value =
      std::is_same<typename std::decay<Ret>::type, InnerLoopCommand<S, N>>::value&& noexcept(
          std::declval<C&>().update(std::declval<const InnerLoopReference<S, N>&>(),
                                    std::declval<const InnerLoopMeasurement<S, N>&>(),
                                    std::declval<S>()))&& noexcept(std::declval<C&>().reset()) &&
      std::is_same<decltype(std::declval<const typename C::Params&>().valid()), bool>::value &&
      std::is_constructible<C, const typename C::Params&>::value;
};
}  // namespace detail

/// True when C implements the inner-loop interface described at the top of this header.
template <typename C>
struct is_inner_loop : std::integral_constant<bool, detail::inner_loop_check<C>::value> {};
/// Shorthand for is_inner_loop<C>::value.
template <typename C>
constexpr bool is_inner_loop_v = is_inner_loop<C>::value;

}  // namespace aeromanip
