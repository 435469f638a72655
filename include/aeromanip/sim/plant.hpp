#pragma once
// The simulated aerial manipulator: multibody dynamics (sim/multibody.hpp) driven by four rotors
// with a first-order thrust lag (control/motor_model.hpp), XM430-class joint actuators with torque
// limits and torque-speed droop, passive joint stiffness/damping, soft joint end stops
// (sim/actuators.hpp), gravity, optional wind force/torque (a mean plus an Ornstein-Uhlenbeck
// gust), a payload grasped/released at the end effector, and domain randomisation at reset
// (sim/randomization.hpp). Everything is read from PlatformParams (kinematics/platform.hpp).
//
// Timing: step() is one inner-loop period control_dt_s (1/300 s, the paper's rotor-command rate)
// with the commands held (zero-order hold), split into physics_substeps equal physics steps. Per
// physics step the motors advance first (exact ZOH), then the dynamics.
//
// Integrators (docs/simulation.md measures their energy drift):
//  - kSemiImplicitEuler: MuJoCo's "Euler": qacc = (M + h D)^-1 (tau - bias), D = joint damping
//    (implicit damping), v += h qacc, then positions with the NEW velocity: p += h v_WB,
//    q_WB <- q_WB * exp(h omega_B) (body-frame increment), q += h q_dot;
//  - kRk4: classic Runge-Kutta 4 on (x, v) with stage positions integrated on the manifold from
//    the start state (as MuJoCo's mj_RungeKutta), explicit damping; the actuation (rotor wrench
//    force and moment in {W}, joint actuators, end stops, wind) is held over the step as MuJoCo
//    holds xfrc_applied/qfrc_applied, the passive springs/dampers and gravity are stage-evaluated.
//    Averaging body rates and applying q0 exp(h omega_bar) is only second order in the attitude
//    (the rates do not commute), which the energy-drift test shows;
//  - kRk4Lie: the same tableau in the Lie algebra (Runge-Kutta-Munthe-Kaas): the attitude is
//    q0 exp(theta), theta' = J_r^-1(theta) omega_B, so all stages and the update are fourth order.
//
// Bad input: a non-finite rotor or joint command is replaced by the last good command and the
// step returns kInputRejected; if the state becomes non-finite the step is undone and returns
// kStateRejected (the state never holds NaN); set_state() refuses a non-finite state. A
// physically invalid configuration is found by PlantParams::validate() (a message naming the
// problem) and the constructor asserts it; check validate() at init time.
// No heap, exceptions or clocks in reset()/step()/grasp()/release().
//
// Calling convention (as sim/multibody.hpp): const member functions only read. The compute_*()
// functions evaluate the dynamics at a state into the plant's workspace (data(), a
// MultibodyData) and so are non-const; those returning a reference return a workspace field,
// valid until the next compute_*() or step().

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/core/config.hpp"
#include "aeromanip/geometry/se3.hpp"
#include "aeromanip/geometry/so3.hpp"
#include "aeromanip/kinematics/forward_kinematics.hpp"
#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/sim/actuators.hpp"
#include "aeromanip/sim/multibody.hpp"
#include "aeromanip/sim/random.hpp"
#include "aeromanip/sim/randomization.hpp"
#include "aeromanip/sim/state.hpp"

