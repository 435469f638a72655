// The batched reach task (learning/reach_task.hpp) against an independent replica of one
// environment flown through the deployed entry point FlightController::step(m, goal) with a
// policy that returns the same raw action: observations, rewards (compute_reward with a history
// kept by the test) and flags must be equal bit for bit, because both run the same code in the
// same order. Also: determinism per seed and across thread counts, truncation at the time limit,
// termination beyond 5.5 m, no non-finite output for random or NaN actions; PPO iterates on the
// task and a checkpoint (learning/checkpoint.hpp) restores the trainer exactly.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/learning/checkpoint.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/learning/reach_evaluation.hpp"
#include "aeromanip/learning/reach_task.hpp"
#include "aeromanip/sim/random.hpp"

namespace {

using namespace aeromanip;
using Inner = DelayEstimatorController<double, 3>;
using Task = learning::ReachTask<Inner>;
using Mat = learning::BatchMatrix<double>;
using Action = Eigen::Matrix<double, 10, 1>;

// A policy for the deployed step(m, goal) that returns a settable raw action.
struct ConstantPolicy {
  struct Output {
    Action action;
    bool valid;
  };
  Action a = Action::Zero();
  Output update(const Eigen::Matrix<double, 33, 1>&) noexcept { return {a, true}; }
  void reset() noexcept {}
};

learning::EnvStep<double> make_step(int envs) {
  learning::EnvStep<double> s;
  s.obs.setZero(33, envs);
  s.reward.setZero(envs);
  s.terminated.setZero(envs);
  s.truncated.setZero(envs);
  return s;
}

Mat random_actions(sim::Rng& rng, int envs) {
  Mat a(10, envs);
  for (int e = 0; e < envs; ++e)
    for (int i = 0; i < 10; ++i) a(i, e) = rng.uniform(-1.0, 1.0);
  return a;
}

// One environment of the task, rebuilt from the documented protocol: generator = e-th draw of
// sim::Rng(seed); Environment::reset(first draw); goal = sample_goal; the deployed loop.
struct Replica {
  learning::ReachTaskParams<double> p;
  sim::Environment<double, 3> env;
  ConstantPolicy policy;
  FlightController<Inner, ConstantPolicy> fc;
  RewardHistory<double, 3> history;
  std::mt19937_64 rng;
  SampledGoal<double> goal;
  int steps = 0;
  RewardTerms<double> last;  ///< the terms of the last step (kept across a restart)
  /// Inner-loop ticks flown, ticks with the inner loop saturated, and per joint ticks with the
  /// commanded torque at the actuator's limit (counted here from the controller's outputs).
  long ticks = 0, saturated_ticks = 0;
  Eigen::Vector3i joint_limit_ticks = Eigen::Vector3i::Zero();

  Replica(const learning::ReachTaskParams<double>& params, std::uint64_t seed, int index)
      : p(params), env(params.plant, params.sensors), fc(controller_params(params), policy) {
    sim::Rng seeder(seed);
    std::uint64_t s = 0;
    for (int i = 0; i <= index; ++i) s = seeder.next_u64();
    rng.seed(s);
    start();
  }
  static FlightController<Inner, ConstantPolicy>::Params controller_params(
      const learning::ReachTaskParams<double>& params) {
    auto c = FlightController<Inner, ConstantPolicy>::default_params(params.plant.platform);
    c.goal_trim = params.goal_trim;
    c.heading_frame = params.heading_frame;
    c.joint_slew_rate_rad_s = params.joint_slew_rate_rad_s;
    return c;
  }
  void start() {
    env.reset(rng());
    if (p.controller_knows_arm) REQUIRE(fc.set_kinematic_arm(env.plant().platform().arm));
    goal = sample_goal(p.goal, rng);
    fc.arm();
    history = RewardHistory<double, 3>();
    steps = 0;
  }
  Eigen::Matrix<double, 33, 1> observation() const {
    const auto o =
        build_observation(p.plant.platform.arm,
                          sim::measurement_from_readings(env.readings()).policy_state(), goal.T_WG);
    REQUIRE(o.valid);
    return o.o;
  }
  // One policy step through step(m, goal); returns the reward, sets the flags.
  double step(const Action& raw, bool& terminated, bool& truncated) {
    policy.a = raw;
    bool rejected = false;
    for (int k = 0; k < 3; ++k) {
      const auto& out = fc.step(sim::measurement_from_readings(env.readings()), goal.T_WG);
      ++ticks;
      if (out.status.has(FlightFlag::kInnerLoopSaturated)) ++saturated_ticks;
      for (int j = 0; j < 3; ++j)
        if (std::abs(out.joint_torque_Nm(j)) >=
            p.plant.platform.joint_actuators[std::size_t(j)].torque_limit_Nm)
          ++joint_limit_ticks(j);
      rejected |=
          env.step(out.rotor_thrust_N, out.joint_torque_Nm) == sim::StepStatus::kStateRejected;
    }
    ++steps;
    const auto in = make_reward_input(
        env.plant().platform().arm, sim::measurement_from_state(env.plant().state()).policy_state(),
        goal.T_WG, fc.telemetry().action);
    const RewardTerms<double> t = compute_reward(p.reward, in, history);
    REQUIRE(t.valid);
    last = t;
    history.previous_action = in.action;
    history.previous_distance_m = t.distance_m;
    history.has_previous = true;
    terminated = t.distance_m > 5.5 || rejected;
    truncated = !terminated && steps >= 500;
    if (terminated || truncated) start();
    return t.total;
  }
};

}  // namespace

