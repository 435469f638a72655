#pragma once
// The one interface shared by the three inner loops (delay-based estimator controller, cascaded
// PID, INDI) and the pieces they share: reference / measurement / command structs, a
// compile-time check of the interface, the bandwidth-based tuning procedure that all three use
// (docs/inner_loop.md), the nominal diagonal inertias of the default platform, and the map
// between generalised torques in Euler coordinates and body torques.
//
// Conventions: {W} z up, {B} FLU; R_WB maps body to world; omega_B body rates in {B}; ZYX Euler
// angles rpy = (roll, pitch, yaw) with omega_B = E(rpy) rpy_dot (geometry/euler.hpp).
// The paper's generalised coordinates are eta = [roll, pitch, yaw, theta_1..theta_N]
// (Section "Inner-Loop Controller", eq. dyn_true). Virtual work: tau_B . omega_B =
// tau_B . E rpy_dot = (E^T tau_B) . rpy_dot, so the generalised torque is tau_eta = E^T tau_B
// and tau_B = E^-T tau_eta. det E = cos(pitch): the map is singular at pitch = +-pi/2, where we
// evaluate E at the pitch clamped to |cos(pitch)| >= kEulerTorqueMinCosPitch and flag
// `degenerate` (outside the flight envelope: Mellinger's tilt limit keeps references far from it).
//
// A controller C satisfies the interface when it has: C::Scalar, C::kJoints, C::Params with
// `bool valid() const`, a constructor C(const Params&), `void reset() noexcept`, and
// `InnerLoopCommand<Scalar, kJoints> update(const InnerLoopReference&, const
// InnerLoopMeasurement&, Scalar dt_s) noexcept`. static_assert(is_inner_loop_v<C>) checks it;
// a pipeline takes the controller as a template parameter and static_asserts the same trait.

#include <Eigen/Core>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"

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
  Matrix3<Scalar> R_WB = Matrix3<Scalar>::Identity();
  Vector3<Scalar> omega_B = Vector3<Scalar>::Zero();
  Eigen::Matrix<Scalar, N, 1> theta = Eigen::Matrix<Scalar, N, 1>::Zero();
  Eigen::Matrix<Scalar, N, 1> theta_dot = Eigen::Matrix<Scalar, N, 1>::Zero();
  /// Optional: the torque actually applied since the previous update (e.g. the allocator's
  /// achieved wrench, or a torque estimate from motor telemetry). When false, the controllers
  /// feed their own saturated command (through their actuator model, if any) to the estimator.
  bool applied_valid = false;
  Vector3<Scalar> applied_torque_B_Nm = Vector3<Scalar>::Zero();
  Eigen::Matrix<Scalar, N, 1> applied_joint_torque_Nm = Eigen::Matrix<Scalar, N, 1>::Zero();
};

/// Why a command is what it is.
enum class InnerLoopStatus : std::uint8_t {
  kOk = 0,
  kStarting,  ///< no history yet (first step after reset or after a hold): no estimate used
  kBadInput,  ///< non-finite reference or measurement: last good command held
  kBadDt,     ///< dt_s not finite or <= 0: last good command held
  kTimeJump,  ///< dt_s above Params::max_dt_s: history dropped, restarting
};

/// Torques for the base and the arm, with status flags.
template <typename Scalar, int N>
struct InnerLoopCommand {
  Vector3<Scalar> torque_B_Nm = Vector3<Scalar>::Zero();
  Eigen::Matrix<Scalar, N, 1> joint_torque_Nm = Eigen::Matrix<Scalar, N, 1>::Zero();
  bool valid = true;        ///< false when this step's inputs were rejected (command held)
  bool saturated = false;   ///< some channel hit its torque limit
  bool degenerate = false;  ///< Euler map near gimbal lock (delay-estimator controller only)
  InnerLoopStatus status = InnerLoopStatus::kStarting;
};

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
template <typename C>
constexpr bool is_inner_loop_v = is_inner_loop<C>::value;