namespace aeromanip {
namespace sim {

enum class Integrator : std::uint8_t {
  kSemiImplicitEuler = 0,  ///< MuJoCo "Euler" (implicit joint damping), first order
  kRk4 = 1,                ///< MuJoCo "RK4" (mj_RungeKutta): second order on the attitude
  kRk4Lie = 2,             ///< Runge-Kutta-Munthe-Kaas 4: fourth order on SO(3) too
};

enum class StepStatus : std::uint8_t {
  kOk = 0,
  kInputRejected = 1,  ///< non-finite command replaced by the last good one
  kStateRejected = 2,  ///< the step produced a non-finite state and was undone
};

/// A payload sphere of uniform density, centre at offset_E in {E}.
template <typename Scalar>
inline LinkInertia<Scalar> sphere_payload(
    Scalar mass_kg, Scalar radius_m, const Vector3<Scalar>& offset_E = Vector3<Scalar>::Zero()) {
  LinkInertia<Scalar> p;
  p.mass_kg = mass_kg;
  p.com_m = offset_E;
  p.inertia_com_kgm2 = (Scalar(0.4) * mass_kg * radius_m * radius_m) * Matrix3<Scalar>::Identity();
  return p;
}

/// Wind: constant mean force (in {W}, at the base origin) and moment (in {B}), plus an
/// Ornstein-Uhlenbeck gust on the force with standard deviation gust_std_N and correlation
/// time gust_tau_s (0 std = no gust).
template <typename Scalar>
struct WindParams {
  Vector3<Scalar> mean_force_W =
      Vector3<Scalar>::Zero();  ///< mean force in {W} at the base origin [N]
  Vector3<Scalar> mean_moment_B = Vector3<Scalar>::Zero();  ///< mean moment in {B} [N m]
  Scalar gust_std_N = Scalar(0);  ///< gust standard deviation per axis (0: no gust)
  Scalar gust_tau_s = Scalar(1);  ///< gust correlation time
  /// Everything finite, gust std >= 0, correlation time > 0.
  bool valid() const {
    return mean_force_W.allFinite() && mean_moment_B.allFinite() && is_finite(gust_std_N) &&
           gust_std_N >= Scalar(0) && is_finite(gust_tau_s) && gust_tau_s > Scalar(0);
  }
};

namespace detail {
template <typename Scalar, int N>
inline PlatformParams<Scalar, N> default_platform_or_empty() {
  if constexpr (N == 3) {
    return default_platform<Scalar>();
  } else {
    return PlatformParams<Scalar, N>();  // no default for other arms: fill before use
  }
}
}  // namespace detail

/// Everything the plant is built from: the platform, integration, payload, end stops, wind and
/// randomisation.
template <typename Scalar, int N = 3>
struct PlantParams {
  PlatformParams<Scalar, N> platform =
      detail::default_platform_or_empty<Scalar, N>();          ///< the nominal platform
  Integrator integrator = Integrator::kSemiImplicitEuler;      ///< integration scheme
  Scalar control_dt_s = Scalar(1) / Scalar(300);               ///< one step() (commands held)
  int physics_substeps = 4;                                    ///< physics steps per step()
  Scalar payload_radius_m = Scalar(0.03);                      ///< payload sphere radius
  Vector3<Scalar> payload_offset_E = Vector3<Scalar>::Zero();  ///< payload centre in {E}
  Scalar joint_stop_stiffness_Nm_per_rad =
      Scalar(20);  ///< soft end-stop stiffness beyond the limits
  Scalar joint_stop_damping_Nms_per_rad = Scalar(0.2);  ///< soft end-stop damping beyond the limits
  WindParams<Scalar> wind;                              ///< wind model
  RandomizationParams<Scalar> randomization;            ///< what reset(seed) randomises

  /// nullptr when usable, otherwise a message naming the first problem found.
  const char* validate() const {
    if (!platform.valid())
      return "platform invalid (mass, inertia, rotor, actuator or arm parameters)";
    const auto pos = [](Scalar x) { return is_finite(x) && x > Scalar(0); };
    if (const char* why = link_length_problem(platform.arm)) return why;
    if (!pos(control_dt_s)) return "control_dt_s must be positive";
    if (physics_substeps < 1 || physics_substeps > 1000) return "physics_substeps out of [1, 1000]";
    if (!pos(payload_radius_m) || !payload_offset_E.allFinite()) return "payload geometry invalid";
    if (!is_finite(joint_stop_stiffness_Nm_per_rad) ||
        joint_stop_stiffness_Nm_per_rad < Scalar(0) || !is_finite(joint_stop_damping_Nms_per_rad) ||
        joint_stop_damping_Nms_per_rad < Scalar(0))
      return "joint stop parameters invalid";
    if (!wind.valid()) return "wind parameters invalid";
    return randomization.validate();
  }
};

/// The simulated aerial manipulator (see the header comment).
template <typename Scalar, int N = 3>
class Plant {
 public:
  static constexpr int kJoints = N;                  ///< number of arm joints
  static constexpr int kNv = 6 + N;                  ///< velocity dimension nv
  using JointVector = Eigen::Matrix<Scalar, N, 1>;   ///< N x 1
  using ThrustVector = Eigen::Matrix<Scalar, 4, 1>;  ///< four rotor thrusts [N]
  using VectorNv = Eigen::Matrix<Scalar, kNv, 1>;    ///< nv x 1
  using MatrixNv = Eigen::Matrix<Scalar, kNv, kNv>;  ///< nv x nv
  using State = PlantState<Scalar, N>;               ///< the simulated state

