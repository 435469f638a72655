#pragma once
// Baseline 1 (the paper's RL+PID): cascaded PID for the base and joint-space PID for the arm,
// behind the inner-loop interface of control/inner_loop.hpp.
//
// Base, per body axis i (PX4 multicopter structure):
//   attitude P:  omega_ref = -k_att o e_R + R^T R_d omega_B_d     (e_R: Mellinger error, {B})
//   rate PID:    tau = J o (k_rate o (omega_ref - omega_B)) + I - J o (k_rate_d o d/dt omega_B)_lpf
// with derivative on measurement (no kick from reference steps), filtered by a first-order
// low-pass, and the integrator I (units N m) updated by I += J o k_rate o k_rate_i o e_rate dt,
// clamped to +-integrator_limit and frozen while the output is saturated in the direction of
// the error (conditional integration anti-windup). No gyroscopic or model terms.
// Tuning (InnerLoopTuning, docs/inner_loop.md): k_rate = Kd = 2 zeta wn, k_att = Kp / Kd, so the
// nominal small-angle closed loop is e_dd + Kd e_d + Kp e = 0, the same as the estimator
// controller's and INDI's with the same Kp, Kd.
//
// Arm, per joint: tau = Mj o (Kp o (theta_d - theta) + Kd o (theta_d_dot - theta_dot)) + I,
// theta_d_dot the filtered difference of theta_d, the integrator handling gravity (clamped, same
// anti-windup). Bad dt / non-finite input: the last command is held, valid = false; dt above
// max_dt_s: integrators kept, differentiators restarted. No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/control/inner_loop.hpp"
#include "aeromanip/control/inner_loop_tuning.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/filters/differentiator.hpp"
#include "aeromanip/filters/low_pass.hpp"

