#pragma once
// The paper's inner loop: time-delay estimation of the lumped uncertainty in Euler-Lagrange
// coordinates eta = [roll, pitch, yaw, theta_1..theta_N] (Section "Inner-Loop Controller"):
//   tau_eta = Mbar (eta_dd_d - Kp e - Kd e_dot) + Hhat                         (eq. ctrl_law)
//   Hhat(t) = tau_eta(t - L) - Mbar eta_dd(t - L)                                  (eq. hhat)
// with e = eta - eta_d (angles wrapped to (-pi, pi]), Mbar constant diagonal, L = delay_steps
// inner-loop periods (1 by default: the smallest interval with past data, as the paper says).
//
// Implementation choices (docs/inner_loop.md derives and discusses each):
//  - eta_dot = [E(rpy)^-1 omega_B, theta_dot]; eta_dd is the backward difference of eta_dot over
//    the last period, i.e. the mean acceleration the torque applied over that period produced
//    (a ZOH plant makes this pairing exact). The pair (applied tau_eta, eta_dd) of one period
//    goes through the SAME low-pass (Smeur et al. 2016) and into a delay line; Hhat uses the pair
//    of the period that ended L - 1 periods ago. Nothing non-finite is ever stored.
//  - the applied torque is the saturated command of the previous step (optionally through a
//    first-order actuator model, base and joints separately), or the measured/achieved torque
//    when InnerLoopMeasurement::applied_valid is set. Body torques enter as tau_eta = E^T tau_B
//    with E of the step that computed them.
//  - references: eta_d = [Euler(R_WB_d), theta_d]; eta_dot_d = [E(rpy_d)^-1 omega_B_d (the
//    policy's rate feedforward), d/dt theta_d]; eta_dd_d = d/dt eta_dot_d; the differenced
//    references pass through a low-pass (reference_cutoff_Hz) since they arrive at 100 Hz.
//  - output tau_B = E(rpy)^-T tau_eta (clamped near gimbal lock: degenerate), joint torques as
//    is, both saturated per channel to the configured limits; the saturated value is what the
//    estimator sees next step.
//  - first steps after reset(): no pair in the delay line yet, Hhat = 0 (status kStarting);
//    dt_s <= 0 or non-finite, or non-finite inputs: the last command is held, valid = false,
//    and the history restarts when data is sane (the held Hhat is used until the delay line
//    refills); dt_s > max_dt_s: history restarts, Hhat held (status kTimeJump).
// Stability of the estimate (no filter, L = 1): the acceleration error obeys
// a[k+1] - a_d = (I - M^-1 Mbar)(a[k] - a_d) + ..., so ||I - M^-1 Mbar|| < 1 is needed, i.e.
// 0 < Mbar_i < 2 min M_i over the expected inertia range: check_mbar_stability(); for a coupled
// M (off-diagonal arm inertia) the eigenvalues of M^-1 Mbar must stay below 2:
// check_mbar_stability_coupled(). Violating it
// gives the classic TDE chattering (tests/control/test_delay_estimator_controller.cpp).
// No heap, no exceptions, no clocks.

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>

#include "aeromanip/control/euler_torque_map.hpp"
#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/control/inner_loop_tuning.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/filters/delay_line.hpp"
#include "aeromanip/filters/differentiator.hpp"
#include "aeromanip/filters/low_pass.hpp"
#include "aeromanip/geometry/euler.hpp"
#include "aeromanip/geometry/symmetric_eigen.hpp"

