#pragma once
// Baseline 2 (the paper's RL+INDI+PID): incremental nonlinear dynamic inversion for the base,
// joint-space PID (control/pid.hpp) for the arm, behind the inner-loop interface.
//
// Base law (Smeur, de Croon, Chu, JGCD 2016; Sieberling et al. 2010), in {B}:
//   alpha_ref = -Kp o e_R - Kd o e_omega + d/dt(omega_B_d)_lpf      (Mellinger errors, ff)
//   tau       = tau_f + J o (alpha_ref - alpha_f)
// alpha_f = LPF(d/dt omega_B) (backward difference of the gyro), tau_f = LPF(tau_act) where
// tau_act is the previous saturated command passed through a first-order actuator model
// (actuator_tau_s; the rotor thrust lag of control/motor_model.hpp, which is linear, so the
// torque lags the same way), and the SAME low-pass is used for both (alignment in time, Smeur
// et al. sec. III). When InnerLoopMeasurement::applied_valid is set, the measured applied torque
// replaces the model output. With the same Kp, Kd, J = Mbar and L = one period this is the
// delay-based estimator law written in body instead of Euler coordinates.
// Start-up: until two gyro samples exist there is no increment reference and the command is
// the pure feedback J o alpha_ref (status kStarting). Bad dt / non-finite input: the last
// command is held, valid = false, filters restart when data is sane. No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/control/inner_loop_tuning.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/filters/differentiator.hpp"
#include "aeromanip/filters/low_pass.hpp"

namespace aeromanip {

/// The paper's second baseline inner loop: INDI on the body rates of the base (the law of this
/// header's comment) and the joint-space JointPid for the arm. Implements the inner-loop
/// interface (is_inner_loop_v). Scalar_ is float or double, N the number of joints. No heap, no
/// exceptions.
template <typename Scalar_, int N = 3>
class IndiController {
 public:
  /// Floating-point type (float or double).
  using Scalar = Scalar_;
  /// Number of arm joints.
  static constexpr int kJoints = N;
  /// What the outer loop asks for.
  using Reference = InnerLoopReference<Scalar, N>;
  /// What the sensors give.
  using Measurement = InnerLoopMeasurement<Scalar, N>;
  /// The saturated torques with status flags.
  using Command = InnerLoopCommand<Scalar, N>;
  /// A per-axis vector in {B}.
  using V3 = Vector3<Scalar>;