/// The single tuning procedure for all three inner loops (docs/inner_loop.md): each axis is
/// given the closed-loop error dynamics e_dd + 2 zeta wn e_d + wn^2 e = 0 on its NOMINAL model,
/// i.e. Kp = wn^2 [1/s^2], Kd = 2 zeta wn [1/s]. The estimator controller and INDI use Kp/Kd
/// directly; the cascaded PID realises the same poles with an attitude P of Kp/Kd and a rate
/// P of Kd (times the nominal inertia). Filters: the same cutoff on every acceleration path.
template <typename Scalar>
struct InnerLoopTuning {
  Scalar wn_roll_pitch_rad_s = Scalar(10);  ///< Paparazzi iris_indi: Kp 100, Kd 14
  Scalar wn_yaw_rad_s = Scalar(5);          ///< yaw is torque-poor on a quad (kappa * T)
  Scalar wn_joint_rad_s = Scalar(12);       ///< below the XM430 servo loop (~20 Hz)
  Scalar zeta = Scalar(0.7);
  Scalar accel_cutoff_Hz = Scalar(15);    ///< PLATFORM.md tde_inner_loop (10-20 Hz)
  Scalar dt_s = Scalar(1) / Scalar(300);  ///< inner-loop period (paper: 300 Hz)

  bool valid() const {
    const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
    return pos(wn_roll_pitch_rad_s) && pos(wn_yaw_rad_s) && pos(wn_joint_rad_s) && pos(zeta) &&
           is_finite(accel_cutoff_Hz) && accel_cutoff_Hz >= Scalar(0) && pos(dt_s);
  }
  /// Natural frequency of coordinate i of eta = [roll, pitch, yaw, theta].
  Scalar wn(int i) const {
    return i < 2 ? wn_roll_pitch_rad_s : (i == 2 ? wn_yaw_rad_s : wn_joint_rad_s);
  }
  Scalar kp(int i) const { return wn(i) * wn(i); }
  Scalar kd(int i) const { return Scalar(2) * zeta * wn(i); }
};

/// Nominal diagonal inertias [kg m^2] of eta = [roll, pitch, yaw, theta] for a platform at
/// q = q0 (default 0), the paper's "nominal diagonal mass/inertia terms" for Mbar:
///  - base axes: base inertia plus every arm link's inertia about the base origin (parallel
///    axis theorem, the combined-CoM shift neglected: it is part of the lumped uncertainty);
///  - joint i: the composite inertia of links i..N about joint axis i with the base fixed.
template <typename Scalar, int N>
inline Eigen::Matrix<Scalar, 3 + N, 1> nominal_inertia_diagonal(
    const PlatformParams<Scalar, N>& p,
    const Eigen::Matrix<Scalar, N, 1>& q0 = Eigen::Matrix<Scalar, N, 1>::Zero()) {
  Eigen::Matrix<Scalar, 3 + N, 1> m;
  const auto f = forward_kinematics(p.arm, SE3<Scalar>(), q0);
  Matrix3<Scalar> J = p.base.inertia_kgm2;
  for (int j = 0; j < N; ++j) {
    const auto& link = p.arm.joints[static_cast<std::size_t>(j)].link;
    const auto& T = f.T_W_link[static_cast<std::size_t>(j)];
    const Vector3<Scalar> c = T.rotation() * link.com_m + T.translation();
    const Matrix3<Scalar> I_c = T.rotation() * link.inertia_com_kgm2 * T.rotation().transpose();
    J += I_c + link.mass_kg * (c.squaredNorm() * Matrix3<Scalar>::Identity() - c * c.transpose());
  }
  m.template head<3>() = J.diagonal();
  for (int i = 0; i < N; ++i) {
    const Vector3<Scalar>& a = f.axis_W[static_cast<std::size_t>(i)];
    const Vector3<Scalar> o = f.T_W_link[static_cast<std::size_t>(i)].translation();
    Scalar Ii = Scalar(0);
    for (int j = i; j < N; ++j) {
      const auto& link = p.arm.joints[static_cast<std::size_t>(j)].link;
      const auto& T = f.T_W_link[static_cast<std::size_t>(j)];
      const Vector3<Scalar> r = T.rotation() * link.com_m + T.translation() - o;
      const Vector3<Scalar> r_perp = r - a * a.dot(r);
      Ii += a.dot(T.rotation() * link.inertia_com_kgm2 * T.rotation().transpose() * a) +
            link.mass_kg * r_perp.squaredNorm();
    }
    m(3 + i) = Ii;
  }
  return m;
}

/// Body-torque limits [N m] the default quad-X can deliver about hover with margin: roll/pitch
/// 4*d*min(headroom) ~ 4.7 N m, yaw 4*kappa*min(headroom) ~ 0.49 N m (docs/inner_loop.md);
/// we keep ~15 % for the collective.
template <typename Scalar, int N>
inline Vector3<Scalar> default_body_torque_limit(const PlatformParams<Scalar, N>& p) {
  using std::min;
  using std::sqrt;
  const Scalar hover = p.total_mass_kg() * kGravity<Scalar> / Scalar(4);
  const Scalar headroom = min(p.rotor.thrust_max_N - hover, hover - p.rotor.thrust_min_N);
  const Scalar d = p.base.arm_length_m / sqrt(Scalar(2));
  const Scalar k = Scalar(0.85) * Scalar(4) * headroom;
  return Vector3<Scalar>(k * d, k * d, k * p.rotor.kappa_m);
}