TEST_CASE("reach task: reset is deterministic per seed and differs between seeds", "[reach]") {
  learning::ReachTaskParams<double> p;
  Task a(p, 4), b(p, 4), c(p, 4);
  Mat oa, ob, oc;
  a.reset(11, oa);
  b.reset(11, ob);
  c.reset(12, oc);
  CHECK(oa == ob);
  CHECK((oa - oc).cwiseAbs().maxCoeff() > 1e-3);
  // Different environments of one task start differently too.
  CHECK((oa.col(0) - oa.col(1)).cwiseAbs().maxCoeff() > 1e-3);
  sim::Rng rng(5);
  auto sa = make_step(4), sb = make_step(4);
  for (int t = 0; t < 20; ++t) {
    const Mat act = random_actions(rng, 4);
    a.step(act, sa);
    b.step(act, sb);
    REQUIRE(sa.obs == sb.obs);
    REQUIRE(sa.reward == sb.reward);
  }
}

TEST_CASE("reach task: the same bits with 1 and 3 threads", "[reach]") {
  learning::ReachTaskParams<double> p1, p3;
  p3.threads = 3;
  Task a(p1, 7), b(p3, 7);
  Mat oa, ob;
  a.reset(4, oa);
  b.reset(4, ob);
  sim::Rng rng(8);
  auto sa = make_step(7), sb = make_step(7);
  for (int t = 0; t < 30; ++t) {
    const Mat act = random_actions(rng, 7);
    a.step(act, sa);
    b.step(act, sb);
    REQUIRE(sa.obs == sb.obs);
    REQUIRE(sa.reward == sb.reward);
    REQUIRE(sa.terminated == sb.terminated);
  }
}

TEST_CASE("reach task: observations, rewards and flags equal the deployed loop's", "[reach]") {
  learning::ReachTaskParams<double> p;
  const int envs = 3;
  const std::uint64_t seed = 21;
  Task task(p, envs);
  Mat obs;
  task.reset(seed, obs);
  std::vector<std::unique_ptr<Replica>> reps;  // the controller refers to its policy: no moves
  for (int e = 0; e < envs; ++e) reps.emplace_back(new Replica(p, seed, e));
  for (int e = 0; e < envs; ++e) {
    // The observation is FlightController::observe on the sensors, and build_observation.
    const Task::Controller ref(task.controller_params());
    const auto o = ref.observe(sim::measurement_from_readings(task.slot(e).env.readings()),
                               task.slot(e).goal.T_WG);
    REQUIRE(o.valid);
    CHECK(obs.col(e) == o.o);
    CHECK(obs.col(e) == reps[std::size_t(e)]->observation());
  }
  sim::Rng rng(99);
  auto s = make_step(envs);
  for (int t = 0; t < 60; ++t) {
    // Smooth-ish actions keep the vehicles within the termination radius most of the time; the
    // comparison holds either way.
    const Mat act = 0.3 * random_actions(rng, envs);
    task.step(act, s);
    for (int e = 0; e < envs; ++e) {
      bool term = false, trunc = false;
      const double r = reps[std::size_t(e)]->step(act.col(e), term, trunc);
      REQUIRE(s.reward(e) == r);
      REQUIRE(bool(s.terminated(e)) == term);
      REQUIRE(bool(s.truncated(e)) == trunc);
      REQUIRE(s.obs.col(e) == reps[std::size_t(e)]->observation());
      // The task's reward is compute_reward's total: the terms it kept say the same.
      REQUIRE(task.slot(e).info.terms.total == r);
    }
  }
}

TEST_CASE(
    "reach task: with goal trim, heading frame, joint slew and calibrated arm, the deployed "
    "loop's",
    "[reach]") {
  learning::ReachTaskParams<double> p;
  p.joint_slew_rate_rad_s = 4.0;
  p.goal_trim.enabled = true;
  p.goal_trim.active_distance_m = 10.0;  // integrating throughout these short flights
  p.goal_trim.active_angle_rad = 3.0;
  p.heading_frame.enabled = true;
  p.heading_frame.goal_heading_rad = 2.5;
  p.controller_knows_arm = true;
  const int envs = 3;
  const std::uint64_t seed = 23;
  Task task(p, envs);
  REQUIRE(task.controller_params().goal_trim.enabled);
  REQUIRE(task.controller_params().heading_frame.goal_heading_rad == 2.5);
  REQUIRE(task.controller_params().joint_slew_rate_rad_s == 4.0);
  Mat obs;
  task.reset(seed, obs);
  std::vector<std::unique_ptr<Replica>> reps;
  for (int e = 0; e < envs; ++e) reps.emplace_back(new Replica(p, seed, e));
  for (int e = 0; e < envs; ++e) {
    // Each controller's kinematics are the episode's drawn arm, not the nominal one.
    const auto& arm = task.slot(e).fc.kinematic_arm();
    const auto& drawn = task.slot(e).env.plant().platform().arm;
    REQUIRE(arm.joints[1].T_parent_joint.translation() ==
            drawn.joints[1].T_parent_joint.translation());
    REQUIRE(task.slot(e).env.plant().sample().link_length_scale != 1.0);
  }
  sim::Rng rng(7);
  auto s = make_step(envs);
  int trimmed = 0;
  for (int t = 0; t < 60; ++t) {
    const Mat act = 0.3 * random_actions(rng, envs);
    const Mat given = obs;  // what the policy was given for this action
    task.step(act, s);
    obs = s.obs;
    for (int e = 0; e < envs; ++e) {
      bool term = false, trunc = false;
      const double r = reps[std::size_t(e)]->step(act.col(e), term, trunc);
      // step() built the same observation at its policy tick (trim and turn included).
      REQUIRE(given.col(e) == reps[std::size_t(e)]->fc.telemetry().observation.o);
      REQUIRE(s.reward(e) == r);
      REQUIRE(bool(s.terminated(e)) == term);
      REQUIRE(bool(s.truncated(e)) == trunc);
      if (task.slot(e).fc.goal_trim().position_offset_W().norm() > 0) ++trimmed;
    }
  }
  REQUIRE(trimmed > 0);  // the trim did act
}

