#pragma once
// The paper's reach task as a batched training environment (the concept of learning/ppo.hpp),
// run in exactly the deployed loop. Each of the E environments holds
//   sim::Environment (plant + sensors, domain-randomised at every episode start),
//   FlightController<InnerLoop, ExternalPolicy> with FlightController::default_params(platform),
//   the goal pose, the reward history (policy/reward.hpp's RewardTracker) and an episode counter.
//
// reset(seed, obs): every environment starts an episode (below) from its own generator
// (std::mt19937_64), seeded with the e-th draw of sim::Rng(seed); obs receives the first
// observations. Episode start: Environment::reset(s) with s drawn from the environment's generator
// (plant randomisation and sensor seed), a goal from sample_goal(params.goal) (roll, pitch U[-pi/6,
// pi/6], yaw U[-pi, pi] as the paper; the position box of GoalSamplingParams, which surrounds the
// plant's initial-position box), arm() of the controller, reset of the reward history.
// step(actions, out), per environment, with the column of `actions` (A = 10, in [-1, 1]) as the
// raw action:
//   policy_divisor() inner ticks (3 at 100 Hz over 300 Hz), each:
//     measurement_from_readings(sensors) -> step_with_action(m, raw) -> Environment::step(rotor
//     thrusts, joint torques); the raw action is taken on the first (policy) tick, exactly as in
//     the deployed loop;
//   reward: compute_reward through RewardTracker::update on make_reward_input(the episode's
//     randomised arm model, the TRUE plant state, goal, the controller's decoded action); the
//     reward is the privileged truth, the observation is what the sensors give;
//   termination: check_termination(steps taken, end-effector-goal distance): too far (> 5.5 m) or
//     a non-finite distance or a plant step that produced a non-finite state (kStateRejected)
//     -> terminated; 500 policy steps -> truncated (and not terminated);
//   an environment whose episode ended starts the next one; out.obs is then its first
//   observation; otherwise (after moving the goal, when goals move: goal_speed_max_m_s > 0, not
//   the paper's task) FlightController::policy_observation(measurement_from_readings(sensors),
//   goal) (FlightController::observe unless the goal trim is enabled).
// An observation the controller calls invalid (unusable measurement) is written as zeros.
// privileged_observation(out), for an asymmetric critic (PpoConfig::privileged_size =
// kPrivilegedSize): per environment the current episode's domain-randomisation draw, which the
// policy cannot observe (rows: payload mass in the gripper [kg], 0 without a payload; link-length
// factor; motor time-constant factor; the joints' stiffness factors; their damping factors).
// Success bookkeeping: an episode that reaches the time limit is a success when the mean
// end-effector position error over its last second of policy steps is below
// success_position_m and the mean orientation error below success_angle_rad (the evaluation's
// criterion); terminated episodes are failures.
// Threads: the environments are independent and each touches only its own state and its own
// columns of the outputs, so step() runs them in blocks on a sim::BatchStepper (threads >= 1);
// the result is bit-identical whatever the thread count.
// TRAINING SIDE: init allocates; step() and reset() do not allocate, throw or read a clock.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "aeromanip/kinematics/platform.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/policy/observation.hpp"
#include "aeromanip/policy/reward.hpp"
#include "aeromanip/sim/batch.hpp"
#include "aeromanip/sim/environment.hpp"
#include "aeromanip/sim/flight_measurement.hpp"
#include "aeromanip/sim/random.hpp"