namespace aeromanip {

/// Result of the ||I - M^-1 Mbar|| < 1 check over an inertia range.
template <typename Scalar>
struct MbarStability {
  bool stable;        ///< max over axes and over the range < 1
  Scalar worst_norm;  ///< max_i max(|1 - Mbar_i / M_min_i|, |1 - Mbar_i / M_max_i|)
  /// Index of the axis with worst_norm (-1 when every norm is 0); for invalid input, the first
  /// offending axis.
  int worst_axis;
};

/// For diagonal Mbar and per-axis true (effective) inertia in [M_min_i, M_max_i]:
/// |1 - Mbar_i / M| is largest at an end of the range, so checking both ends is exact.
template <typename Scalar, int K>
inline MbarStability<Scalar> check_mbar_stability(const Eigen::Matrix<Scalar, K, 1>& Mbar,
                                                  const Eigen::Matrix<Scalar, K, 1>& M_min,
                                                  const Eigen::Matrix<Scalar, K, 1>& M_max) {
  using std::abs;
  using std::max;
  MbarStability<Scalar> r{true, Scalar(0), -1};
  for (int i = 0; i < K; ++i) {
    if (!(M_min(i) > Scalar(0)) || !(M_max(i) >= M_min(i)) || !(Mbar(i) > Scalar(0)) ||
        !is_finite(Mbar(i)) || !is_finite(M_max(i))) {
      return {false, std::numeric_limits<Scalar>::infinity(), i};
    }
    const Scalar n = max(abs(Scalar(1) - Mbar(i) / M_min(i)), abs(Scalar(1) - Mbar(i) / M_max(i)));
    if (n > r.worst_norm) {
      r.worst_norm = n;
      r.worst_axis = i;
    }
  }
  r.stable = r.worst_norm < Scalar(1);
  return r;
}

/// The same condition for a full (coupled) inertia matrix M: M^-1 Mbar is similar to the SPD
/// matrix Mbar^1/2 M^-1 Mbar^1/2, so its eigenvalues lambda are real and positive and the
/// spectral radius of I - M^-1 Mbar is below 1 iff lambda_max < 2. Off-diagonal (coupling)
/// inertia raises lambda_max above max_i Mbar_i / M_ii: a strongly coupled arm needs a smaller
/// Mbar than its diagonal suggests. Set-up time helper (eigen-decomposition, no heap).
template <typename Scalar>
struct CoupledMbarStability {
  /// 0 < lambda_min and lambda_max < 2 (false for non-finite input or a non-positive Mbar).
  bool stable;
  /// Smallest eigenvalue of M^-1 Mbar.
  Scalar lambda_min;
  Scalar lambda_max;  ///< < 2 required; 1 makes the fastest estimate mode dead-beat
};
template <typename Scalar, int K>
inline CoupledMbarStability<Scalar> check_mbar_stability_coupled(
    const Eigen::Matrix<Scalar, K, 1>& Mbar, const Eigen::Matrix<Scalar, K, K>& M) {
  using std::sqrt;
  if (!Mbar.allFinite() || !M.allFinite() || !(Mbar.minCoeff() > Scalar(0)))
    return {false, Scalar(0), std::numeric_limits<Scalar>::infinity()};
  const Eigen::Matrix<Scalar, K, 1> s = Mbar.cwiseSqrt();
  const Eigen::Matrix<Scalar, K, K> Minv = M.inverse();
  const Eigen::Matrix<Scalar, K, K> A = s.asDiagonal() * Minv * s.asDiagonal();
  const Eigen::Matrix<Scalar, K, 1> ev = symmetric_eigenvalues<Scalar, K>(A);
  const Scalar lo = ev(0), hi = ev(K - 1);
  return {lo > Scalar(0) && hi < Scalar(2), lo, hi};
}

/// Wrap the difference of two angles in (-pi, pi] (so the difference is in (-2 pi, 2 pi]) to
/// (-pi, pi] with one compare-and-add instead of remainder(); other inputs go to wrap_angle().
template <typename Scalar>
inline Scalar wrap_angle_difference(Scalar d) noexcept {
  const Scalar pi = kPi<Scalar>, two_pi = Scalar(2) * kPi<Scalar>;
  if (d > pi)
    d -= two_pi;
  else if (d <= -pi)
    d += two_pi;
  if (d > pi || d <= -pi) return wrap_angle(d);  // only for out-of-range input
  return d;
}

/// The paper's inner loop: the delay-based (time-delay) estimator controller of this header's
/// comment, for the base attitude and N arm joints (eta = [roll, pitch, yaw, theta]). Implements
/// the inner-loop interface (is_inner_loop_v). Scalar_ is float or double, N the number of
/// joints, MaxDelay the largest delay_steps the delay line can hold. No heap, no exceptions.
template <typename Scalar_, int N = 3, int MaxDelay = 8>
class DelayEstimatorController {
 public:
  /// Floating-point type (float or double).
  using Scalar = Scalar_;
  /// Number of arm joints.
  static constexpr int kJoints = N;
  /// Generalised coordinates: roll, pitch, yaw and the N joints.
  static constexpr int kDof = 3 + N;
  /// A vector over the generalised coordinates eta (per-axis gains, inertias, torques).
  using VectorD = Eigen::Matrix<Scalar, kDof, 1>;
  /// A vector over the joints.
  using VectorN = Eigen::Matrix<Scalar, N, 1>;
  /// What the outer loop asks for.
  using Reference = InnerLoopReference<Scalar, N>;
  /// What the sensors give.
  using Measurement = InnerLoopMeasurement<Scalar, N>;
  /// The saturated torques with status flags.
  using Command = InnerLoopCommand<Scalar, N>;