namespace aeromanip {

/// Joint-space PID shared by the PID and INDI inner loops.
template <typename Scalar, int N>
class JointPid {
 public:
  /// A vector over the joints.
  using VectorN = Eigen::Matrix<Scalar, N, 1>;
  /// Default-constructed Params are deliberately INVALID (inertia 0): the nominal joint
  /// inertias come from the platform (default_joint_pid_params()).
  struct Params {
    VectorN inertia_kgm2 = VectorN::Zero();        ///< nominal Mj; set it
    VectorN kp = VectorN::Constant(Scalar(144));   ///< [1/s^2]
    VectorN kd = VectorN::Constant(Scalar(16.8));  ///< [1/s]
    VectorN ki = VectorN::Constant(Scalar(3));     ///< [1/s]: I += Mj kp ki e dt
    /// Clamp of each joint integrator [N m], >= 0.
    VectorN integrator_limit_Nm = VectorN::Constant(Scalar(1.0));
    /// Symmetric saturation of each joint torque [N m], > 0.
    VectorN torque_limit_Nm = VectorN::Constant(Scalar(1.5));
    /// Low-pass cutoff of the differentiated joint reference d/dt theta_d [Hz]; 0 = raw difference.
    Scalar reference_cutoff_Hz = Scalar(10);
    /// Period the reference filter is designed for [s].
    Scalar dt_nominal_s = Scalar(1) / Scalar(300);
    /// nullptr when valid, otherwise what is wrong.
    const char* validate() const {
      const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
      const auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
      for (int i = 0; i < N; ++i)
        if (!pos(inertia_kgm2(i)))
          return "joint PID: inertia must be positive (set it from the platform: "
                 "default_joint_pid_params())";
      for (int i = 0; i < N; ++i)
        if (!pos(kp(i)) || !pos(kd(i)) || !nonneg(ki(i)))
          return "joint PID: kp, kd must be > 0 and ki >= 0";
      for (int i = 0; i < N; ++i)
        if (!nonneg(integrator_limit_Nm(i)) || !pos(torque_limit_Nm(i)))
          return "joint PID: torque limit must be > 0, integrator limit >= 0";
      if (!pos(dt_nominal_s)) return "joint PID: dt_nominal_s must be positive";
      if (!nonneg(reference_cutoff_Hz) || !(reference_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "joint PID: reference_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      return nullptr;
    }
    /// True when validate() finds nothing wrong.
    bool valid() const { return validate() == nullptr; }
  };
  /// Designs the reference filter for p.dt_nominal_s and resets. p is not checked here: the
  /// owning controller's Params::validate() checks it.
  explicit JointPid(const Params& p) : p_(p) {
    theta_d_dot_.configure(LowPassKind::kFirstOrder, p_.reference_cutoff_Hz, p_.dt_nominal_s);
    reset();
  }
  /// Integrators zeroed and the reference differentiator cleared.
  void reset() noexcept {
    theta_d_dot_.reset();
    integ_.setZero();
  }
  /// Restart the reference differentiator (after a time jump or held inputs); integrators kept.
  void restart() noexcept { theta_d_dot_.restart(); }
  /// Joint torques (saturated); *saturated set when a channel hit its limit.
  VectorN update(const VectorN& theta_d, const VectorN& theta, const VectorN& theta_dot,
                 Scalar dt_s, bool* saturated) noexcept {
    theta_d_dot_.update(theta_d, dt_s);
    const VectorN e = theta_d - theta;
    const VectorN e_dot = theta_d_dot_.derivative() - theta_dot;
    VectorN tau;
    for (int i = 0; i < N; ++i) {
      const Scalar pd = p_.inertia_kgm2(i) * (p_.kp(i) * e(i) + p_.kd(i) * e_dot(i));
      const Scalar lim = p_.torque_limit_Nm(i);
      const Scalar raw = pd + integ_(i);
      const bool sat_same_dir = (raw > lim && e(i) > Scalar(0)) || (raw < -lim && e(i) < Scalar(0));
      if (!sat_same_dir) {
        integ_(i) += p_.inertia_kgm2(i) * p_.kp(i) * p_.ki(i) * e(i) * dt_s;
        integ_(i) = clamp_finite(integ_(i), -p_.integrator_limit_Nm(i), p_.integrator_limit_Nm(i));
      }
      const Scalar out = pd + integ_(i);
      tau(i) = clamp_finite(out, -lim, lim);
      if (tau(i) != out) *saturated = true;
    }
    return tau;
  }
  /// The parameters given at construction.
  const Params& params() const noexcept { return p_; }

 private:
  Params p_;
  FilteredDerivative<Scalar, N> theta_d_dot_;
  VectorN integ_ = VectorN::Zero();
};

/// The paper's first baseline inner loop: cascaded attitude-P / rate-PID for the base and the
/// joint-space JointPid for the arm (the laws of this header's comment). Implements the
/// inner-loop interface (is_inner_loop_v). Scalar_ is float or double, N the number of joints.
/// No heap, no exceptions.
template <typename Scalar_, int N = 3>
class CascadedPidController {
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
  /// come from the platform (default_params() / default_pid_params()).
  struct Params {
    V3 inertia_kgm2 = V3::Zero();                       ///< nominal J (diag); set it
    V3 k_att = V3::Constant(Scalar(100) / Scalar(14));  ///< [1/s] = Kp / Kd
    V3 k_rate = V3::Constant(Scalar(14));               ///< [1/s] = Kd
    V3 k_rate_i = V3::Constant(Scalar(2.5));            ///< [1/s] integral of the rate loop
    V3 k_rate_d = V3::Constant(Scalar(0.01));           ///< [s] derivative on measurement
    /// Clamp of each rate-loop integrator [N m], >= 0.
    V3 integrator_limit_Nm = V3::Constant(Scalar(1.0));
    /// Symmetric saturation of the body torque per axis [N m], > 0.
    V3 torque_limit_B_Nm = V3::Constant(Scalar(4));
    /// Low-pass cutoff of the derivative on the measured rate [Hz]; 0 = raw difference.
    Scalar rate_d_cutoff_Hz = Scalar(30);
    /// Inner-loop period the filters are designed for [s]; must equal joint.dt_nominal_s.
    Scalar dt_nominal_s = Scalar(1) / Scalar(300);
    /// A larger dt_s restarts the differentiators, integrators kept (kTimeJump) [s].
    Scalar max_dt_s = Scalar(0.05);
    /// The arm's joint-space PID.
    typename JointPid<Scalar, N>::Params joint;
    /// nullptr when valid, otherwise what is wrong.
    const char* validate() const {
      const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
      const auto nonneg = [](Scalar x) { return is_finite(x) && x >= Scalar(0); };
      for (int i = 0; i < 3; ++i)
        if (!pos(inertia_kgm2(i)))
          return "cascaded PID: inertia must be positive (set it from the platform: "
                 "default_params())";
      for (int i = 0; i < 3; ++i)
        if (!pos(k_att(i)) || !pos(k_rate(i)) || !nonneg(k_rate_i(i)) || !nonneg(k_rate_d(i)))
          return "cascaded PID: k_att, k_rate must be > 0, k_rate_i, k_rate_d >= 0";
      for (int i = 0; i < 3; ++i)
        if (!nonneg(integrator_limit_Nm(i)) || !pos(torque_limit_B_Nm(i)))
          return "cascaded PID: torque limit must be > 0, integrator limit >= 0";
      if (!pos(dt_nominal_s)) return "cascaded PID: dt_nominal_s must be positive";
      if (!nonneg(rate_d_cutoff_Hz) || !(rate_d_cutoff_Hz < Scalar(0.5) / dt_nominal_s))
        return "cascaded PID: rate_d_cutoff_Hz outside [0, Nyquist of dt_nominal_s)";
      if (!pos(max_dt_s) || !(max_dt_s > dt_nominal_s))
        return "cascaded PID: max_dt_s must exceed dt_nominal_s";
      if (!(joint.dt_nominal_s == dt_nominal_s))
        return "cascaded PID: joint.dt_nominal_s differs from dt_nominal_s";
      return joint.validate();
    }
    /// True when validate() finds nothing wrong.
    bool valid() const { return validate() == nullptr; }
  };