namespace aeromanip {
namespace learning {

/// Everything the reach task is configured with.
template <typename Scalar>
struct ReachTaskParams {
  sim::PlantParams<Scalar, 3> plant;  ///< platform, randomisation (on by default)
  sim::SensorParams<Scalar> sensors;  ///< the sensors the observation is built from
  RewardParams<Scalar> reward;        ///< coefficients, 500 steps, 5.5 m
  GoalSamplingParams<Scalar> goal;    ///< the paper's orientation ranges, our position box
  /// Policy steps per second; inner_rate_Hz must be a multiple.
  Scalar policy_rate_Hz = Scalar(100);
  Scalar inner_rate_Hz = Scalar(300);  ///< must equal 1 / plant.control_dt_s
  int threads = 1;                     ///< step() threads (the caller's included)
  /// Success: mean end-effector position error over the final window below this [m].
  Scalar success_position_m = Scalar(0.05);
  /// Success: mean orientation error over the final window below this [rad].
  Scalar success_angle_rad = Scalar(10) * kPi<Scalar> / Scalar(180);
  Scalar success_window_s = Scalar(1);  ///< averaged over the episode's last second
  /// reset() starts every environment's first episode at a random step in [0, 500): the time
  /// limits of the E environments are then spread over the episode instead of falling on the
  /// same step, so each rollout batch mixes all phases of an episode (Isaac Gym tasks draw
  /// their initial progress counters the same way). These shortened first episodes are not
  /// counted by take_episode_counts(). Off for evaluation.
  bool stagger_first_episodes = false;
  /// Moving goals (not the paper's task, which has static goals; 0 keeps them static and the
  /// task bit for bit as without this setting): each episode's goal then moves horizontally at a
  /// constant speed drawn from U[0, goal_speed_max_m_s] in a uniformly drawn direction, its
  /// orientation fixed, reflected at the walls of the goal box (GoalSamplingParams). [m/s], >= 0.
  Scalar goal_speed_max_m_s = Scalar(0);
  /// Turning moving goals (needs goal_speed_max_m_s > 0; 0 keeps the paths straight and the
  /// task bit for bit as without this setting): each episode's goal velocity then turns at a
  /// constant rate drawn from U[-goal_turn_rate_max_rad_s, +goal_turn_rate_max_rad_s] about the
  /// vertical, its speed kept, so the goal runs on circles of radius speed / rate between wall
  /// reflections. [rad/s], >= 0.
  Scalar goal_turn_rate_max_rad_s = Scalar(0);
  /// The flight controllers' goal trim (pipeline/goal_trim.hpp; disabled by default: the
  /// paper's controller). Enabled, each environment's policy is given its trimmed goal, while
  /// reward, termination and success stay against the true goal.
  GoalTrimParams<Scalar> goal_trim;
  /// The flight controllers' heading frame (pipeline/heading_frame.hpp; disabled by default:
  /// the paper's world-frame observation and action).
  HeadingFrameParams<Scalar> heading_frame;
  /// The controllers' kinematics know each episode's drawn arm (a calibrated arm: the
  /// observation's end effector is then the true gripper, up to the sensors). false (default):
  /// they use the nominal arm while the plant's links are scaled by the randomisation, so the
  /// policy cannot see up to (s - 1) |p_BE| of its error.
  bool controller_knows_arm = false;
  /// Half-width R of the yaw action: the policy's psi_d covers [-R, R] of its frame. The
  /// paper's range is the full turn (R = pi, the default: the controller's action ranges are
  /// then default_action_params' bit for bit). Both ends of the full turn are the same heading,
  /// so a Gaussian policy can command +-pi exactly by pushing its yaw noise past the clip (its
  /// yaw standard deviation then grows without bound while its mean, which only the
  /// deterministic policy flies, drifts). A narrower range (R < pi) has two distinct ends; it
  /// needs the heading frame, where every goal has the same heading (choose that heading so the
  /// yaw the policy needs lies mid-range).
  Scalar yaw_action_range_rad = kPi<Scalar>;
  /// The flight controllers' joint reference slew rate [rad/s]
  /// (FlightControllerParams::joint_slew_rate_rad_s; 0, the default, is off: the paper's
  /// controller). Without it a policy can learn to command the ends of the joint ranges in turn,
  /// using the inner loop's saturated joint torques as a switch.
  Scalar joint_slew_rate_rad_s = Scalar(0);
  /// The flight controllers' goal-motion frame (pipeline/goal_motion.hpp; disabled by default:
  /// the paper's controller). Each environment hands its controller the moving goal's velocity
  /// and, for turning goals, its centripetal acceleration (omega z x v_G) before every
  /// observation; the reflections at the goal box's walls are not announced.
  GoalMotionParams<Scalar> goal_motion;
  /// The delay-based estimator as the paper writes it (set_paper_literal_estimator: the raw
  /// command tau(t - L) fed back, no actuator model). Only for ReachTask<DelayEstimatorController>
  /// (ReachTask::check refuses it for the others); false: the project's default form.
  bool literal_estimator = false;

