#pragma once
// First-order rotor/motor model, shared by the simulation (sim/) and by INDI (control/indi.hpp).
//
// Model choice: a first-order lag on THRUST, T_dot = (sat(T_cmd) - T) / tau, with tau = tau_up_s
// while the thrust rises and tau = tau_down_s while it falls (a propeller spins down more slowly
// than an ESC can spin it up). A lag on rotor SPEED (w_dot = (w_cmd - w)/tau, T = kT w^2) is the
// more physical choice; linearised about an operating point (dT = 2 kT w dw) the two have the
// same time constant, so they agree for small steps only. We use the thrust lag because (i) INDI
// needs to predict the applied torque (the torque is linear in thrust, so the same filter applied
// to the command predicts the applied torque exactly), (ii) the time constants in PlatformParams
// were identified as thrust step responses (docs/vehicle.md), (iii) it is linear, so the exact
// zero-order-hold discretisation is one exponential per step. The cost: large thrust steps are
// modelled slightly too fast at low speed and too slow at high speed compared to a speed lag.
//
// Discretisation (exact for a command held constant over dt, i.e. zero-order hold):
//   T[k+1] = T[k] + (1 - exp(-dt/tau)) (sat(T_cmd) - T[k]),
// so the step is unconditionally stable for any dt > 0 and never overshoots the command.
// sat() clamps to [thrust_min_N, thrust_max_N] (idle thrust while armed, full throttle).
//
// Bad input: a non-finite command on a rotor holds that rotor's thrust and sets
// last_step_valid() = false; dt_s <= 0 or non-finite holds all rotors (same flag). The state is
// therefore always finite and inside the limits. No heap, no exceptions.

#include <Eigen/Core>
#include <cmath>

#include "aeromanip/core/config.hpp"
#include "aeromanip/kinematics/platform.hpp"

namespace aeromanip {

/// Time constants and limits of one rotor's thrust response (all rotors identical).
template <typename Scalar>
struct MotorModelParams {
  Scalar tau_up_s = Scalar(0.035);    ///< time constant while thrust rises [s]
  Scalar tau_down_s = Scalar(0.050);  ///< time constant while thrust falls [s]
  Scalar thrust_min_N = Scalar(0.5);  ///< idle thrust (armed) [N]
  Scalar thrust_max_N = Scalar(16);   ///< full throttle [N]

  /// nullptr for positive finite time constants and 0 <= thrust_min < thrust_max, otherwise
  /// what is wrong.
  const char* validate() const {
    if (!is_finite(tau_up_s) || !(tau_up_s > Scalar(0)) || !is_finite(tau_down_s) ||
        !(tau_down_s > Scalar(0)))
      return "motors: time constants must be > 0";
    if (!is_finite(thrust_min_N) || !is_finite(thrust_max_N) || !(thrust_min_N >= Scalar(0)) ||
        !(thrust_min_N < thrust_max_N))
      return "motors: need 0 <= thrust_min_N < thrust_max_N";
    return nullptr;
  }
  /// True when validate() finds nothing wrong.
  bool valid() const { return validate() == nullptr; }
};

/// Motor parameters from the platform description (written once in kinematics/platform.hpp).
template <typename Scalar, int N>
inline MotorModelParams<Scalar> motor_params_from_platform(const PlatformParams<Scalar, N>& p) {
  MotorModelParams<Scalar> m;
  m.tau_up_s = p.rotor.tau_up_s;
  m.tau_down_s = p.rotor.tau_down_s;
  m.thrust_min_N = p.rotor.thrust_min_N;
  m.thrust_max_N = p.rotor.thrust_max_N;
  return m;
}

/// ZOH gain of a first-order lag: 1 - exp(-dt/tau), accurate for dt << tau (expm1).
template <typename Scalar>
inline Scalar first_order_zoh_gain(Scalar dt_s, Scalar tau_s) noexcept {
  using std::expm1;
  return -expm1(-dt_s / tau_s);
}

/// M identical rotors with a first-order thrust lag (asymmetric up/down time constants).
template <typename Scalar, int M = 4>
class FirstOrderMotors {
 public:
  /// Rotor thrusts [N], one per rotor.
  using Vector = Eigen::Matrix<Scalar, M, 1>;

  /// Params must be valid() (checked by AEROMANIP_ASSERT); the state starts at thrust_min.
  explicit FirstOrderMotors(const MotorModelParams<Scalar>& p) : p_(p) {
    AEROMANIP_ASSERT(p.valid());
    thrust_N_.setConstant(p_.thrust_min_N);
  }

  /// Set the state (clamped into [thrust_min, thrust_max]; NaN -> thrust_min). Clears the flag.
  void reset(const Vector& thrust_N) noexcept {
    for (int i = 0; i < M; ++i)
      thrust_N_(i) = clamp_finite(thrust_N(i), p_.thrust_min_N, p_.thrust_max_N);
    last_valid_ = true;
  }