  /// Parameters from the platform with the shared tuning procedure (default_pid_params()).
  static Params default_params(const PlatformParams<Scalar, N>& platform,
                               const InnerLoopTuning<Scalar>& tuning = InnerLoopTuning<Scalar>());

  /// Designs the derivative filter for p.dt_nominal_s and resets (asserts p.valid()).
  explicit CascadedPidController(const Params& p) : p_(p), joint_(p.joint) {
    AEROMANIP_ASSERT(p.valid());
    rate_dot_.configure(LowPassKind::kFirstOrder, p_.rate_d_cutoff_Hz, p_.dt_nominal_s);
    reset();
  }

  /// Back to the freshly constructed state: integrators and derivative filters cleared, zero
  /// command with status kStarting.
  void reset() noexcept {
    rate_dot_.reset();
    joint_.reset();
    integ_.setZero();
    cmd_ = Command{};
  }

  /// One inner-loop step of dt_s [s] (the time since the previous update). Bad input (non-finite
  /// fields, dt_s <= 0): the last command with valid = false and the status saying why, the
  /// differentiators restart; dt_s > max_dt_s: differentiators restart, integrators kept
  /// (kTimeJump).
  Command update(const Reference& ref, const Measurement& meas, Scalar dt_s) noexcept {
    const InnerLoopStatus input = check_inner_loop_inputs(ref, meas, dt_s);
    if (input != InnerLoopStatus::kOk) return hold(input);
    InnerLoopStatus status = InnerLoopStatus::kOk;
    if (dt_s > p_.max_dt_s) {
      rate_dot_.restart();
      joint_.restart();
      status = InnerLoopStatus::kTimeJump;
    }
    const auto err = mellinger_attitude_errors(meas.R_WB, ref.R_WB_d, meas.omega_B, ref.omega_B_d);
    const V3 omega_ff = meas.omega_B - err.e_omega;  // R^T R_d omega_d
    const V3 omega_ref = -p_.k_att.cwiseProduct(err.e_R) + omega_ff;
    const V3 e_rate = omega_ref - meas.omega_B;
    rate_dot_.update(meas.omega_B, dt_s);
    Command c;
    c.saturated = false;
    for (int i = 0; i < 3; ++i) {
      const Scalar J = p_.inertia_kgm2(i);
      const Scalar pd = J * (p_.k_rate(i) * e_rate(i) - p_.k_rate_d(i) * rate_dot_.derivative()(i));
      const Scalar lim = p_.torque_limit_B_Nm(i);
      const Scalar raw = pd + integ_(i);
      const bool sat_same_dir =
          (raw > lim && e_rate(i) > Scalar(0)) || (raw < -lim && e_rate(i) < Scalar(0));
      if (!sat_same_dir) {
        integ_(i) += J * p_.k_rate(i) * p_.k_rate_i(i) * e_rate(i) * dt_s;
        integ_(i) = clamp_finite(integ_(i), -p_.integrator_limit_Nm(i), p_.integrator_limit_Nm(i));
      }
      const Scalar out = pd + integ_(i);
      c.torque_B_Nm(i) = clamp_finite(out, -lim, lim);
      if (c.torque_B_Nm(i) != out) c.saturated = true;
    }
    c.joint_torque_Nm = joint_.update(ref.theta_d, meas.theta, meas.theta_dot, dt_s, &c.saturated);
    c.valid = true;
    c.degenerate = false;
    c.status = status;
    cmd_ = c;
    return c;
  }