  /// Copies the controller settings above (goal trim, heading frame, yaw range, joint slew, goal
  /// motion) into a flight controller's parameters, whatever its outer policy type (the task's,
  /// the fault campaign's).
  template <class ControllerParams>
  void configure(ControllerParams& cp) const {
    cp.goal_trim = goal_trim;
    cp.heading_frame = heading_frame;
    set_yaw_action_range(cp.action, yaw_action_range_rad);
    cp.joint_slew_rate_rad_s = joint_slew_rate_rad_s;
    cp.goal_motion = goal_motion;
  }

  /// nullptr when consistent, otherwise what is wrong.
  const char* validate() const {
    using std::abs;
    if (const char* m = plant.validate()) return m;
    if (!is_finite(inner_rate_Hz) || !(inner_rate_Hz > Scalar(0)))
      return "reach task: inner_rate_Hz must be positive";
    if (abs(plant.control_dt_s * inner_rate_Hz - Scalar(1)) > Scalar(1e-4))
      return "reach task: plant.control_dt_s differs from 1 / inner_rate_Hz";
    if (const char* m = sensors.validate(plant.control_dt_s, 32)) return m;
    if (!reward.valid()) return "reach task: reward parameters invalid";
    if (!goal.valid()) return "reach task: goal sampling parameters invalid";
    if (threads < 1) return "reach task: threads must be >= 1";
    if (!is_finite(goal_speed_max_m_s) || goal_speed_max_m_s < Scalar(0))
      return "reach task: goal_speed_max_m_s must be finite and >= 0";
    if (!is_finite(goal_turn_rate_max_rad_s) || goal_turn_rate_max_rad_s < Scalar(0))
      return "reach task: goal_turn_rate_max_rad_s must be finite and >= 0";
    if (goal_turn_rate_max_rad_s > Scalar(0) && !(goal_speed_max_m_s > Scalar(0)))
      return "reach task: goal_turn_rate_max_rad_s needs goal_speed_max_m_s > 0";
    if (const char* m = goal_trim.validate()) return m;
    if (const char* m = heading_frame.validate()) return m;
    if (const char* m = goal_motion.validate()) return m;
    if (!is_finite(yaw_action_range_rad) || !(yaw_action_range_rad > Scalar(0)) ||
        yaw_action_range_rad > kPi<Scalar>)
      return "reach task: yaw_action_range_rad must be in (0, pi]";
    if (yaw_action_range_rad < kPi<Scalar> && !heading_frame.enabled)
      return "reach task: a yaw action range narrower than +-pi needs the heading frame (goal "
             "yaws cover the full turn in the world frame)";
    if (!is_finite(joint_slew_rate_rad_s) || joint_slew_rate_rad_s < Scalar(0))
      return "reach task: joint_slew_rate_rad_s must be finite and >= 0 (0: off)";
    if (!(success_position_m > Scalar(0)) || !(success_angle_rad > Scalar(0)) ||
        !(success_window_s > Scalar(0)))
      return "reach task: success thresholds must be positive";
    return nullptr;
  }
};

/// What happened in the last step() of one environment (for tests and logging). N: arm joints.
template <typename Scalar, int N = 3>
struct ReachStepInfo {
  RewardTerms<Scalar> terms;    ///< the reward terms of the step
  Termination termination;      ///< check_termination's verdict
  bool state_rejected = false;  ///< a plant step produced a non-finite state (undone)
  /// The step ended the episode (terminated or truncated); the environment has started the next.
  bool episode_ended = false;
  bool partial_episode = false;  ///< the episode was a staggered first one (not counted)
  bool success = false;          ///< the episode ended and met the success criterion
  /// Mean end-effector position [m] and orientation [rad] error over the episode's last
  /// success_window_s; NaN unless the episode ended here by its time limit.
  double final_position_m = std::numeric_limits<double>::quiet_NaN();
  /// Final-window mean orientation error [rad] (NaN like final_position_m).
  double final_angle_rad = std::numeric_limits<double>::quiet_NaN();
  /// Mean of p_WG - p_WE over the same window [m] (NaN like final_position_m).
  Eigen::Vector3d final_error_W =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  int steps_taken = 0;  ///< policy steps of the episode that this step belonged to
  /// Inner-loop ticks of the step (the policy divisor).
  int ticks = 0;
  /// Ticks at which the flight controller reported a body or joint torque of the inner loop at
  /// its limit (FlightFlag::kInnerLoopSaturated).
  int inner_saturated_ticks = 0;
  /// Per joint: ticks at which the commanded joint torque reached the joint actuator's torque
  /// limit (the servo saturates: it delivers less than the inner loop asked).
  Eigen::Matrix<int, N, 1> joint_torque_limit_ticks = Eigen::Matrix<int, N, 1>::Zero();
};

/// The batched reach environment (see the header comment). Scalar = InnerLoop::Scalar.
template <typename InnerLoop>
class ReachTask {
 public:
  /// Floating-point type, the inner loop's.
  using Scalar = typename InnerLoop::Scalar;
  /// Number of arm joints (the paper's 3-joint arm).
  static constexpr int N = 3;
  static_assert(InnerLoop::kJoints == N, "the reach task is the paper's 3-joint arm");
  /// Each environment's flight controller, fed with the actions from step().
  using Controller = FlightController<InnerLoop, ExternalPolicy<Scalar, N>>;
  /// Each environment's simulated plant and sensors.
  using Env = sim::Environment<Scalar, N>;
  /// A batch, one environment per column.
  using Matrix = BatchMatrix<Scalar>;
  /// Observation size O (33).
  static constexpr int kObservationSize = ObservationLayout<N>::kSize;
  /// Action size A (10).
  static constexpr int kActionSize = ActionLayout<N>::kSize;
  /// Rows of privileged_observation(): payload mass, link-length factor, motor time-constant
  /// factor, N stiffness factors, N damping factors.
  static constexpr int kPrivilegedSize = 3 + 2 * N;