  /// params.validate() must be nullptr (asserted): check it at init time.
  explicit Plant(const PlantParams<Scalar, N>& params)
      : params_(params), motors_(motor_params_from_platform(params.platform)) {
    AEROMANIP_ASSERT(params.validate() == nullptr);
    RandomizationSample<Scalar, N> nominal;
    nominal.stiffness_scale.fill(Scalar(1));
    nominal.damping_scale.fill(Scalar(1));
    nominal.initial.p_WB = params.randomization.position_centre_m;
    apply_sample(nominal);
  }

  /// Randomised reset (the paper's domain randomisation; nominal if randomization.enabled is
  /// false): rebuilds the model, draws the initial state, motors at hover-share thrust.
  void reset(std::uint64_t seed) noexcept {
    rng_.seed_with(seed);
    std::array<Scalar, static_cast<std::size_t>(N)> lo, hi;
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
      lo[i] = params_.platform.arm.joints[i].lower_rad;
      hi[i] = params_.platform.arm.joints[i].upper_rad;
    }
    apply_sample(sample_randomization<Scalar, N>(params_.randomization, lo, hi, rng_));
  }

  /// Nominal model (no randomisation, payload as given) and an explicit state.
  bool reset_nominal(const State& s, Scalar payload_mass_kg = Scalar(0)) noexcept {
    RandomizationSample<Scalar, N> nominal;
    nominal.stiffness_scale.fill(Scalar(1));
    nominal.damping_scale.fill(Scalar(1));
    nominal.payload_attached = payload_mass_kg > Scalar(0);
    nominal.payload_mass_kg = payload_mass_kg;
    nominal.initial = s;
    if (!s.finite()) nominal.initial = State();
    apply_sample(nominal);
    return s.finite();
  }

  /// Overwrite the state (model unchanged). Non-finite state: refused, returns false.
  bool set_state(const State& s) noexcept {
    if (!s.finite()) return false;
    x_ = s;
    x_.q_WB.normalize();
    return true;
  }

  /// One control period with commands held: rotor thrust commands [N] and joint torque
  /// commands [Nm].
  template <typename DT, typename DQ>
  StepStatus step(const Eigen::MatrixBase<DT>& rotor_thrust_cmd_N,
                  const Eigen::MatrixBase<DQ>& joint_torque_cmd_Nm) noexcept {
    StepStatus status = StepStatus::kOk;
    if (rotor_thrust_cmd_N.allFinite()) {
      last_thrust_cmd_ = rotor_thrust_cmd_N;
    } else {
      status = StepStatus::kInputRejected;
    }
    if (joint_torque_cmd_Nm.allFinite()) {
      last_torque_cmd_ = joint_torque_cmd_Nm;
    } else {
      status = StepStatus::kInputRejected;
    }
    update_wind(params_.control_dt_s);
    const State start = x_;
    const ThrustVector start_thrust = motors_.thrust_N();
    const Scalar h = params_.control_dt_s / static_cast<Scalar>(params_.physics_substeps);
    for (int k = 0; k < params_.physics_substeps; ++k) {
      advance(h);
      if (!x_.finite()) {
        // Undo the whole control period: the state stays at its last finite value (the caller
        // should reset an environment that keeps reporting this).
        x_ = start;
        motors_.reset(start_thrust);
        return StepStatus::kStateRejected;
      }
    }
    t_s_ += params_.control_dt_s;
    return status;
  }

  /// One physics step of length h_s with the held commands (the motors advance first); undone
  /// (kStateRejected) when it produces a non-finite state.
  StepStatus physics_step(Scalar h_s) noexcept {
    const State saved = x_;
    const ThrustVector saved_thrust = motors_.thrust_N();
    advance(h_s);
    if (!x_.finite()) {
      x_ = saved;
      motors_.reset(saved_thrust);
      return StepStatus::kStateRejected;
    }
    return StepStatus::kOk;
  }