  /// Default-constructed Params are deliberately INVALID (Mbar = 0): Mbar must come from the
  /// platform (default_params() / default_delay_estimator_params()), since a wrong Mbar breaks
  /// the estimator's stability condition. validate() says what is wrong.
  struct Params {
    VectorD Mbar = VectorD::Zero();               ///< constant diagonal inertia [kg m^2]; set it
    VectorD kp = VectorD::Constant(Scalar(100));  ///< [1/s^2]
    VectorD kd = VectorD::Constant(Scalar(14));   ///< [1/s]
    /// Symmetric saturation of the body torque per axis [N m], > 0.
    Vector3<Scalar> torque_limit_B_Nm = Vector3<Scalar>::Constant(Scalar(4));
    /// Symmetric saturation of each joint torque [N m], > 0.
    VectorN joint_torque_limit_Nm = VectorN::Constant(Scalar(1.5));
    int delay_steps = 1;                            ///< L in inner-loop periods, 1..MaxDelay
    Scalar dt_nominal_s = Scalar(1) / Scalar(300);  ///< filters are designed for this period
    /// The low-pass applied alike to eta_dd and the applied torque.
    LowPassKind filter_kind = LowPassKind::kButterworth2;
    Scalar accel_cutoff_Hz = Scalar(15);      ///< eta_dd AND tau(t-L) filter; 0 = no filter
    Scalar reference_cutoff_Hz = Scalar(10);  ///< differenced references; 0 = raw difference
    Scalar base_actuator_tau_s = Scalar(0);  ///< first-order model of the torque response; 0 = none
    /// First-order model of the joint torque response [s]; 0 = none.
    Scalar joint_actuator_tau_s = Scalar(0);
    Scalar max_dt_s = Scalar(0.05);  ///< larger dt: history restart (kTimeJump)