  /// One environment's whole state.
  struct Slot {
    /// Plant, sensors, controller and reward tracker from the task's parameters.
    Slot(const ReachTaskParams<Scalar>& p, const typename Controller::Params& cp)
        : env(p.plant, p.sensors), fc(cp), tracker(p.reward) {}
    /// The simulated plant and sensors.
    Env env;
    /// The flight controller.
    Controller fc;
    /// The reward history of the current episode.
    RewardTracker<Scalar, N> tracker;
    /// The current episode's goal (its position moves with goal_velocity_W).
    SampledGoal<Scalar> goal;
    /// The goal's velocity in {W} [m/s] (zero unless ReachTaskParams::goal_speed_max_m_s > 0).
    Vector3<Scalar> goal_velocity_W = Vector3<Scalar>::Zero();
    /// The rate at which goal_velocity_W turns about the vertical [rad/s] (zero unless
    /// ReachTaskParams::goal_turn_rate_max_rad_s > 0).
    Scalar goal_turn_rate_rad_s = Scalar(0);
    /// The environment's random generator (plant resets, goals).
    std::mt19937_64 rng;
    /// Policy steps of the current episode.
    int steps = 0;
    /** @var ReachTask::Slot::window_angle
        Sum of the orientation errors [rad] over the final window so far. */
    /// Sum of the position errors [m] over the final window so far.
    double window_distance = 0, window_angle = 0;
    /// Sum of p_WG - p_WE [m] over the final window so far.
    Eigen::Vector3d window_error = Eigen::Vector3d::Zero();
    /// Steps summed in the final window so far.
    int window_count = 0;
    bool partial = false;  ///< a staggered first episode (not counted)
    /// What the last step() did in this environment.
    ReachStepInfo<Scalar, N> info;
  };

  /// nullptr when `params` fit this task: params.validate(), and literal_estimator only with an
  /// inner loop that has the estimator's actuator model; otherwise what is wrong (init time).
  static const char* check(const ReachTaskParams<Scalar>& params) {
    if (const char* m = params.validate()) return m;
    if (params.literal_estimator &&
        !aeromanip::detail::has_actuator_model<typename InnerLoop::Params>::value)
      return "reach task: literal_estimator needs the delay-based estimator inner loop";
    return nullptr;
  }