  /// Attach a payload rigidly at the end effector (inertia given in {E}); replaces any payload.
  /// Refused (false) when the inertia is not physically valid.
  bool grasp(const LinkInertia<Scalar>& payload_E) noexcept {
    if (!payload_E.valid()) return false;
    model_.payload = payload_E;
    model_.payload_attached = true;
    model_.finalize();
    return true;
  }
  /// Attach a uniform sphere of the configured radius and offset.
  bool grasp(Scalar mass_kg) noexcept {
    if (!is_finite(mass_kg) || !(mass_kg > Scalar(0))) return false;
    return grasp(sphere_payload(mass_kg, params_.payload_radius_m, params_.payload_offset_E));
  }
  /// Drop the payload (it leaves the system).
  void release() noexcept {
    model_.payload_attached = false;
    model_.finalize();
  }
  /// True while a payload is attached.
  bool holding_payload() const noexcept { return model_.payload_attached; }

  /// Set the motor state (thrusts clamped to the motor limits) and the held command to it.
  void set_rotor_thrust(const ThrustVector& thrust_N) noexcept {
    motors_.reset(thrust_N);
    last_thrust_cmd_ = motors_.thrust_N();
  }

  /// Override the wind mean (gust process unchanged). Non-finite input refused.
  bool set_wind(const Vector3<Scalar>& force_W, const Vector3<Scalar>& moment_B) noexcept {
    if (!force_W.allFinite() || !moment_B.allFinite()) return false;
    params_.wind.mean_force_W = force_W;
    params_.wind.mean_moment_B = moment_B;
    return true;
  }

  // ---- read-out ---------------------------------------------------------------------------
  /// The current state.
  const State& state() const noexcept { return x_; }
  /// Simulated time since the last reset [s].
  Scalar time_s() const noexcept { return t_s_; }
  /// Thrust the motors deliver now [N].
  const ThrustVector& rotor_thrust_N() const noexcept { return motors_.thrust_N(); }
  /// Joint torques the actuators delivered in the last evaluation [Nm].
  const JointVector& joint_torque_Nm() const noexcept { return applied_joint_torque_; }
  /// The held rotor thrust command [N].
  const ThrustVector& last_thrust_cmd() const noexcept { return last_thrust_cmd_; }
  /// The held joint torque command [Nm].
  const JointVector& last_torque_cmd() const noexcept { return last_torque_cmd_; }
  /// The multibody model (randomised, with the payload).
  const MultibodyModel<Scalar, N>& model() const noexcept { return model_; }
  /// Workspace of the last compute_*() or step() (see the calling convention above).
  const MultibodyData<Scalar, N>& data() const noexcept { return data_; }
  /// The randomised platform of this episode.
  const PlatformParams<Scalar, N>& platform() const noexcept { return platform_; }
  /// The parameters (nominal platform).
  const PlantParams<Scalar, N>& params() const noexcept { return params_; }
  /// The draw of the last reset.
  const RandomizationSample<Scalar, N>& sample() const noexcept { return sample_; }
  /// Wind force of the current step, mean + gust, in {W} [N].
  const Vector3<Scalar>& wind_force_W() const noexcept { return wind_force_W_; }
  /// The randomised motor model.
  const MotorModelParams<Scalar>& motor_params() const noexcept { return motors_.params(); }

  // The state is finite by construction (set_state() refuses, step() undoes non-finite
  // states), so compute_kinematics() cannot refuse it below; were it to, the results are NaN.