TEST_CASE("reach task: a narrower yaw action is the full turn's, rescaled", "[reach]") {
  // With psi_d in [-R, R], raw yaw r must fly as raw r R / pi does with the paper's full turn
  // (the same decoded yaw up to the rounding of the rescale), a raw yaw beyond the clip as R
  // exactly, and every other action element as before.
  learning::ReachTaskParams<double> full;
  full.heading_frame.enabled = true;
  full.heading_frame.goal_heading_rad = 0.4;
  learning::ReachTaskParams<double> narrow = full;
  const double R = 1.2;
  narrow.yaw_action_range_rad = R;
  REQUIRE(full.validate() == nullptr);
  REQUIRE(narrow.validate() == nullptr);
  const int envs = 2;
  Task a(full, envs), b(narrow, envs);
  const auto& pa = a.controller_params().action;
  const auto& pb = b.controller_params().action;
  using L = ActionLayout<3>;
  CHECK(pa.low(L::kYaw) == -kPi<double>);  // the paper's range, untouched by default
  CHECK(pa.high(L::kYaw) == kPi<double>);
  CHECK(pb.low(L::kYaw) == -R);
  CHECK(pb.high(L::kYaw) == R);
  for (int i = 0; i < L::kSize; ++i) {
    if (i == L::kYaw) continue;
    CHECK(pa.low(i) == pb.low(i));
    CHECK(pa.high(i) == pb.high(i));
  }
  Mat oa, ob;
  a.reset(31, oa);
  b.reset(31, ob);
  REQUIRE(oa == ob);
  sim::Rng rng(5);
  auto sa = make_step(envs), sb = make_step(envs);
  for (int t = 0; t < 30; ++t) {
    Mat act = 0.3 * random_actions(rng, envs);
    Mat act_full = act;
    // Alternately inside the range and beyond the clip (raw 1.7 is R, like R / pi is).
    const double r = t % 2 == 0 ? rng.uniform(-1.0, 1.0) : 1.7;
    act.row(L::kYaw).setConstant(r);
    act_full.row(L::kYaw).setConstant(std::min(r, 1.0) * R / kPi<double>);
    a.step(act_full, sa);
    b.step(act, sb);
    for (int e = 0; e < envs; ++e) {
      // The decoded yaw (turned back into the world frame by the same heading turn).
      const double ya = a.slot(e).fc.telemetry().action.physical(L::kYaw);
      const double yb = b.slot(e).fc.telemetry().action.physical(L::kYaw);
      REQUIRE(std::abs(wrap_angle(ya - yb)) < 1e-12);
      // Rounding of the rescale only: the flights stay together to far below any tolerance
      // that matters for a 0.3 s flight (observations are O(1)).
      REQUIRE((sa.obs.col(e) - sb.obs.col(e)).cwiseAbs().maxCoeff() < 1e-9);
      REQUIRE(std::abs(sa.reward(e) - sb.reward(e)) < 1e-9);
    }
  }
  // Refused: out of (0, pi], NaN, and narrower than the full turn in the world frame.
  learning::ReachTaskParams<double> bad = narrow;
  for (double v : {0.0, -1.0, 3.2, std::numeric_limits<double>::quiet_NaN()}) {
    bad.yaw_action_range_rad = v;
    CHECK(bad.validate() != nullptr);
  }
  bad = narrow;
  bad.heading_frame.enabled = false;
  CHECK(bad.validate() != nullptr);
  bad.yaw_action_range_rad = kPi<double>;
  CHECK(bad.validate() == nullptr);
  // A joint slew rate is finite and >= 0 (0: off).
  for (double v : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    bad.joint_slew_rate_rad_s = v;
    CHECK(std::string(bad.validate()).find("joint_slew_rate_rad_s") != std::string::npos);
  }
}

TEST_CASE("reach task: 500 policy steps truncate (not terminate) and restart", "[reach]") {
  // Nominal plant at rest at the start-box centre; raw action 0 = hover (a_d = 0, rates 0, yaw
  // 0, mid-range joints): the vehicle stays far inside the 5.5 m radius for the whole episode.
  learning::ReachTaskParams<double> p;
  p.plant.randomization.enabled = false;
  Task task(p, 2);
  Mat obs;
  task.reset(3, obs);
  auto s = make_step(2);
  const Mat act = Mat::Zero(10, 2);
  for (int t = 1; t <= 500; ++t) {
    task.step(act, s);
    for (int e = 0; e < 2; ++e) {
      REQUIRE(s.terminated(e) == 0);
      REQUIRE(s.truncated(e) == (t == 500 ? 1 : 0));
      REQUIRE(std::isfinite(s.reward(e)));
      REQUIRE(task.slot(e).info.steps_taken == t);
    }
  }
  long long episodes = 0, successes = 0;
  task.take_episode_counts(episodes, successes);
  CHECK(episodes == 2);
  // The next step belongs to a fresh episode.
  task.step(act, s);
  CHECK(task.slot(0).info.steps_taken == 1);
  CHECK(task.slot(1).info.steps_taken == 1);
}