  /// `check(params)` must be nullptr (asserted): call it first.
  ReachTask(const ReachTaskParams<Scalar>& params, int num_envs)
      : p_(params),
        cp_(make_controller_params(params)),
        pool_(new sim::BatchStepper(params.threads)) {
    AEROMANIP_ASSERT(check(params) == nullptr);
    AEROMANIP_ASSERT(cp_.validate() == nullptr);
    AEROMANIP_ASSERT(num_envs >= 1);
    slots_.reserve(std::size_t(num_envs));
    for (int e = 0; e < num_envs; ++e) slots_.emplace_back(new Slot(p_, cp_));
    const Scalar window = params.success_window_s * params.policy_rate_Hz;
    window_steps_ = int(std::lround(double(window)));
    if (window_steps_ < 1) window_steps_ = 1;
  }

  /// Number of environments E.
  int num_envs() const noexcept { return int(slots_.size()); }
  /// Observation size O.
  int observation_size() const noexcept { return kObservationSize; }
  /// Action size A.
  int action_size() const noexcept { return kActionSize; }
  /// Rows of privileged_observation().
  int privileged_size() const noexcept { return kPrivilegedSize; }

  /// The current episode's domain-randomisation draw per environment (kPrivilegedSize x E; see
  /// the header comment): privileged inputs for an asymmetric critic, never the policy's. out is
  /// resized only when its size differs.
  void privileged_observation(Matrix& out) const {
    if (out.rows() != kPrivilegedSize || out.cols() != num_envs())
      out.resize(kPrivilegedSize, num_envs());
    for (int e = 0; e < num_envs(); ++e) {
      const auto& r = slots_[std::size_t(e)]->env.plant().sample();
      auto c = out.col(e);
      c(0) = r.payload_attached ? r.payload_mass_kg : Scalar(0);
      c(1) = r.link_length_scale;
      c(2) = r.motor_tau_scale;
      for (int j = 0; j < N; ++j) {
        c(3 + j) = r.stiffness_scale[std::size_t(j)];
        c(3 + N + j) = r.damping_scale[std::size_t(j)];
      }
    }
  }

  /// Every environment starts an episode; obs (O x E) receives the first observations.
  void reset(std::uint64_t seed, Matrix& obs) {
    obs.resize(kObservationSize, num_envs());
    sim::Rng seeder(seed);
    for (int e = 0; e < num_envs(); ++e) {
      Slot& s = *slots_[std::size_t(e)];
      s.rng.seed(seeder.next_u64());
      start_episode(s);
      if (p_.stagger_first_episodes) {
        std::uniform_int_distribution<int> offset(0, p_.reward.max_episode_steps - 1);
        s.steps = offset(s.rng);
        s.partial = true;
      }
      s.info = ReachStepInfo<Scalar, N>{};
      observe(s, obs.col(e));
    }
    episodes_ = successes_ = 0;
  }

  /// One policy step of every environment with the raw actions (A x E).
  void step(const Matrix& actions, EnvStep<Scalar>& out) {
    AEROMANIP_ASSERT(actions.rows() == kActionSize && actions.cols() == num_envs());
    if (out.obs.rows() != kObservationSize || out.obs.cols() != num_envs()) {
      out.obs.resize(kObservationSize, num_envs());
      out.reward.resize(num_envs());
      out.terminated.resize(num_envs());
      out.truncated.resize(num_envs());
    }
    struct Ctx {
      ReachTask* self;
      const Matrix* a;
      EnvStep<Scalar>* out;
    } ctx{this, &actions, &out};
    pool_->parallel_for(
        num_envs(),
        [](void* c, int b, int e) {
          Ctx& x = *static_cast<Ctx*>(c);
          for (int i = b; i < e; ++i) x.self->step_one(i, *x.a, *x.out);
        },
        &ctx);
    for (int e = 0; e < num_envs(); ++e) {
      const ReachStepInfo<Scalar, N>& i = slots_[std::size_t(e)]->info;
      if (!i.episode_ended || i.partial_episode) continue;
      ++episodes_;
      if (i.success) ++successes_;
    }
  }