  /// M(q) at the current state, nv x nv: writes data().M and returns it.
  const MatrixNv& compute_mass_matrix() noexcept {
    if (compute_kinematics(model_, data_, x_.q_WB, x_.q))
      crba(data_);
    else
      data_.M.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return data_.M;
  }
  /// h(q, v) = C(q, v) v + g(q) at the current state, nv x 1: writes data().bias and returns it.
  const VectorNv& compute_bias() noexcept {
    if (compute_kinematics(model_, data_, x_.q_WB, x_.q))
      bias_forces(model_, data_, velocity_vector(x_));
    else
      data_.bias.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return data_.bias;
  }
  /// Mechanical energy [J] at the current state: kinetic + gravity + joint springs (stops and
  /// actuation excluded). Writes data().M.
  Scalar compute_energy() noexcept {
    compute_mass_matrix();
    Scalar e =
        kinetic_energy(data_, velocity_vector(x_)) + gravity_potential(model_, data_, x_.p_WB);
    for (int i = 0; i < N; ++i) e += Scalar(0.5) * stiffness_(i) * x_.q(i) * x_.q(i);
    return e;
  }
  /// Base pose T_WB.
  SE3<Scalar> base_pose() const { return SE3<Scalar>(x_.q_WB, x_.p_WB); }
  /// Gripper frame {E} in {W} (kinematics of the randomised arm).
  SE3<Scalar> end_effector_pose() const {
    return forward_kinematics(model_.arm, base_pose(), x_.q).T_WE;
  }
  /// Randomised passive joint stiffness [Nm/rad].
  const JointVector& joint_stiffness() const noexcept { return stiffness_; }
  /// Randomised passive joint damping [Nms/rad].
  const JointVector& joint_damping() const noexcept { return damping_; }

  /// Generalised velocity (v_WB, omega_B, q_dot) of a state.
  static VectorNv velocity_vector(const State& s) noexcept {
    VectorNv v;
    v << s.v_WB, s.omega_B, s.q_dot;
    return v;
  }
  /// Write a generalised velocity (v_WB, omega_B, q_dot) into a state.
  static void set_velocity(State& s, const VectorNv& v) noexcept {
    s.v_WB = v.template segment<3>(0);
    s.omega_B = v.template segment<3>(3);
    s.q_dot = v.template segment<N>(6);
  }
  /// out = in (+) h v on the configuration manifold (p += h v_WB, q_WB *= exp(h omega_B),
  /// q += h q_dot); velocities of out are left untouched. out may alias in.
  static void integrate_position(State& out, const State& in, const VectorNv& v,
                                 Scalar h) noexcept {
    out.p_WB = in.p_WB + h * v.template segment<3>(0);
    const Quaternion<Scalar> dq = so3_exp_quat(Vector3<Scalar>(h * v.template segment<3>(3)));
    out.q_WB = (in.q_WB * dq).normalized();
    out.q = in.q + h * v.template segment<N>(6);
  }

  /// Generalised forces of the actuators (rotor wrench, joint actuators with limits/droop),
  /// the soft end stops and the wind at state s, in multibody coordinates; reads data().R_WB,
  /// which must be that of s (compute_kinematics). Also records the delivered joint torques.
  VectorNv compute_actuation_forces(const State& s) noexcept {
    const auto& p = platform_;
    const Wrench<Scalar> w = rotor_wrench_B(p, motors_.thrust_N());
    VectorNv tau;
    tau.template segment<3>(0) = data_.R_WB * w.force + wind_force_W_;
    tau.template segment<3>(3) = w.moment + params_.wind.mean_moment_B;
    for (int i = 0; i < N; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Scalar qd = s.q_dot(i);
      const Scalar act = joint_actuator_torque(p.joint_actuators[k], last_torque_cmd_(i), qd);
      applied_joint_torque_(i) = act;
      const auto& j = model_.arm.joints[k];
      tau(6 + i) = act + joint_limit_torque(s.q(i), qd, j.lower_rad, j.upper_rad,
                                            params_.joint_stop_stiffness_Nm_per_rad,
                                            params_.joint_stop_damping_Nms_per_rad);
    }
    return tau;
  }