TEST_CASE("reach task: an end-effector-goal distance above 5.5 m terminates", "[reach]") {
  learning::ReachTaskParams<double> p;
  p.plant.randomization.enabled = false;
  Task task(p, 2);
  Mat obs;
  task.reset(5, obs);
  // Environment 0: goal 6 m from the end effector; environment 1: 5 m. After one step (10 ms,
  // the vehicle at rest moves by millimetres) the first is beyond the limit, the second inside.
  const SE3<double> T_WE = task.slot(0).env.plant().end_effector_pose();
  const SE3<double> T_WE1 = task.slot(1).env.plant().end_effector_pose();
  task.slot(0).goal.T_WG =
      SE3<double>(T_WE.rotation(), T_WE.translation() + Vector3<double>(6, 0, 0));
  task.slot(1).goal.T_WG =
      SE3<double>(T_WE1.rotation(), T_WE1.translation() + Vector3<double>(0, 5, 0));
  auto s = make_step(2);
  task.step(Mat::Zero(10, 2), s);
  CHECK(s.terminated(0) == 1);
  CHECK(s.truncated(0) == 0);
  CHECK(task.slot(0).info.termination.too_far);
  CHECK(task.slot(0).info.episode_ended);
  CHECK(s.terminated(1) == 0);
  CHECK(s.truncated(1) == 0);
  CHECK(task.slot(1).info.terms.distance_m == Approx(5.0).margin(0.05));
  // Environment 0 restarted: its observation is the new episode's, with a goal inside the box.
  const auto& g = task.slot(0).goal;
  CHECK((g.p_WG.array() >= p.goal.position_min_m.array()).all());
  CHECK((g.p_WG.array() <= p.goal.position_max_m.array()).all());
}

TEST_CASE("reach task: random, saturated and NaN actions never give non-finite outputs",
          "[reach]") {
  learning::ReachTaskParams<double> p;
  const int envs = 6;
  Task task(p, envs);
  Mat obs;
  task.reset(77, obs);
  REQUIRE(obs.allFinite());
  sim::Rng rng(1);
  auto s = make_step(envs);
  long long episodes_total = 0;
  for (int t = 0; t < 700; ++t) {
    Mat act = random_actions(rng, envs);
    if (t % 50 == 7) act.col(t % envs).setConstant(std::numeric_limits<double>::quiet_NaN());
    if (t % 40 == 3) act.col((t + 1) % envs) = act.col((t + 1) % envs).cwiseSign();
    task.step(act, s);
    REQUIRE(s.obs.allFinite());
    REQUIRE(s.reward.allFinite());
    long long e = 0, k = 0;
    task.take_episode_counts(e, k);
    episodes_total += e;
  }
  // Uniform random actions fly off: episodes end by termination (or the time limit) and restart.
  CHECK(episodes_total >= envs);
}

TEST_CASE("reach task: float, PID inner loop", "[reach]") {
  learning::ReachTaskParams<float> p;
  learning::ReachTask<CascadedPidController<float, 3>> task(p, 3);
  learning::BatchMatrix<float> obs;
  task.reset(2, obs);
  learning::EnvStep<float> s;
  sim::Rng rng(3);
  for (int t = 0; t < 100; ++t) {
    learning::BatchMatrix<float> a(10, 3);
    for (int e = 0; e < 3; ++e)
      for (int i = 0; i < 10; ++i) a(i, e) = rng.uniform(-0.3f, 0.3f);
    task.step(a, s);
    REQUIRE(s.obs.allFinite());
    REQUIRE(s.reward.allFinite());
  }
}

TEST_CASE("reach task: the paper-literal estimator is the deployed controller's setting",
          "[reach]") {
  learning::ReachTaskParams<float> p;
  p.literal_estimator = false;
  const learning::ReachTask<DelayEstimatorController<float, 3>> ours(p, 2);
  p.literal_estimator = true;
  const learning::ReachTask<DelayEstimatorController<float, 3>> lit(p, 2);
  // The flight controllers of the task are configured as the figure-eight app's tde-literal row
  // (set_paper_literal_estimator); ours keeps the actuator model and the mixer feedback.
  CHECK(ours.controller_params().feed_back_achieved_torque);
  CHECK(ours.controller_params().inner.base_actuator_tau_s > 0.0f);
  CHECK_FALSE(lit.controller_params().feed_back_achieved_torque);
  CHECK(lit.controller_params().inner.base_actuator_tau_s == 0.0f);
  CHECK(lit.controller_params().inner.joint_actuator_tau_s == 0.0f);
  // The same seeds and actions give different flights (the setting reaches the loop).
  learning::ReachTask<DelayEstimatorController<float, 3>> a(p, 2), b(ours.params(), 2);
  learning::BatchMatrix<float> oa, ob;
  a.reset(5, oa);
  b.reset(5, ob);
  REQUIRE(oa == ob);
  learning::EnvStep<float> sa, sb;
  learning::BatchMatrix<float> act = learning::BatchMatrix<float>::Constant(10, 2, 0.2f);
  for (int t = 0; t < 20; ++t) {
    a.step(act, sa);
    b.step(act, sb);
    REQUIRE(sa.obs.allFinite());
  }
  CHECK((sa.obs - sb.obs).cwiseAbs().maxCoeff() > 1e-4f);
  // Baselines have no actuator model to drop: refused at init time, with a message.
  CHECK(learning::ReachTask<DelayEstimatorController<float, 3>>::check(p) == nullptr);
  const char* why = learning::ReachTask<CascadedPidController<float, 3>>::check(p);
  REQUIRE(why != nullptr);
  CHECK(std::string(why).find("literal_estimator") != std::string::npos);
  CHECK(learning::ReachTask<IndiController<float, 3>>::check(p) != nullptr);
  p.literal_estimator = false;
  CHECK(learning::ReachTask<CascadedPidController<float, 3>>::check(p) == nullptr);
}