  /// Default-constructed Params are deliberately INVALID (inertia 0): the nominal inertias
  /// come from the platform (default_params() / default_indi_params()).
  struct Params {
    V3 inertia_kgm2 = V3::Zero();                      ///< nominal J (diag); set it
    V3 kp = V3(Scalar(100), Scalar(100), Scalar(25));  ///< [1/s^2]
    V3 kd = V3(Scalar(14), Scalar(14), Scalar(7));     ///< [1/s]
    /// Symmetric saturation of the body torque per axis [N m], > 0.
    V3 torque_limit_B_Nm = V3::Constant(Scalar(4));
    /// The low-pass applied alike to the gyro derivative and the actuator feedback.
    LowPassKind filter_kind = LowPassKind::kButterworth2;
    Scalar filter_cutoff_Hz = Scalar(15);  ///< gyro derivative AND actuator feedback
    /// Low-pass cutoff of the differentiated rate reference d/dt omega_B_d [Hz]; 0 = raw
    /// difference.
    Scalar reference_cutoff_Hz = Scalar(10);
    Scalar actuator_tau_s = Scalar(0.035);  ///< 0 = the command is applied at once
    /// Inner-loop period the filters are designed for [s]; must equal joint.dt_nominal_s.
    Scalar dt_nominal_s = Scalar(1) / Scalar(300);
    /// A larger dt_s restarts the differentiators and the increment reference (kTimeJump) [s].
    Scalar max_dt_s = Scalar(0.05);
    /// The arm's joint-space PID.
    typename JointPid<Scalar, N>::Params joint;
    /// nullptr when valid, otherwise what is wrong.
    const char* validate() const {
      const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
      const auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
      for (int i = 0; i < 3; ++i)
        if (!pos(inertia_kgm2(i)))
          return "INDI: inertia must be positive (set it from the platform: default_params())";
      for (int i = 0; i < 3; ++i)
        if (!pos(kp(i)) || !pos(kd(i)) || !pos(torque_limit_B_Nm(i)))
          return "INDI: kp, kd and torque limits must be > 0";
      if (!pos(dt_nominal_s)) return "INDI: dt_nominal_s must be positive";
      if (!nonneg(filter_cutoff_Hz) || !(filter_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "INDI: filter_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      if (!nonneg(reference_cutoff_Hz) || !(reference_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "INDI: reference_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      if (!nonneg(actuator_tau_s)) return "INDI: actuator_tau_s must be >= 0";
      if (!pos(max_dt_s) || !(max_dt_s > dt_nominal_s))
        return "INDI: max_dt_s must exceed dt_nominal_s";
      if (!(joint.dt_nominal_s == dt_nominal_s))
        return "INDI: joint.dt_nominal_s differs from dt_nominal_s";
      return joint.validate();
    }
    /// True when validate() finds nothing wrong.
    bool valid() const { return validate() == nullptr; }
  };

  /// Parameters from the platform with the shared tuning procedure (default_indi_params()).
  static Params default_params(const PlatformParams<Scalar, N>& platform,
                               const InnerLoopTuning<Scalar>& tuning = InnerLoopTuning<Scalar>());

  /// Designs the filters for p.dt_nominal_s and resets (asserts p.valid()).
  explicit IndiController(const Params& p) : p_(p), joint_(p.joint) {
    AEROMANIP_ASSERT(p.valid());
    alpha_f_.configure(p_.filter_kind, p_.filter_cutoff_Hz, p_.dt_nominal_s);
    tau_f_.configure(p_.filter_kind, p_.filter_cutoff_Hz, p_.dt_nominal_s);
    omega_d_dot_.configure(LowPassKind::kFirstOrder, p_.reference_cutoff_Hz, p_.dt_nominal_s);
    reset();
  }

  /// Back to the start-up state: filters, joint PID integrators and actuator model cleared, zero
  /// command with status kStarting.
  void reset() noexcept {
    gyro_diff_.reset();
    alpha_f_.reset();
    tau_f_.reset();
    omega_d_dot_.reset();
    joint_.reset();
    actuator_.set_time_constants(V3::Constant(p_.actuator_tau_s));
    actuator_.reset();
    primed_ = false;
    cmd_ = Command{};
  }

  /// One inner-loop step of dt_s [s] (the time since the previous update). The base torque is the
  /// increment on the filtered applied torque once two gyro samples exist (before that the pure
  /// feedback J o alpha_ref, status kStarting); the joints use JointPid. Bad input (non-finite
  /// fields, dt_s <= 0): the last command with valid = false and the status saying why;
  /// dt_s > max_dt_s: differentiators restart (kTimeJump).
  Command update(const Reference& ref, const Measurement& meas, Scalar dt_s) noexcept {
    const InnerLoopStatus input = check_inner_loop_inputs(ref, meas, dt_s);
    if (input != InnerLoopStatus::kOk) return hold(input);
    InnerLoopStatus status = InnerLoopStatus::kOk;
    if (dt_s > p_.max_dt_s) {
      restart();
      status = InnerLoopStatus::kTimeJump;
    }
    const auto err = mellinger_attitude_errors(meas.R_WB, ref.R_WB_d, meas.omega_B, ref.omega_B_d);
    omega_d_dot_.update(ref.omega_B_d, dt_s);
    const V3 alpha_ref =
        -p_.kp.cwiseProduct(err.e_R) - p_.kd.cwiseProduct(err.e_omega) + omega_d_dot_.derivative();
    gyro_diff_.update(meas.omega_B, dt_s);
    V3 tau;
    if (gyro_diff_.valid() && have_cmd_) {
      const V3 applied = meas.applied_valid ? meas.applied_torque_B_Nm : actuator_.mean();
      if (!primed_) {
        alpha_f_.reset(gyro_diff_.derivative());
        tau_f_.reset(applied);
        primed_ = true;
      } else {
        alpha_f_.update(gyro_diff_.derivative());
        tau_f_.update(applied);
      }
    }
    if (primed_) {
      tau = tau_f_.output() + p_.inertia_kgm2.cwiseProduct(alpha_ref - alpha_f_.output());
    } else {
      tau = p_.inertia_kgm2.cwiseProduct(alpha_ref);
      if (status == InnerLoopStatus::kOk) status = InnerLoopStatus::kStarting;
    }
    Command c;
    c.saturated = false;
    for (int i = 0; i < 3; ++i) {
      const Scalar lim = p_.torque_limit_B_Nm(i);
      c.torque_B_Nm(i) = clamp_finite(tau(i), -lim, lim);
      if (c.torque_B_Nm(i) != tau(i)) c.saturated = true;
    }
    c.joint_torque_Nm = joint_.update(ref.theta_d, meas.theta, meas.theta_dot, dt_s, &c.saturated);
    c.valid = true;
    c.degenerate = false;
    c.status = status;
    actuator_.step(c.torque_B_Nm, dt_s);  // mean torque over the coming period
    have_cmd_ = true;
    cmd_ = c;
    return c;
  }

  /// The parameters given at construction.
  const Params& params() const noexcept { return p_; }

 private:
  void restart() noexcept {
    gyro_diff_.restart();
    omega_d_dot_.restart();
    joint_.restart();
    primed_ = false;
    have_cmd_ = false;
  }
  Command hold(InnerLoopStatus why) noexcept {
    restart();
    Command c = cmd_;
    c.valid = false;
    c.status = why;
    return c;
  }

  Params p_;
  JointPid<Scalar, N> joint_;
  BackwardDifference<Scalar, 3> gyro_diff_;
  LowPass<Scalar, 3> alpha_f_;
  LowPass<Scalar, 3> tau_f_;
  FilteredDerivative<Scalar, 3> omega_d_dot_;
  FirstOrderLagModel<Scalar, 3> actuator_;  ///< applied-torque model (rotor lag)
  bool primed_ = false;
  bool have_cmd_ = false;
  Command cmd_;
};

/// INDI parameters from the platform with the shared tuning procedure (Kp = wn^2, Kd = 2 zeta
/// wn, J = nominal inertia, filter = the estimator controller's, actuator model = rotor tau_up).
template <typename Scalar, int N>
inline typename IndiController<Scalar, N>::Params default_indi_params(
    const PlatformParams<Scalar, N>& p,
    const InnerLoopTuning<Scalar>& t = InnerLoopTuning<Scalar>()) {
  typename IndiController<Scalar, N>::Params q;
  q.inertia_kgm2 = nominal_inertia_diagonal(p).template head<3>();
  for (int i = 0; i < 3; ++i) {
    q.kp(i) = t.kp(i);
    q.kd(i) = t.kd(i);
  }
  q.torque_limit_B_Nm = default_body_torque_limit(p);
  q.filter_cutoff_Hz = t.accel_cutoff_Hz;
  q.actuator_tau_s = p.rotor.tau_up_s;
  q.dt_nominal_s = t.dt_s;
  q.max_dt_s = Scalar(10) * t.dt_s;
  q.joint = default_joint_pid_params(p, t);
  return q;
}

template <typename Scalar, int N>
inline typename IndiController<Scalar, N>::Params IndiController<Scalar, N>::default_params(
    const PlatformParams<Scalar, N>& platform, const InnerLoopTuning<Scalar>& tuning) {
  return default_indi_params(platform, tuning);
}

using IndiControllerf = IndiController<float, 3>;
using IndiControllerd = IndiController<double, 3>;

}  // namespace aeromanip