  /// qacc at state s: (M + implicit_h D)^-1 (actuation + passive - h), passive = -K q - D q_dot.
  /// held_actuation: generalised actuation held over an RK4 step (nullptr: evaluated at s).
  /// held_moment_W: with held_actuation, the base moment held in {W} (as MuJoCo's xfrc_applied).
  /// Writes data().M (with the implicit damping added), bias and L. NaN when s is not finite or
  /// M + implicit_h D is not positive definite.
  VectorNv compute_acceleration(const State& s, Scalar implicit_h,
                                const VectorNv* held_actuation = nullptr,
                                const Vector3<Scalar>* held_moment_W = nullptr) noexcept {
    if (!compute_kinematics(model_, data_, s.q_WB, s.q))
      return VectorNv::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    crba(data_);
    const VectorNv v = velocity_vector(s);
    bias_forces(model_, data_, v);
    VectorNv rhs = (held_actuation ? *held_actuation : compute_actuation_forces(s)) - data_.bias;
    if (held_actuation && held_moment_W)
      rhs.template segment<3>(3) =
          data_.R_WB.transpose() * *held_moment_W - data_.bias.template segment<3>(3);
    for (int i = 0; i < N; ++i) {
      rhs(6 + i) -= stiffness_(i) * s.q(i) + damping_(i) * s.q_dot(i);
      data_.M(6 + i, 6 + i) += implicit_h * damping_(i);
    }
    VectorNv qacc = VectorNv::Zero();
    if (!cholesky_solve(data_.M, data_.L, rhs, qacc))
      qacc.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
    return qacc;  // NaN makes the step roll back with kStateRejected
  }

 private:
  void advance(Scalar h_s) noexcept {
    motors_.step(last_thrust_cmd_, h_s);
    if (params_.integrator == Integrator::kSemiImplicitEuler) {
      const VectorNv qacc = compute_acceleration(x_, h_s);
      const VectorNv v = velocity_vector(x_) + h_s * qacc;
      set_velocity(x_, v);
      integrate_position(x_, x_, v, h_s);
    } else {
      rk4(h_s, params_.integrator == Integrator::kRk4Lie);
    }
  }

  // Actuation (rotor force and moment in {W}, joint actuators, end stops) is held at its
  // start-of-step value over the four stages, as MuJoCo holds xfrc_applied/qfrc_applied; gravity,
  // bias and the passive springs/dampers are evaluated at every stage.
  void rk4(Scalar h, bool lie) noexcept {
    const State x0 = x_;
    const VectorNv v1 = velocity_vector(x0);
    if (!compute_kinematics(model_, data_, x0.q_WB, x0.q)) {
      // Not reached while x_ stays finite; a NaN state makes the caller roll the step back.
      set_velocity(x_, VectorNv::Constant(std::numeric_limits<Scalar>::quiet_NaN()));
      return;
    }
    const VectorNv act = compute_actuation_forces(x0);
    const Vector3<Scalar> moment_W = data_.R_WB * act.template segment<3>(3);
    // Stage position increments: k = v with the attitude part mapped through J_r^-1(theta)
    // (lie) or taken as is (MuJoCo's scheme).
    const auto stage = [&](State& xs, const VectorNv& k_prev, Scalar c, const VectorNv& vs,
                           VectorNv& k_out) {
      integrate_position(xs, x0, k_prev, c * h);
      set_velocity(xs, vs);
      k_out = vs;
      if (lie) {
        const Vector3<Scalar> theta = c * h * k_prev.template segment<3>(3);
        k_out.template segment<3>(3) =
            so3_right_jacobian_inverse(theta) * vs.template segment<3>(3);
      }
    };
    const VectorNv k1 = v1;
    const VectorNv a1 = compute_acceleration(x0, Scalar(0), &act, &moment_W);
    State x2 = x0, x3 = x0, x4 = x0;
    VectorNv k2, k3, k4;
    stage(x2, k1, Scalar(0.5), VectorNv(v1 + Scalar(0.5) * h * a1), k2);
    const VectorNv a2 = compute_acceleration(x2, Scalar(0), &act, &moment_W);
    stage(x3, k2, Scalar(0.5), VectorNv(v1 + Scalar(0.5) * h * a2), k3);
    const VectorNv a3 = compute_acceleration(x3, Scalar(0), &act, &moment_W);
    stage(x4, k3, Scalar(1), VectorNv(v1 + h * a3), k4);
    const VectorNv a4 = compute_acceleration(x4, Scalar(0), &act, &moment_W);
    const Scalar c = h / Scalar(6);
    const VectorNv kbar = (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4) / Scalar(6);
    integrate_position(x_, x0, kbar, h);
    set_velocity(x_, VectorNv(v1 + c * (a1 + Scalar(2) * a2 + Scalar(2) * a3 + a4)));
  }