TEST_CASE("reach task: PPO iterates on it, and a checkpoint restores the trainer", "[reach]") {
  learning::ReachTaskParams<float> p;
  learning::ReachTask<DelayEstimatorController<float, 3>> task(p, 8);
  learning::PpoConfig c;
  c.actor_hidden = {16, 16};
  c.critic_hidden = {16, 16};
  c.horizon = 8;
  c.minibatch_size = 32;
  learning::PpoTrainer<float> a;
  REQUIRE(a.init(c, task.observation_size(), task.action_size(), task.num_envs()));
  a.reset(task, 1);
  for (int i = 0; i < 2; ++i) {
    const auto s = a.iterate(task);
    REQUIRE(std::isfinite(s.mean_reward));
    REQUIRE(std::isfinite(s.kl));
  }
  REQUIRE(a.parameters().allFinite());
  const std::string path = "test_reach_task_checkpoint.bin";
  REQUIRE(learning::save_checkpoint(path, a));
  learning::PpoTrainer<float> b;
  REQUIRE(b.init(c, task.observation_size(), task.action_size(), task.num_envs()));
  REQUIRE(b.parameters() != a.parameters());  // both start from the same seed: moved by PPO
  REQUIRE(learning::load_checkpoint(path, b) == nullptr);
  CHECK(b.parameters() == a.parameters());
  CHECK(b.optimizer().first_moment() == a.optimizer().first_moment());
  CHECK(b.optimizer().second_moment() == a.optimizer().second_moment());
  CHECK(b.optimizer().step_count() == a.optimizer().step_count());
  CHECK(b.observation_statistics().mean() == a.observation_statistics().mean());
  CHECK(b.observation_statistics().var() == a.observation_statistics().var());
  CHECK(b.value_statistics().count() == a.value_statistics().count());
  CHECK(b.iteration() == 2);
  CHECK(b.samples() == a.samples());
  CHECK(b.learning_rate() == a.learning_rate());
  // Same deterministic actions on the last rollout's observations.
  const learning::BatchMatrix<float> obs = a.batch_observations().leftCols(16);
  learning::BatchMatrix<float> mu_a, mu_b;
  a.deterministic_action(obs, mu_a);
  b.deterministic_action(obs, mu_b);
  CHECK(mu_a == mu_b);
  // Another configuration is refused.
  learning::PpoConfig c2 = c;
  c2.actor_hidden = {16, 8};
  learning::PpoTrainer<float> d;
  REQUIRE(d.init(c2, task.observation_size(), task.action_size(), task.num_envs()));
  CHECK(learning::load_checkpoint(path, d) != nullptr);
  CHECK(learning::load_checkpoint("does_not_exist.bin", d) != nullptr);
  std::remove(path.c_str());
}

TEST_CASE("reach task: the privileged rows are each episode's randomisation draw", "[reach]") {
  learning::ReachTaskParams<float> p;
  p.reward.max_episode_steps = 3;  // episodes restart within the test
  using T = learning::ReachTask<DelayEstimatorController<float, 3>>;
  T task(p, 6);
  REQUIRE(task.privileged_size() == 9);
  learning::BatchMatrix<float> obs, priv;
  learning::EnvStep<float> st;
  task.reset(3, obs);
  const auto check_rows = [&]() {
    task.privileged_observation(priv);
    REQUIRE(priv.rows() == 9);
    REQUIRE(priv.cols() == 6);
    for (int e = 0; e < 6; ++e) {
      const auto& r = task.slot(e).env.plant().sample();
      CHECK(priv(0, e) == (r.payload_attached ? r.payload_mass_kg : 0.f));
      CHECK(priv(1, e) == r.link_length_scale);
      CHECK(priv(2, e) == r.motor_tau_scale);
      for (int j = 0; j < 3; ++j) {
        CHECK(priv(3 + j, e) == r.stiffness_scale[std::size_t(j)]);
        CHECK(priv(6 + j, e) == r.damping_scale[std::size_t(j)]);
      }
    }
  };
  check_rows();
  const learning::BatchMatrix<float> first = priv;
  // The randomisation is on: the draws differ between environments.
  CHECK(first.row(1).maxCoeff() > first.row(1).minCoeff());
  const learning::BatchMatrix<float> hover = learning::BatchMatrix<float>::Zero(10, 6);
  for (int k = 0; k < 3; ++k) task.step(hover, st);
  REQUIRE(st.truncated.cast<int>().sum() + st.terminated.cast<int>().sum() == 6);
  check_rows();  // the rows of the episodes that started in the last step
  CHECK(priv != first);
  // An asymmetric-critic trainer iterates on the task and keeps the policy's input at 33.
  learning::PpoConfig c;
  c.actor_hidden = {16};
  c.critic_hidden = {16};
  c.horizon = 4;
  c.minibatch_size = 24;
  c.privileged_size = task.privileged_size();
  learning::PpoTrainer<float> tr;
  REQUIRE(tr.init(c, task.observation_size(), task.action_size(), task.num_envs()));
  CHECK(tr.actor().inputs() == 33);
  CHECK(tr.critic().inputs() == 42);
  CHECK(tr.check_environment(task) == nullptr);
  learning::PpoConfig c5 = c;
  c5.privileged_size = 5;  // not the task's 9 rows
  learning::PpoTrainer<float> wrong;
  REQUIRE(wrong.init(c5, task.observation_size(), task.action_size(), task.num_envs()));
  CHECK(wrong.check_environment(task) != nullptr);
  tr.reset(task, 4);
  const auto s = tr.iterate(task);
  CHECK(std::isfinite(s.critic_loss));
  CHECK(tr.parameters().allFinite());
  CHECK(tr.batch_privileged().allFinite());
  CHECK(tr.batch_privileged().row(1).minCoeff() > 0.f);  // link-length factors were collected
}

