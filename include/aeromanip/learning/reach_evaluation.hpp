#pragma once
// Deterministic evaluation of a reach policy on the batched reach task (learning/reach_task.hpp):
// every one of the task's E environments flies exactly one episode (500 policy steps, or fewer
// when it terminates) from reset(seed), with the actions a caller-supplied function computes
// from the observations, and the outcome of each episode is recorded:
//   success      the episode reached its time limit with a mean end-effector error over its
//                last second below the task's thresholds (5 cm, 10 degrees by default);
//   terminated   it ended early (end effector beyond 5.5 m, a non-finite state);
//   final errors the mean position and orientation error over the last second (NaN when the
//                episode terminated);
//   mean reward  the training reward per step over the episode;
//   torque limits the inner-loop ticks at which the inner loop reported a saturated torque, and
//                per joint those at which the commanded joint torque reached the actuator's
//                limit (inner_saturated_fraction(), joint_torque_limit_fraction() pool them).
// The task must not stagger its first episodes (ReachTaskParams::stagger_first_episodes), so
// that each environment's first episode is a whole one.
// TRAINING/EVALUATION SIDE: allocates (the per-episode records), never on the flight path.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "aeromanip/learning/reach_task.hpp"

namespace aeromanip {
namespace learning {

/// One evaluated episode.
struct ReachEpisodeRecord {
  /// The episode met the success criterion at its time limit.
  bool success = false;
  /// The episode ended early (too far, non-finite state).
  bool terminated = false;
  int steps = 0;  ///< policy steps flown
  /// Final-window mean position error [m]; NaN unless the episode reached its time limit.
  double position_m = std::numeric_limits<double>::quiet_NaN();
  /// Final-window mean orientation error [rad]; NaN like position_m.
  double angle_rad = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d error_W = Eigen::Vector3d::Zero();  ///< final-window mean of p_WG - p_WE
  double payload_kg = 0;                              ///< the episode's drawn payload (0: none)
  double link_length_scale = 1;                       ///< the episode's drawn arm-length factor
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();   ///< the episode's goal position in {W} [m]
  /// The episode's goal (roll, pitch, yaw) [rad], R_WG = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Vector3d goal_rpy_rad = Eigen::Vector3d::Zero();
  /// Mean reward per policy step over the whole episode (the training reward, reward.hpp).
  double mean_reward = std::numeric_limits<double>::quiet_NaN();
  /// Inner-loop ticks flown in the episode (policy steps x the policy divisor).
  long ticks = 0;
  /// Ticks with a body or joint torque of the inner loop at its limit
  /// (FlightFlag::kInnerLoopSaturated).
  long inner_saturated_ticks = 0;
  /// Per joint: ticks with the commanded joint torque at the joint actuator's torque limit.
  std::vector<long> joint_torque_limit_ticks;
};

/// The outcome of evaluate_reach: one record per episode (per environment).
struct ReachEvaluation {
  std::vector<ReachEpisodeRecord> records;  ///< environment order
  /// Episodes evaluated (one per environment).
  int episodes = 0;
  /// Episodes that succeeded.
  int successes = 0;
  /// Episodes that ended early.
  int terminations = 0;

  /// successes / episodes (0 without episodes).
  double success_rate() const noexcept {
    return episodes > 0 ? double(successes) / double(episodes) : 0.0;
  }

  /// The q-quantile (q in [0, 1], linear interpolation between order statistics) of a
  /// per-episode error, counting a terminated episode as +infinity (it never reached the goal).
  /// NaN when there are no episodes.
  static double quantile(std::vector<double> v, double q) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    for (double& x : v)
      if (!std::isfinite(x)) x = std::numeric_limits<double>::infinity();
    std::sort(v.begin(), v.end());
    const double pos = std::clamp(q, 0.0, 1.0) * double(v.size() - 1);
    const std::size_t lo = std::size_t(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    const double f = pos - double(lo);
    if (f == 0.0 || v[hi] == v[lo]) return v[lo];
    return v[lo] + f * (v[hi] - v[lo]);
  }
  /// Mean over the episodes of their mean reward per step (NaN without episodes).
  double mean_reward() const noexcept {
    double sum = 0.0;
    int n = 0;
    for (const ReachEpisodeRecord& r : records)
      if (std::isfinite(r.mean_reward)) {
        sum += r.mean_reward;
        ++n;
      }
    return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
  }
  /// Fraction of all inner-loop ticks of all episodes at which the inner loop was saturated
  /// (NaN without ticks).
  double inner_saturated_fraction() const noexcept {
    long t = 0, n = 0;
    for (const ReachEpisodeRecord& r : records) {
      t += r.ticks;
      n += r.inner_saturated_ticks;
    }
    return t > 0 ? double(n) / double(t) : std::numeric_limits<double>::quiet_NaN();
  }
  /// Fraction of all inner-loop ticks of all episodes at which joint j's commanded torque was at
  /// its actuator's limit (NaN without ticks).
  double joint_torque_limit_fraction(int j) const noexcept {
    long t = 0, n = 0;
    for (const ReachEpisodeRecord& r : records) {
      if (std::size_t(j) >= r.joint_torque_limit_ticks.size()) continue;
      t += r.ticks;
      n += r.joint_torque_limit_ticks[std::size_t(j)];
    }
    return t > 0 ? double(n) / double(t) : std::numeric_limits<double>::quiet_NaN();
  }
  /// quantile() of the final position errors [m].
  double position_quantile(double q) const {
    return quantile(column(&ReachEpisodeRecord::position_m), q);
  }
  /// quantile() of the final orientation errors [rad].
  double angle_quantile(double q) const {
    return quantile(column(&ReachEpisodeRecord::angle_rad), q);
  }