  /// Episodes ended and successes counted since the last take_episode_counts() or reset().
  void take_episode_counts(long long& episodes, long long& successes) noexcept {
    episodes = episodes_;
    successes = successes_;
    episodes_ = successes_ = 0;
  }

  /// The parameters given at construction.
  const ReachTaskParams<Scalar>& params() const noexcept { return p_; }
  /// The flight controllers' parameters (default_params of the platform at the task's rates,
  /// with the task's goal trim and heading frame).
  const typename Controller::Params& controller_params() const noexcept { return cp_; }
  /// One environment (tests, logging).
  const Slot& slot(int e) const noexcept { return *slots_[std::size_t(e)]; }
  /// One environment, writable (tests).
  Slot& slot(int e) noexcept { return *slots_[std::size_t(e)]; }

 private:
  static typename Controller::Params make_controller_params(const ReachTaskParams<Scalar>& params) {
    typename Controller::Params cp = Controller::default_params(
        params.plant.platform, params.policy_rate_Hz, params.inner_rate_Hz);
    params.configure(cp);
    if (params.literal_estimator) set_paper_literal_estimator(cp);  // check() refuses the rest
    return cp;
  }

  void start_episode(Slot& s) noexcept {
    s.env.reset(s.rng());
    if (p_.controller_knows_arm) {
      const bool ok = s.fc.set_kinematic_arm(s.env.plant().platform().arm);
      AEROMANIP_ASSERT(ok);
      (void)ok;
    }
    s.goal = sample_goal(p_.goal, s.rng);
    s.goal_velocity_W.setZero();
    s.goal_turn_rate_rad_s = Scalar(0);
    if (p_.goal_speed_max_m_s > Scalar(0)) {  // drawn only then: static tasks keep their stream
      std::uniform_real_distribution<double> u(0.0, 1.0);
      const double speed = double(p_.goal_speed_max_m_s) * u(s.rng);
      const double heading = 2.0 * kPi<double> * u(s.rng);
      s.goal_velocity_W = Vector3<Scalar>(Scalar(speed * std::cos(heading)),
                                          Scalar(speed * std::sin(heading)), Scalar(0));
      if (p_.goal_turn_rate_max_rad_s > Scalar(0)) {  // drawn only then, after the velocity
        s.goal_turn_rate_rad_s =
            Scalar(double(p_.goal_turn_rate_max_rad_s) * (2.0 * u(s.rng) - 1.0));
      }
    }
    s.fc.arm();
    s.tracker.reset();
    s.steps = 0;
    s.window_distance = s.window_angle = 0;
    s.window_error.setZero();
    s.window_count = 0;
    s.partial = false;
  }

  // One policy period of goal motion: the velocity first turns by rate x dt (an exact rotation,
  // the speed kept), then the goal moves by velocity x dt, reflected at the goal box's x and y
  // walls.
  void move_goal(Slot& s) const noexcept {
    const Scalar dt = Scalar(1) / p_.policy_rate_Hz;
    if (s.goal_turn_rate_rad_s != Scalar(0)) {
      using std::cos;
      using std::sin;
      const Scalar c = cos(s.goal_turn_rate_rad_s * dt), sn = sin(s.goal_turn_rate_rad_s * dt);
      const Scalar vx = s.goal_velocity_W.x(), vy = s.goal_velocity_W.y();
      s.goal_velocity_W.x() = c * vx - sn * vy;
      s.goal_velocity_W.y() = sn * vx + c * vy;
    }
    for (int k = 0; k < 2; ++k) {
      Scalar x = s.goal.p_WG(k) + s.goal_velocity_W(k) * dt;
      const Scalar lo = p_.goal.position_min_m(k), hi = p_.goal.position_max_m(k);
      if (x > hi) {
        x = hi - (x - hi);
        s.goal_velocity_W(k) = -s.goal_velocity_W(k);
      } else if (x < lo) {
        x = lo + (lo - x);
        s.goal_velocity_W(k) = -s.goal_velocity_W(k);
      }
      s.goal.p_WG(k) = std::min(hi, std::max(lo, x));
    }
    s.goal.T_WG.translation() = s.goal.p_WG;  // the orientation does not move
  }