TEST_CASE("reach task: staggered first episodes end at spread steps and are not counted",
          "[reach]") {
  learning::ReachTaskParams<double> p;
  p.plant.randomization.enabled = false;
  p.stagger_first_episodes = true;
  const int envs = 16;
  Task task(p, envs);
  Mat obs;
  task.reset(11, obs);
  auto s = make_step(envs);
  const Mat act = Mat::Zero(10, envs);
  std::vector<int> first_end(envs, 0);
  long long counted = 0, successes = 0;
  for (int t = 1; t <= 1000; ++t) {
    task.step(act, s);
    for (int e = 0; e < envs; ++e) {
      const auto& i = task.slot(e).info;
      if (!i.episode_ended) continue;
      REQUIRE(s.truncated(e) == 1);  // hovering: only time limits end episodes
      if (first_end[std::size_t(e)] == 0) {
        first_end[std::size_t(e)] = t;
        CHECK(i.partial_episode);
      } else {
        CHECK_FALSE(i.partial_episode);
        CHECK(t - first_end[std::size_t(e)] == 500);  // the second episode is a whole one
      }
    }
    long long ep = 0, su = 0;
    task.take_episode_counts(ep, su);
    counted += ep;
    successes += su;
  }
  std::sort(first_end.begin(), first_end.end());
  const auto distinct = std::unique(first_end.begin(), first_end.end()) - first_end.begin();
  // 16 offsets drawn uniformly from 500: all equal would have probability 500^-15.
  CHECK(distinct >= 12);
  CHECK(first_end.front() >= 1);
  CHECK(first_end.back() <= 500);
  CHECK(counted == envs);  // the whole second episodes only
  CHECK(successes <= counted);
}

TEST_CASE("reach evaluation: one record per episode, equal to a replica's window means",
          "[reach]") {
  learning::ReachTaskParams<double> p;  // randomised plants, sensors on
  const int envs = 3;
  Task task(p, envs);
  const std::uint64_t seed = 21;
  // A constant raw action: every environment hovers near its start while the goal is elsewhere.
  Action raw = Action::Zero();
  raw(2) = 0.05;
  const learning::ReachEvaluation r =
      learning::evaluate_reach(task, seed, [&](const Mat& o, Mat& a) {
        REQUIRE(o.cols() == envs);
        for (int e = 0; e < envs; ++e) a.col(e) = raw;
      });
  REQUIRE(r.episodes == envs);
  REQUIRE(r.records.size() == std::size_t(envs));
  int successes = 0;
  for (int e = 0; e < envs; ++e) {
    Replica rep(p, seed, e);
    const Eigen::Vector3d goal0 = rep.goal.p_WG;  // the episode's goal (a restart draws another)
    double dsum = 0, asum = 0, rsum = 0;
    int n = 0, steps = 0;
    bool terminated = false, truncated = false;
    for (int t = 1; t <= 500 && !terminated && !truncated; ++t) {
      rsum += rep.step(raw, terminated, truncated);
      ++steps;
      if (t > 400 && !terminated) {
        dsum += rep.last.distance_m;
        asum += rep.last.angle_rad;
        ++n;
      }
    }
    const auto& rec = r.records[std::size_t(e)];
    CHECK(rec.terminated == terminated);
    CHECK(rec.mean_reward == Approx(rsum / steps).epsilon(1e-12));  // whole episode
    CHECK((rec.goal_W - goal0).norm() == 0.0);
    if (!terminated) {
      CHECK(rec.steps == 500);
      // Same code, same order: the sums agree to rounding (the task sums in double as well).
      CHECK(rec.position_m == Approx(dsum / n).epsilon(1e-12));
      CHECK(rec.angle_rad == Approx(asum / n).epsilon(1e-12));
      CHECK(rec.error_W.norm() <= rec.position_m + 1e-12);  // |mean e| <= mean |e|
    } else {
      CHECK(std::isnan(rec.position_m));
    }
    CHECK(rec.success == (!terminated && rec.position_m < 0.05 &&
                          rec.angle_rad < 10.0 * 3.14159265358979323846 / 180.0));
    successes += rec.success ? 1 : 0;
    CHECK(rec.payload_kg >= 0.1);  // randomised payload in [0.1, 0.5] kg at reset
    CHECK(rec.payload_kg <= 0.5);
  }
  CHECK(r.successes == successes);
  double mean = 0;
  for (const auto& rec : r.records) mean += rec.mean_reward / envs;
  CHECK(r.mean_reward() == Approx(mean).epsilon(1e-12));
}

TEST_CASE("reach evaluation: torque-limit counts equal the deployed loop's, per tick", "[reach]") {
  // Joint commands that jump between the ends of their ranges every policy step drive the servos
  // into their torque limits (the pattern a policy can learn when the inner loop saturates);
  // an arm held hanging straight down (no gravity torque at the shoulder) stays well inside. The
  // task's counts must equal the ones counted here on the deployed loop, tick by tick, for both.
  learning::ReachTaskParams<double> p;  // randomised plants, sensors on
  const int envs = 3;
  const std::uint64_t seed = 21;
  long limit_ticks[2] = {0, 0};
  for (int pattern = 0; pattern < 2; ++pattern) {
    Task task(p, envs);
    int k = 0;
    const auto raw_at = [&](int t) {
      Action raw = Action::Zero();
      raw(2) = 0.05;
      if (pattern == 0) {
        raw.tail<3>().setConstant(t % 2 == 0 ? 1.0 : -1.0);
      } else {
        raw(7) = 1.0;  // shoulder at its upper limit: the arm hangs straight down
      }
      return raw;
    };
    const learning::ReachEvaluation r =
        learning::evaluate_reach(task, seed, [&](const Mat&, Mat& a) {
          for (int e = 0; e < envs; ++e) a.col(e) = raw_at(k);
          ++k;
        });
    long ticks = 0, sat = 0, j1 = 0;
    for (int e = 0; e < envs; ++e) {
      Replica rep(p, seed, e);
      bool terminated = false, truncated = false;
      for (int t = 0; t < 500 && !terminated && !truncated; ++t)
        rep.step(raw_at(t), terminated, truncated);
      const auto& rec = r.records[std::size_t(e)];
      CHECK(rec.ticks == rep.ticks);
      CHECK(rec.ticks == 3L * rec.steps);
      CHECK(rec.inner_saturated_ticks == rep.saturated_ticks);
      REQUIRE(rec.joint_torque_limit_ticks.size() == 3);
      for (int j = 0; j < 3; ++j)
        CHECK(rec.joint_torque_limit_ticks[std::size_t(j)] == rep.joint_limit_ticks(j));
      ticks += rec.ticks;
      sat += rec.inner_saturated_ticks;
      j1 += rec.joint_torque_limit_ticks[0];
    }
    CHECK(r.inner_saturated_fraction() == Approx(double(sat) / double(ticks)).epsilon(1e-15));
    CHECK(r.joint_torque_limit_fraction(0) == Approx(double(j1) / double(ticks)).epsilon(1e-15));
    CHECK(std::isnan(r.joint_torque_limit_fraction(3)));  // no such joint: no ticks
    limit_ticks[pattern] = j1;
  }
  INFO("shoulder ticks at the limit: jumping " << limit_ticks[0] << ", holding " << limit_ticks[1]);
  CHECK(limit_ticks[0] > 10 * std::max(1L, limit_ticks[1]));
  learning::ReachEvaluation none;
  CHECK(std::isnan(none.inner_saturated_fraction()));
}