 private:
  std::vector<double> column(double ReachEpisodeRecord::*field) const {
    std::vector<double> v;
    v.reserve(records.size());
    for (const ReachEpisodeRecord& r : records) v.push_back(r.*field);
    return v;
  }
};

/// Fly one episode in each of the task's environments from reset(seed). `act(obs, actions)`
/// receives the observations (O x E) and writes the actions (A x E, normalised, in [-1, 1]; the
/// task clamps nothing itself, so a policy's output must already be clipped).
template <class InnerLoop, class ActionFn>
ReachEvaluation evaluate_reach(ReachTask<InnerLoop>& task, std::uint64_t seed, ActionFn&& act) {
  using Scalar = typename InnerLoop::Scalar;
  AEROMANIP_ASSERT(!task.params().stagger_first_episodes);
  const int E = task.num_envs();
  BatchMatrix<Scalar> obs, actions(task.action_size(), E);
  EnvStep<Scalar> out;
  task.reset(seed, obs);
  ReachEvaluation r;
  r.records.assign(std::size_t(E), ReachEpisodeRecord{});
  for (int e = 0; e < E; ++e) {
    const auto& smp = task.slot(e).env.plant().sample();
    ReachEpisodeRecord& rec = r.records[std::size_t(e)];
    rec.payload_kg = smp.payload_attached ? double(smp.payload_mass_kg) : 0.0;
    rec.link_length_scale = double(smp.link_length_scale);
    rec.goal_W = task.slot(e).goal.p_WG.template cast<double>();
    rec.goal_rpy_rad = task.slot(e).goal.rpy_rad.template cast<double>();
    rec.joint_torque_limit_ticks.assign(std::size_t(ReachTask<InnerLoop>::N), 0);
  }
  std::vector<std::uint8_t> done(std::size_t(E), 0);
  std::vector<double> reward_sum(std::size_t(E), 0.0);
  int remaining = E;
  for (int k = 0; k < task.params().reward.max_episode_steps && remaining > 0; ++k) {
    act(static_cast<const BatchMatrix<Scalar>&>(obs), actions);
    task.step(actions, out);
    obs = out.obs;
    for (int e = 0; e < E; ++e) {
      const auto& i = task.slot(e).info;
      if (done[std::size_t(e)] != 0) continue;
      reward_sum[std::size_t(e)] += double(out.reward(e));
      ReachEpisodeRecord& tr = r.records[std::size_t(e)];
      tr.ticks += i.ticks;
      tr.inner_saturated_ticks += i.inner_saturated_ticks;
      for (std::size_t j = 0; j < tr.joint_torque_limit_ticks.size(); ++j)
        tr.joint_torque_limit_ticks[j] += i.joint_torque_limit_ticks(Eigen::Index(j));
      if (!i.episode_ended) continue;
      done[std::size_t(e)] = 1;
      --remaining;
      ++r.episodes;
      if (out.terminated(e) != 0) ++r.terminations;
      if (i.success) ++r.successes;
      ReachEpisodeRecord& rec = r.records[std::size_t(e)];
      rec.success = i.success;
      rec.terminated = out.terminated(e) != 0;
      rec.steps = i.steps_taken;
      rec.position_m = i.final_position_m;
      rec.angle_rad = i.final_angle_rad;
      rec.error_W = i.final_error_W;
      rec.mean_reward = reward_sum[std::size_t(e)] / double(std::max(1, i.steps_taken));
    }
  }
  long long ep, su;
  task.take_episode_counts(ep, su);  // the task's own counters are not the evaluation's
  return r;
}

}  // namespace learning
}  // namespace aeromanip