  /// The parameters given at construction.
  const Params& params() const noexcept { return p_; }

 private:
  Command hold(InnerLoopStatus why) noexcept {
    rate_dot_.restart();
    joint_.restart();
    Command c = cmd_;
    c.valid = false;
    c.status = why;
    return c;
  }
  Params p_;
  JointPid<Scalar, N> joint_;
  FilteredDerivative<Scalar, 3> rate_dot_;
  V3 integ_ = V3::Zero();
  Command cmd_;
};

/// Joint PID parameters from the platform with the shared tuning procedure.
template <typename Scalar, int N>
inline typename JointPid<Scalar, N>::Params default_joint_pid_params(
    const PlatformParams<Scalar, N>& p, const InnerLoopTuning<Scalar>& t) {
  typename JointPid<Scalar, N>::Params j;
  const auto m = nominal_inertia_diagonal(p);
  for (int i = 0; i < N; ++i) {
    j.inertia_kgm2(i) = m(3 + i);
    j.kp(i) = t.kp(3 + i);
    j.kd(i) = t.kd(3 + i);
    j.ki(i) = Scalar(0.25) * t.wn(3 + i);
    j.torque_limit_Nm(i) = p.joint_actuators[static_cast<std::size_t>(i)].torque_limit_Nm;
    j.integrator_limit_Nm(i) = j.torque_limit_Nm(i);
  }
  j.dt_nominal_s = t.dt_s;
  return j;
}

/// Cascaded PID parameters: k_rate = Kd, k_att = Kp / Kd, rate integral at wn / 4 (docs).
template <typename Scalar, int N>
inline typename CascadedPidController<Scalar, N>::Params default_pid_params(
    const PlatformParams<Scalar, N>& p,
    const InnerLoopTuning<Scalar>& t = InnerLoopTuning<Scalar>()) {
  typename CascadedPidController<Scalar, N>::Params q;
  q.inertia_kgm2 = nominal_inertia_diagonal(p).template head<3>();
  for (int i = 0; i < 3; ++i) {
    q.k_rate(i) = t.kd(i);
    q.k_att(i) = t.kp(i) / t.kd(i);
    q.k_rate_i(i) = Scalar(0.25) * t.wn(i);
  }
  q.torque_limit_B_Nm = default_body_torque_limit(p);
  q.integrator_limit_Nm = Scalar(0.5) * q.torque_limit_B_Nm;
  q.dt_nominal_s = t.dt_s;
  q.max_dt_s = Scalar(10) * t.dt_s;
  q.joint = default_joint_pid_params(p, t);
  return q;
}

template <typename Scalar, int N>
inline typename CascadedPidController<Scalar, N>::Params
CascadedPidController<Scalar, N>::default_params(const PlatformParams<Scalar, N>& platform,
                                                 const InnerLoopTuning<Scalar>& tuning) {
  return default_pid_params(platform, tuning);
}

using CascadedPidControllerf = CascadedPidController<float, 3>;
using CascadedPidControllerd = CascadedPidController<double, 3>;

}  // namespace aeromanip