TEST_CASE("reach evaluation: quantiles count a terminated episode as infinite error", "[reach]") {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> v{3.0, 1.0, std::nan(""), 2.0, 4.0};
  CHECK(learning::ReachEvaluation::quantile(v, 0.0) == 1.0);
  CHECK(learning::ReachEvaluation::quantile(v, 0.25) == 2.0);
  CHECK(learning::ReachEvaluation::quantile(v, 0.5) == 3.0);
  CHECK(learning::ReachEvaluation::quantile(v, 0.625) == Approx(3.5));
  CHECK(learning::ReachEvaluation::quantile(v, 0.9) == inf);
  CHECK(std::isnan(learning::ReachEvaluation::quantile({}, 0.5)));
}

TEST_CASE("reach task: moving goals move at their drawn velocity, inside the box", "[reach]") {
  learning::ReachTaskParams<double> p;
  p.goal_speed_max_m_s = 1.0;
  // A narrow box in x so that the goals reach its walls within the test.
  p.goal.position_min_m.x() = -0.2;
  p.goal.position_max_m.x() = 0.2;
  const int envs = 6;
  Task task(p, envs);
  Mat obs;
  task.reset(3, obs);
  std::vector<Eigen::Vector3d> p0, v0, rpy0;
  for (int e = 0; e < envs; ++e) {
    const auto& s = task.slot(e);
    p0.push_back(s.goal.p_WG);
    v0.push_back(s.goal_velocity_W);
    rpy0.push_back(s.goal.rpy_rad);
    CHECK(s.goal_velocity_W.z() == 0.0);             // horizontal
    CHECK(s.goal_velocity_W.norm() <= 1.0 + 1e-12);  // speed in [0, max]
    CHECK(s.goal_velocity_W.norm() > 0.0);
  }
  auto out = make_step(envs);
  const Mat hold = Mat::Zero(10, envs);
  bool reflected = false;
  std::vector<bool> hit(std::size_t(envs), false);
  for (int t = 1; t <= 60; ++t) {
    task.step(hold, out);
    for (int e = 0; e < envs; ++e) {
      const auto& s = task.slot(e);
      if (s.info.episode_ended) continue;
      // Inside the box, orientation and speed unchanged; while no wall was hit, at p0 + v0 t dt.
      CHECK(s.goal.p_WG.x() >= -0.2 - 1e-12);
      CHECK(s.goal.p_WG.x() <= 0.2 + 1e-12);
      CHECK(s.goal.rpy_rad == rpy0[std::size_t(e)]);
      CHECK(s.goal_velocity_W.norm() == Approx(v0[std::size_t(e)].norm()).epsilon(1e-12));
      CHECK(s.goal.p_WG.z() == p0[std::size_t(e)].z());
      CHECK((s.goal.T_WG.translation() - s.goal.p_WG).norm() == 0.0);
      if (s.goal_velocity_W != v0[std::size_t(e)]) hit[std::size_t(e)] = true;  // a wall
      if (hit[std::size_t(e)]) {  // (after two walls the velocity is v0 again)
        reflected = true;
      } else {
        const Eigen::Vector3d expect = p0[std::size_t(e)] + v0[std::size_t(e)] * (t * 0.01);
        CHECK((s.goal.p_WG - expect).norm() < 1e-12);
      }
    }
    // The observation's goal-minus-base block sees the moved goal (the paper's packing, /10).
    const auto& s0 = task.slot(0);
    const Eigen::Vector3d seen = out.obs.col(0).segment<3>(0) * 10.0;
    const Eigen::Vector3d base =
        sim::measurement_from_readings(s0.env.readings()).policy_state().T_WB.translation();
    CHECK((seen - (s0.goal.p_WG - base)).norm() < 1e-9);
  }
  CHECK(reflected);  // some goal reached a wall within 0.6 s

  // goal_speed_max_m_s = 0 (the default): static goals and the same stream as before.
  learning::ReachTaskParams<double> q;
  Task still(q, 2);
  Mat o2;
  still.reset(3, o2);
  const Eigen::Vector3d g0 = still.slot(0).goal.p_WG;
  auto out2 = make_step(2);
  for (int t = 0; t < 5; ++t) still.step(Mat::Zero(10, 2), out2);
  CHECK(still.slot(0).goal.p_WG == g0);
  CHECK(still.slot(0).goal_velocity_W == Eigen::Vector3d::Zero());
  learning::ReachTaskParams<double> bad;
  bad.goal_speed_max_m_s = -1.0;
  CHECK(bad.validate() != nullptr);
}