  void update_wind(Scalar dt) noexcept {
    const auto& w = params_.wind;
    if (w.gust_std_N > Scalar(0)) {
      using std::exp;
      using std::sqrt;
      const Scalar a = exp(-dt / w.gust_tau_s);
      const Scalar b = w.gust_std_N * sqrt(Scalar(1) - a * a);
      for (int k = 0; k < 3; ++k) gust_W_(k) = a * gust_W_(k) + b * rng_.template normal<Scalar>();
    }
    wind_force_W_ = w.mean_force_W + gust_W_;
  }

  void apply_sample(const RandomizationSample<Scalar, N>& s) noexcept {
    sample_ = s;
    platform_ = params_.platform;
    platform_.arm = params_.platform.arm.scaled(s.link_length_scale);
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) {
      const auto& a = params_.platform.joint_actuators[i];
      stiffness_(static_cast<Eigen::Index>(i)) = a.stiffness_Nm_per_rad * s.stiffness_scale[i];
      damping_(static_cast<Eigen::Index>(i)) = a.damping_Nms_per_rad * s.damping_scale[i];
      platform_.joint_actuators[i].stiffness_Nm_per_rad = stiffness_(static_cast<Eigen::Index>(i));
      platform_.joint_actuators[i].damping_Nms_per_rad = damping_(static_cast<Eigen::Index>(i));
    }
    platform_.rotor.tau_up_s *= s.motor_tau_scale;
    platform_.rotor.tau_down_s *= s.motor_tau_scale;
    model_.base.mass_kg = platform_.base.mass_kg;
    model_.base.com_m.setZero();
    model_.base.inertia_com_kgm2 = platform_.base.inertia_kgm2;
    model_.arm = platform_.arm;
    model_.payload_attached = s.payload_attached && s.payload_mass_kg > Scalar(0);
    model_.payload = sphere_payload(s.payload_mass_kg > Scalar(0) ? s.payload_mass_kg : Scalar(1),
                                    params_.payload_radius_m, params_.payload_offset_E);
    model_.finalize();
    MotorModelParams<Scalar> mp = motor_params_from_platform(platform_);
    const Scalar t_omega = platform_.rotor.kT_N_per_rad2_s2 * platform_.rotor.omega_max_rad_s *
                           platform_.rotor.omega_max_rad_s;
    if (t_omega < mp.thrust_max_N && t_omega > mp.thrust_min_N) mp.thrust_max_N = t_omega;
    motors_ = FirstOrderMotors<Scalar, 4>(mp);
    // Motors at the hover share of the total weight so a reset does not start in free fall.
    const Scalar hover = model_.total_mass_kg() * kGravity<Scalar> / Scalar(4);
    motors_.reset(ThrustVector::Constant(hover));
    last_thrust_cmd_ = ThrustVector::Constant(hover);
    last_torque_cmd_.setZero();
    applied_joint_torque_.setZero();
    gust_W_.setZero();
    wind_force_W_ = params_.wind.mean_force_W;
    x_ = s.initial;
    x_.q_WB.normalize();
    t_s_ = Scalar(0);
  }

  PlantParams<Scalar, N> params_;
  PlatformParams<Scalar, N> platform_;  ///< randomised copy
  MultibodyModel<Scalar, N> model_;
  MultibodyData<Scalar, N> data_;
  FirstOrderMotors<Scalar, 4> motors_;
  RandomizationSample<Scalar, N> sample_;
  JointVector stiffness_ = JointVector::Zero();
  JointVector damping_ = JointVector::Zero();
  ThrustVector last_thrust_cmd_ = ThrustVector::Zero();
  JointVector last_torque_cmd_ = JointVector::Zero();
  JointVector applied_joint_torque_ = JointVector::Zero();
  Vector3<Scalar> gust_W_ = Vector3<Scalar>::Zero();
  Vector3<Scalar> wind_force_W_ = Vector3<Scalar>::Zero();
  State x_;
  Scalar t_s_ = Scalar(0);
  Rng rng_;
};

using Plantf = Plant<float, 3>;
using Plantd = Plant<double, 3>;

}  // namespace sim
}  // namespace aeromanip