    /// nullptr when valid, otherwise what is wrong.
    const char* validate() const {
      const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
      const auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
      for (int i = 0; i < kDof; ++i)
        if (!pos(Mbar(i)))
          return "delay estimator: Mbar must be positive (set it from the platform: "
                 "default_params())";
      for (int i = 0; i < kDof; ++i)
        if (!pos(kp(i)) || !pos(kd(i))) return "delay estimator: kp and kd must be positive";
      for (int i = 0; i < 3; ++i)
        if (!pos(torque_limit_B_Nm(i))) return "delay estimator: body torque limits must be > 0";
      for (int i = 0; i < N; ++i)
        if (!pos(joint_torque_limit_Nm(i)))
          return "delay estimator: joint torque limits must be > 0";
      if (delay_steps < 1 || delay_steps > MaxDelay)
        return "delay estimator: delay_steps outside [1, MaxDelay]";
      if (!pos(dt_nominal_s)) return "delay estimator: dt_nominal_s must be positive";
      if (!nonneg(accel_cutoff_Hz) || !(accel_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "delay estimator: accel_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      if (!nonneg(reference_cutoff_Hz) || !(reference_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "delay estimator: reference_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      if (!nonneg(base_actuator_tau_s) || !nonneg(joint_actuator_tau_s))
        return "delay estimator: actuator time constants must be >= 0";
      if (!pos(max_dt_s) || !(max_dt_s > dt_nominal_s))
        return "delay estimator: max_dt_s must exceed dt_nominal_s";
      return nullptr;
    }
    /// True when validate() finds nothing wrong.
    bool valid() const { return validate() == nullptr; }
  };

  /// Parameters from the platform with the shared tuning procedure (see
  /// default_delay_estimator_params below).
  static Params default_params(const PlatformParams<Scalar, N>& platform,
                               const InnerLoopTuning<Scalar>& tuning = InnerLoopTuning<Scalar>());

  /// Designs the filters for p.dt_nominal_s and resets (asserts p.valid()).
  explicit DelayEstimatorController(const Params& p) : p_(p) {
    AEROMANIP_ASSERT(p.valid());
    tau_f_.configure(p_.filter_kind, p_.accel_cutoff_Hz, p_.dt_nominal_s);
    acc_f_.configure(p_.filter_kind, p_.accel_cutoff_Hz, p_.dt_nominal_s);
    theta_d_dot_.configure(LowPassKind::kFirstOrder, p_.reference_cutoff_Hz, p_.dt_nominal_s);
    eta_dd_d_.configure(LowPassKind::kFirstOrder, p_.reference_cutoff_Hz, p_.dt_nominal_s);
    reset();
  }

  /// Back to the freshly constructed state: empty history, Hhat = 0, zero command.
  void reset() noexcept {
    eta_dot_diff_.reset();
    theta_d_dot_.reset();
    eta_dd_d_.reset();
    tau_f_.reset();
    acc_f_.reset();
    history_.reset();
    hhat_.setZero();
    tau_eta_applied_.setZero();
    VectorD tau_s;
    tau_s.template head<3>().setConstant(p_.base_actuator_tau_s);
    tau_s.template tail<N>().setConstant(p_.joint_actuator_tau_s);
    actuator_.set_time_constants(tau_s);
    actuator_.reset();
    have_applied_ = false;
    primed_ = false;
    E_prev_ = EulerMap<Scalar>();
    cmd_ = Command{};
    cmd_.status = InnerLoopStatus::kStarting;
  }

  /// One inner-loop step of dt_s [s] (the time since the previous update): the control law with the
  /// delayed estimate Hhat, mapped to body torques and saturated. Bad input (non-finite fields,
  /// dt_s <= 0): the last command is returned with valid = false and the status saying why, and
  /// the history restarts; dt_s > max_dt_s restarts the history (kTimeJump) and holds Hhat.
  Command update(const Reference& ref, const Measurement& meas, Scalar dt_s) noexcept {
    const InnerLoopStatus input = check_inner_loop_inputs(ref, meas, dt_s);
    if (input != InnerLoopStatus::kOk) return hold(input);
    InnerLoopStatus status = InnerLoopStatus::kOk;
    if (dt_s > p_.max_dt_s) {
      restart_history();
      status = InnerLoopStatus::kTimeJump;
    }

    // Coordinates and their rates.
    const Vector3<Scalar> rpy = euler_zyx_from_rotation(meas.R_WB);
    const Vector3<Scalar> rpy_d = euler_zyx_from_rotation(ref.R_WB_d);
    const EulerMap<Scalar> E(rpy), E_d(rpy_d);  // trig once per step
    VectorD eta_dot;
    eta_dot.template head<3>() = E.euler_rates(meas.omega_B);
    eta_dot.template tail<N>() = meas.theta_dot;
    VectorD e;
    for (int i = 0; i < 3; ++i) e(i) = wrap_angle_difference(rpy(i) - rpy_d(i));
    e.template tail<N>() = meas.theta - ref.theta_d;

    // Reference rates and accelerations (feedforward).
    theta_d_dot_.update(ref.theta_d, dt_s);
    VectorD eta_dot_d;
    eta_dot_d.template head<3>() = E_d.euler_rates(ref.omega_B_d);
    eta_dot_d.template tail<N>() = theta_d_dot_.derivative();
    eta_dd_d_.update(eta_dot_d, dt_s);
    const VectorD e_dot = eta_dot - eta_dot_d;

    // Delay-based estimate of the lumped term.
    eta_dot_diff_.update(eta_dot, dt_s);
    if (have_applied_ && eta_dot_diff_.valid()) {
      VectorD tau_applied = tau_eta_applied_;
      if (meas.applied_valid) {
        tau_applied.template head<3>() = E_prev_.euler_torque(meas.applied_torque_B_Nm);
        tau_applied.template tail<N>() = meas.applied_joint_torque_Nm;
      }
      const VectorD& acc = eta_dot_diff_.derivative();
      if (!primed_) {
        tau_f_.reset(tau_applied);
        acc_f_.reset(acc);
        primed_ = true;
      } else {
        tau_f_.update(tau_applied);
        acc_f_.update(acc);
      }
      Eigen::Matrix<Scalar, 2 * kDof, 1> pair;
      pair << tau_f_.output(), acc_f_.output();
      history_.push(pair);
    }
    const int lag = p_.delay_steps - 1;
    if (history_.has(lag)) {
      const auto& pair = history_.at(lag);
      const VectorD h =
          pair.template head<kDof>() - p_.Mbar.cwiseProduct(pair.template tail<kDof>());
      if (h.allFinite()) hhat_ = h;
    } else if (status == InnerLoopStatus::kOk) {
      status = InnerLoopStatus::kStarting;  // Hhat is the held (or, after reset, zero) value
    }

    // Control law, eq. ctrl_law.
    const VectorD nu = eta_dd_d_.derivative() - p_.kp.cwiseProduct(e) - p_.kd.cwiseProduct(e_dot);
    const VectorD tau_eta = p_.Mbar.cwiseProduct(nu) + hhat_;

    // Body torques and saturation.
    const Vector3<Scalar> tau_B = E.body_torque(tau_eta.template head<3>());
    Command c;
    c.degenerate = E.degenerate || E_d.degenerate;
    c.saturated = false;
    for (int i = 0; i < 3; ++i) {
      const Scalar lim = p_.torque_limit_B_Nm(i);
      c.torque_B_Nm(i) = clamp_finite(tau_B(i), -lim, lim);
      if (c.torque_B_Nm(i) != tau_B(i)) c.saturated = true;
    }
    for (int i = 0; i < N; ++i) {
      const Scalar lim = p_.joint_torque_limit_Nm(i);
      c.joint_torque_Nm(i) = clamp_finite(tau_eta(3 + i), -lim, lim);
      if (c.joint_torque_Nm(i) != tau_eta(3 + i)) c.saturated = true;
    }
    c.valid = true;
    c.status = status;

    // What the estimator will see as applied over the next period.
    VectorD tau_next;
    tau_next.template head<3>() = c.torque_B_Nm;
    tau_next.template tail<N>() = c.joint_torque_Nm;
    // The command itself, or the mean over the period of the first-order actuator response.
    const VectorD& tau_model = actuator_.step(tau_next, dt_s);
    tau_eta_applied_.template head<3>() =
        E.euler_torque(Vector3<Scalar>(tau_model.template head<3>()));
    tau_eta_applied_.template tail<N>() = tau_model.template tail<N>();
    E_prev_ = E;
    have_applied_ = true;
    cmd_ = c;
    return c;
  }

  /// The parameters given at construction.
  const Params& params() const noexcept { return p_; }
  /// The current lumped-uncertainty estimate Hhat in eta coordinates.
  const VectorD& lumped_estimate() const noexcept { return hhat_; }

 private:
  void restart_history() noexcept {
    eta_dot_diff_.restart();
    theta_d_dot_.restart();
    eta_dd_d_.restart();
    history_.reset();
    have_applied_ = false;
    primed_ = false;
  }

  Command hold(InnerLoopStatus why) noexcept {
    restart_history();
    Command c = cmd_;
    c.valid = false;
    c.status = why;
    return c;
  }

  Params p_;
  BackwardDifference<Scalar, kDof> eta_dot_diff_;
  FilteredDerivative<Scalar, N> theta_d_dot_;
  FilteredDerivative<Scalar, kDof> eta_dd_d_;
  LowPass<Scalar, kDof> tau_f_;
  LowPass<Scalar, kDof> acc_f_;
  DelayLine<Scalar, 2 * kDof, MaxDelay> history_;
  VectorD hhat_ = VectorD::Zero();
  VectorD tau_eta_applied_ = VectorD::Zero();
  FirstOrderLagModel<Scalar, kDof> actuator_;  ///< applied-torque model (rotor / servo lag)
  EulerMap<Scalar> E_prev_;
  bool have_applied_ = false;
  bool primed_ = false;
  Command cmd_;
};

/// Parameters from the platform with the shared tuning procedure (docs/inner_loop.md):
/// Mbar = mbar_scale x the nominal diagonal inertia (the paper's "nominal diagonal mass/inertia
/// terms", nominal_inertia_diagonal), Kp = wn^2, Kd = 2 zeta wn per axis, the shared filter.
template <typename Scalar, int N, int MaxDelay = 8>
inline typename DelayEstimatorController<Scalar, N, MaxDelay>::Params
default_delay_estimator_params(const PlatformParams<Scalar, N>& p,
                               const InnerLoopTuning<Scalar>& t = InnerLoopTuning<Scalar>(),
                               Scalar mbar_scale = Scalar(1)) {
  typename DelayEstimatorController<Scalar, N, MaxDelay>::Params q;
  q.Mbar = mbar_scale * nominal_inertia_diagonal(p);
  for (int i = 0; i < 3 + N; ++i) {
    q.kp(i) = t.kp(i);
    q.kd(i) = t.kd(i);
  }
  q.torque_limit_B_Nm = default_body_torque_limit(p);
  for (int i = 0; i < N; ++i)
    q.joint_torque_limit_Nm(i) = p.joint_actuators[static_cast<std::size_t>(i)].torque_limit_Nm;
  q.dt_nominal_s = t.dt_s;
  q.accel_cutoff_Hz = t.accel_cutoff_Hz;
  // The applied torque of the base is the command through the rotor lag (the motors' thrust
  // lag maps linearly to torque). Feeding back the raw command instead (base_actuator_tau_s = 0,
  // the literal tau(t - L) of the paper) rejects disturbances faster but leaves a poorly damped
  // ~2 Hz mode on the nominal plant; docs/inner_loop.md gives both measurements.
  q.base_actuator_tau_s = p.rotor.tau_up_s;
  q.joint_actuator_tau_s = Scalar(0);
  q.max_dt_s = Scalar(10) * t.dt_s;
  return q;
}

template <typename Scalar, int N, int MaxDelay>
inline typename DelayEstimatorController<Scalar, N, MaxDelay>::Params
DelayEstimatorController<Scalar, N, MaxDelay>::default_params(
    const PlatformParams<Scalar, N>& platform, const InnerLoopTuning<Scalar>& tuning) {
  return default_delay_estimator_params<Scalar, N, MaxDelay>(platform, tuning);
}

using DelayEstimatorControllerf = DelayEstimatorController<float, 3>;
using DelayEstimatorControllerd = DelayEstimatorController<double, 3>;

}  // namespace aeromanip