TEST_CASE("reach task: turning goals turn at their drawn rate, their speed kept", "[reach]") {
  learning::ReachTaskParams<double> p;
  p.goal_speed_max_m_s = 1.0;
  p.goal_turn_rate_max_rad_s = 3.0;
  const int envs = 6;
  Task task(p, envs);
  Mat obs;
  task.reset(5, obs);
  bool some_turn = false;
  for (int e = 0; e < envs; ++e) {
    const double w = task.slot(e).goal_turn_rate_rad_s;
    CHECK(std::abs(w) <= 3.0);
    if (w != 0.0) some_turn = true;
  }
  CHECK(some_turn);
  auto out = make_step(envs);
  const Mat hold = Mat::Zero(10, envs);
  const double dt = 0.01;
  // Without a wall the goal runs on a circle: each step the velocity turns by w dt (its speed
  // and height kept) and the goal moves by the turned velocity x dt.
  std::vector<Eigen::Vector3d> p_prev, v_prev;
  for (int e = 0; e < envs; ++e) {
    p_prev.push_back(task.slot(e).goal.p_WG);
    v_prev.push_back(task.slot(e).goal_velocity_W);
  }
  std::vector<bool> walled(std::size_t(envs), false);
  int checked = 0;
  for (int t = 1; t <= 50; ++t) {
    task.step(hold, out);
    for (int e = 0; e < envs; ++e) {
      const auto& s = task.slot(e);
      const std::size_t i = std::size_t(e);
      if (s.info.episode_ended) walled[i] = true;  // a new episode: stop following this one
      const double w = s.goal_turn_rate_rad_s;
      const Eigen::Vector3d v_expect(
          std::cos(w * dt) * v_prev[i].x() - std::sin(w * dt) * v_prev[i].y(),
          std::sin(w * dt) * v_prev[i].x() + std::cos(w * dt) * v_prev[i].y(), 0.0);
      const Eigen::Vector3d p_expect = p_prev[i] + v_expect * dt;
      const bool inside =
          (p_expect.head<2>().array() > p.goal.position_min_m.head<2>().array()).all() &&
          (p_expect.head<2>().array() < p.goal.position_max_m.head<2>().array()).all();
      if (!inside) walled[i] = true;  // reflected: the straight-line replica no longer applies
      if (!walled[i]) {
        CHECK((s.goal_velocity_W - v_expect).norm() < 1e-12);
        CHECK((s.goal.p_WG - p_expect).norm() < 1e-12);
        ++checked;
      }
      CHECK(s.goal_velocity_W.norm() == Approx(v_prev[i].norm()).epsilon(1e-12));
      CHECK(s.goal_velocity_W.z() == 0.0);
      p_prev[i] = s.goal.p_WG;
      v_prev[i] = s.goal_velocity_W;
    }
  }
  CHECK(checked > 100);

  // Straight paths (the default rate 0) keep the speed-only stream: the same first goals and
  // velocities as a task that never heard of turning.
  learning::ReachTaskParams<double> straight;
  straight.goal_speed_max_m_s = 1.0;
  Task a(straight, 2);
  Mat oa;
  a.reset(5, oa);
  CHECK(a.slot(1).goal_turn_rate_rad_s == 0.0);
  Task b(p, 2);
  Mat ob;
  b.reset(5, ob);
  CHECK(a.slot(0).goal_velocity_W == b.slot(0).goal_velocity_W);  // drawn before the rate
  CHECK(a.slot(0).goal.p_WG == b.slot(0).goal.p_WG);

  learning::ReachTaskParams<double> bad;
  bad.goal_turn_rate_max_rad_s = 1.0;  // turning without a speed
  CHECK(bad.validate() != nullptr);
  bad.goal_speed_max_m_s = 1.0;
  CHECK(bad.validate() == nullptr);
  bad.goal_turn_rate_max_rad_s = std::numeric_limits<double>::quiet_NaN();
  CHECK(bad.validate() != nullptr);
  bad.goal_turn_rate_max_rad_s = -0.5;
  CHECK(bad.validate() != nullptr);
}

TEST_CASE("reach task: with goal motion the controllers see each goal's velocity", "[reach]") {
  learning::ReachTaskParams<double> p;
  p.goal_speed_max_m_s = 1.0;
  p.goal_turn_rate_max_rad_s = 3.0;
  p.goal_motion.relative_velocity = true;
  p.goal_motion.acceleration_gain = 1.0;
  const int envs = 4;
  Task task(p, envs);
  CHECK(task.controller_params().goal_motion.relative_velocity);
  CHECK(task.controller_params().goal_motion.acceleration_gain == 1.0);
  Mat obs;
  task.reset(5, obs);
  auto out = make_step(envs);
  for (int t = 0; t < 20; ++t) {
    task.step(Mat::Zero(10, envs), out);
    for (int e = 0; e < envs; ++e) {
      // The motion handed over with the observation for the next action: the goal's velocity
      // and, on its circle, the centripetal acceleration w z x v.
      const auto& s = task.slot(e);
      const double w = s.goal_turn_rate_rad_s;
      const Eigen::Vector3d v = s.goal_velocity_W;
      CHECK(s.fc.goal_motion().v_WG == v);
      CHECK((s.fc.goal_motion().a_WG - Eigen::Vector3d(-w * v.y(), w * v.x(), 0.0)).norm() < 1e-15);
      // The observation's velocity block is the base's velocity relative to the goal's, / 10.
      const Eigen::Vector3d v_WB = sim::measurement_from_readings(s.env.readings()).v_WB;
      CHECK((out.obs.col(e).segment<3>(9) * 10.0 - (v_WB - v)).norm() < 1e-12);
    }
  }
  learning::ReachTaskParams<double> bad;
  bad.goal_motion.acceleration_gain = -1.0;
  CHECK(std::string(bad.validate()).find("acceleration_gain") != std::string::npos);
}