/// |cos(pitch)| below which the Euler torque map is evaluated at a clamped pitch.
template <typename Scalar>
constexpr Scalar kEulerTorqueMinCosPitch = Scalar(0.1);

/// Pitch clamped so that |cos(pitch)| >= kEulerTorqueMinCosPitch (NaN passes through).
template <typename Scalar>
inline Scalar clamp_pitch_for_euler_map(Scalar pitch, bool* clamped) {
  using std::abs;
  using std::acos;
  using std::cos;
  *clamped = false;
  if (abs(cos(pitch)) < kEulerTorqueMinCosPitch<Scalar>) {
    const Scalar lim = acos(kEulerTorqueMinCosPitch<Scalar>);
    *clamped = true;
    return pitch > Scalar(0) ? lim : -lim;
  }
  return pitch;
}

/// E(rpy) evaluated once (four trig calls) for the three maps a controller step needs, with the
/// pitch clamped near gimbal lock (degenerate = true there; see the header comment).
template <typename Scalar>
struct EulerMap {
  Scalar cr = Scalar(1), sr = Scalar(0), cp = Scalar(1), sp = Scalar(0);
  bool degenerate = false;

  EulerMap() = default;
  explicit EulerMap(const Vector3<Scalar>& rpy) {
    using std::cos;
    using std::sin;
    const Scalar pitch = clamp_pitch_for_euler_map(rpy(1), &degenerate);
    cr = cos(rpy(0));
    sr = sin(rpy(0));
    cp = cos(pitch);
    sp = sin(pitch);
  }
  /// rpy_dot = E^-1 omega_B.
  Vector3<Scalar> euler_rates(const Vector3<Scalar>& w) const {
    const Scalar yaw_rate = (sr * w(1) + cr * w(2)) / cp;
    return Vector3<Scalar>(w(0) + sp * yaw_rate, cr * w(1) - sr * w(2), yaw_rate);
  }
  /// tau_eta = E^T tau_B, E^T = [1 0 0; 0 cr -sr; -sp sr*cp cr*cp].
  Vector3<Scalar> euler_torque(const Vector3<Scalar>& t) const {
    return Vector3<Scalar>(t(0), cr * t(1) - sr * t(2), -sp * t(0) + cp * (sr * t(1) + cr * t(2)));
  }
  /// tau_B = E^-T tau_eta, solving E^T x = tau_eta in closed form:
  /// x0 = t0; cr x1 - sr x2 = t1; sr x1 + cr x2 = (t2 + sp x0) / cp.
  Vector3<Scalar> body_torque(const Vector3<Scalar>& t) const {
    const Scalar s = (t(2) + sp * t(0)) / cp;
    return Vector3<Scalar>(t(0), cr * t(1) + sr * s, -sr * t(1) + cr * s);
  }
};

/// Generalised torque in Euler coordinates from a body torque: tau_eta = E(rpy)^T tau_B
/// (exact, no clamp: E^T is defined everywhere).
template <typename Scalar>
inline Vector3<Scalar> euler_torque_from_body_torque(const Vector3<Scalar>& rpy,
                                                     const Vector3<Scalar>& tau_B) {
  return euler_rates_to_body_rates_matrix(rpy).transpose() * tau_B;
}

/// Body torque from a generalised Euler torque, tau_B = E(rpy)^-T tau_eta, with E evaluated at
/// the clamped pitch near gimbal lock (degenerate = true there).
template <typename Scalar>
struct BodyTorque {
  Vector3<Scalar> tau_B;
  bool degenerate;
};
template <typename Scalar>
inline BodyTorque<Scalar> body_torque_from_euler_torque(const Vector3<Scalar>& rpy,
                                                        const Vector3<Scalar>& tau_eta) {
  const EulerMap<Scalar> m(rpy);
  return {m.body_torque(tau_eta), m.degenerate};
}

/// Euler rates from body rates with the same clamp (rpy_dot = E^-1 omega_B).
template <typename Scalar>
inline Vector3<Scalar> euler_rates_from_body_rates_clamped(const Vector3<Scalar>& rpy,
                                                           const Vector3<Scalar>& omega_B,
                                                           bool* degenerate) {
  const EulerMap<Scalar> m(rpy);
  *degenerate = m.degenerate;
  return m.euler_rates(omega_B);
}

}  // namespace aeromanip