  /// Back to the freshly constructed state (all rotors at thrust_min).
  void reset() noexcept {
    thrust_N_.setConstant(p_.thrust_min_N);
    last_valid_ = true;
  }

  /// Advance by dt_s with the command held constant (exact ZOH). Returns the new thrusts.
  const Vector& step(const Vector& thrust_cmd_N, Scalar dt_s) noexcept {
    last_valid_ = true;
    if (!is_finite(dt_s) || !(dt_s > Scalar(0))) {
      last_valid_ = false;
      return thrust_N_;
    }
    const Scalar a_up = first_order_zoh_gain(dt_s, p_.tau_up_s);
    const Scalar a_down = first_order_zoh_gain(dt_s, p_.tau_down_s);
    for (int i = 0; i < M; ++i) {
      const Scalar c = thrust_cmd_N(i);
      if (!is_finite(c)) {
        last_valid_ = false;  // hold this rotor
        continue;
      }
      const Scalar target = clamp_finite(c, p_.thrust_min_N, p_.thrust_max_N);
      const Scalar a = target >= thrust_N_(i) ? a_up : a_down;
      thrust_N_(i) += a * (target - thrust_N_(i));
    }
    return thrust_N_;
  }

  /// Current rotor thrusts [N], always finite and within [thrust_min_N, thrust_max_N].
  const Vector& thrust_N() const noexcept { return thrust_N_; }
  /// The parameters given at construction.
  const MotorModelParams<Scalar>& params() const noexcept { return p_; }
  /// False when the last step() met a non-finite command or a bad dt (state held).
  bool last_step_valid() const noexcept { return last_valid_; }

 private:
  MotorModelParams<Scalar> p_;
  Vector thrust_N_;
  bool last_valid_ = true;
};

/// The applied-torque model an incremental controller or a delay-based estimator pairs with its
/// measured acceleration: M channels, each a first-order lag x' = (u - x) / tau with the command
/// u held over the period (tau = 0: pass-through). step(u, dt) advances the state exactly (ZOH)
/// and returns the MEAN of x over the period, which is what pairs with a backward-differenced
/// rate (itself a mean acceleration):
///   x1 = u + (x0 - u) e^{-dt/tau},  mean = u + (x0 - u) (tau / dt) (1 - e^{-dt/tau}).
/// The exponentials are recomputed only when dt changes. No heap, no exceptions.
template <typename Scalar, int M>
class FirstOrderLagModel {
 public:
  /// One value per channel, in the units of the command u.
  using Vector = Eigen::Matrix<Scalar, M, 1>;

  /// Time constants per channel [s]; non-positive means pass-through.
  void set_time_constants(const Vector& tau_s) noexcept {
    tau_s_ = tau_s;
    gain_dt_s_ = Scalar(-1);
  }
  /// State and mean set to x (zero by default).
  void reset(const Vector& x = Vector::Zero()) noexcept {
    state_ = x;
    mean_ = x;
  }
  /// Advance one period with command u; returns the period mean.
  const Vector& step(const Vector& u, Scalar dt_s) noexcept {
    if (dt_s != gain_dt_s_) {
      gain_dt_s_ = dt_s;
      for (int i = 0; i < M; ++i) {
        const Scalar tau = tau_s_(i);
        const Scalar a = tau > Scalar(0) ? first_order_zoh_gain(dt_s, tau) : Scalar(1);
        gain_end_(i) = a;
        gain_mean_(i) = tau > Scalar(0) ? a * tau / dt_s : Scalar(0);
      }
    }
    for (int i = 0; i < M; ++i) {
      if (tau_s_(i) > Scalar(0)) {
        const Scalar x0 = state_(i);
        mean_(i) = u(i) + (x0 - u(i)) * gain_mean_(i);
        state_(i) = x0 + gain_end_(i) * (u(i) - x0);
      } else {
        mean_(i) = u(i);
        state_(i) = u(i);
      }
    }
    return mean_;
  }
  const Vector& mean() const noexcept { return mean_; }    ///< mean over the last period
  const Vector& state() const noexcept { return state_; }  ///< state at the end of it

 private:
  Vector tau_s_ = Vector::Zero();
  Vector state_ = Vector::Zero();
  Vector mean_ = Vector::Zero();
  Vector gain_end_ = Vector::Ones();
  Vector gain_mean_ = Vector::Zero();
  Scalar gain_dt_s_ = Scalar(-1);
};

using FirstOrderMotorsf = FirstOrderMotors<float, 4>;
using FirstOrderMotorsd = FirstOrderMotors<double, 4>;

}  // namespace aeromanip