  // The observation the policy is given for its next action (one per policy step: it advances
  // the controller's goal trim when that is enabled).
  template <typename Col>
  void observe(Slot& s, Col&& col) noexcept {
    const Vector3<Scalar> a_WG(-s.goal_turn_rate_rad_s * s.goal_velocity_W.y(),
                               s.goal_turn_rate_rad_s * s.goal_velocity_W.x(), Scalar(0));
    s.fc.set_goal_motion(s.goal_velocity_W, a_WG);
    const Observation<Scalar, N> o =
        s.fc.policy_observation(sim::measurement_from_readings(s.env.readings()), s.goal.T_WG);
    if (o.valid) {
      col = o.o;
    } else {
      col.setZero();
    }
  }

  void step_one(int e, const Matrix& actions, EnvStep<Scalar>& out) noexcept {
    Slot& s = *slots_[std::size_t(e)];
    const typename Controller::RawAction raw = actions.col(e);
    ReachStepInfo<Scalar, N> info;
    const int ticks = cp_.policy_divisor();
    const auto& actuators = s.env.plant().platform().joint_actuators;
    for (int k = 0; k < ticks; ++k) {
      const auto m = sim::measurement_from_readings(s.env.readings());
      const auto& o = s.fc.step_with_action(m, raw);
      if (o.status.has(FlightFlag::kInnerLoopSaturated)) ++info.inner_saturated_ticks;
      for (int j = 0; j < N; ++j) {
        using std::abs;
        if (abs(o.joint_torque_Nm(j)) >= actuators[std::size_t(j)].torque_limit_Nm)
          ++info.joint_torque_limit_ticks(j);
      }
      if (s.env.step(o.rotor_thrust_N, o.joint_torque_Nm) == sim::StepStatus::kStateRejected)
        info.state_rejected = true;
    }
    info.ticks = ticks;
    ++s.steps;
    info.steps_taken = s.steps;
    const PolicyState<Scalar, N> truth =
        sim::measurement_from_state(s.env.plant().state()).policy_state();
    const RewardInput<Scalar, N> in = make_reward_input(s.env.plant().platform().arm, truth,
                                                        s.goal.T_WG, s.fc.telemetry().action);
    info.terms = s.tracker.update(in);
    const Scalar distance =
        info.terms.valid ? info.terms.distance_m : std::numeric_limits<Scalar>::quiet_NaN();
    info.termination = check_termination(s.steps, distance, p_.reward);
    const bool terminated =
        info.termination.too_far || info.termination.invalid || info.state_rejected;
    const bool truncated = info.termination.time_limit && !terminated;
    out.reward(e) = info.terms.valid ? info.terms.total : Scalar(0);
    out.terminated(e) = terminated ? 1 : 0;
    out.truncated(e) = truncated ? 1 : 0;
    if (info.terms.valid && s.steps > p_.reward.max_episode_steps - window_steps_) {
      s.window_distance += double(info.terms.distance_m);
      s.window_angle += double(info.terms.angle_rad);
      s.window_error += (in.T_WG.translation() - in.T_WE.translation()).template cast<double>();
      ++s.window_count;
    }
    if (truncated && s.window_count > 0) {
      info.final_position_m = s.window_distance / s.window_count;
      info.final_angle_rad = s.window_angle / s.window_count;
      info.final_error_W = s.window_error / double(s.window_count);
      info.success = info.final_position_m < double(p_.success_position_m) &&
                     info.final_angle_rad < double(p_.success_angle_rad);
    }
    info.episode_ended = terminated || truncated;
    info.partial_episode = s.partial;
    if (info.episode_ended) {
      start_episode(s);
    } else if (p_.goal_speed_max_m_s > Scalar(0)) {
      move_goal(s);
    }
    s.info = info;
    observe(s, out.obs.col(e));
  }

  ReachTaskParams<Scalar> p_;
  typename Controller::Params cp_;
  std::unique_ptr<sim::BatchStepper> pool_;
  std::vector<std::unique_ptr<Slot>> slots_;
  int window_steps_ = 100;
  long long episodes_ = 0, successes_ = 0;
};

}  // namespace learning
}  // namespace aeromanip
