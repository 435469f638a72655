// eval_reach: a trained reach policy (AEROMLP) flown deterministically to randomised 6-DoF goals
// in the deployed loop (learning/reach_evaluation.hpp on learning/reach_task.hpp), over one or
// more inner loops (cross-evaluation). docs/learning.md ("Evaluation") has the command, the
// success definition and the figures. --help lists the options.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../cli_checks.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/learning/reach_evaluation.hpp"
#include "aeromanip/learning/reach_task.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_format.hpp"

namespace {

using namespace aeromanip;
constexpr double kDeg = 180.0 / 3.14159265358979323846;

struct Options {
  std::string policy;
  std::vector<std::string> inner_loops{"tde"};
  int goals = 1000;
  std::uint64_t seed = 20261217;
  int threads = 2;
  std::string json, csv;
  bool no_randomization = false;
  double payload_kg = -1;
  bool model_based = false;
  double goal_speed_max = 0;
  double goal_turn_rate_max = 0;
  aeromanip_apps::ControllerOptions controller;  // beyond the paper's (off by default)
};

struct LoopResult {
  std::string inner_loop;
  learning::ReachEvaluation eval;
  long long invalid_outputs = 0;
  double wall_s = 0;
};

// Task settings of the evaluation (the training task's, with the options applied).
template <typename Scalar>
learning::ReachTaskParams<Scalar> task_params(const Options& o, const std::string& loop) {
  learning::ReachTaskParams<Scalar> tp;
  tp.literal_estimator = loop == "tde-literal";
  tp.threads = o.threads;
  tp.plant.randomization.enabled = !o.no_randomization;
  tp.goal_speed_max_m_s = Scalar(o.goal_speed_max);
  tp.goal_turn_rate_max_rad_s = Scalar(o.goal_turn_rate_max);
  o.controller.apply(tp);
  if (o.payload_kg >= 0) {
    tp.plant.randomization.payload_at_reset = o.payload_kg > 0;
    if (o.payload_kg > 0)
      tp.plant.randomization.payload_mass_kg = {Scalar(o.payload_kg), Scalar(o.payload_kg)};
  }
  return tp;
}

// actor_for(e) is the outer loop of environment e (one shared stateless network, or one
// stateful model-based loop per environment); its update(x) is what the flight controller calls.
template <typename Inner, class ActorFor>
LoopResult evaluate(const Options& o, const std::string& name, ActorFor&& actor_for) {
  using Scalar = typename Inner::Scalar;
  LoopResult r;
  r.inner_loop = name;
  learning::ReachTask<Inner> task(task_params<Scalar>(o, name), o.goals);
  const auto t0 = std::chrono::steady_clock::now();
  r.eval = learning::evaluate_reach(
      task, o.seed,
      [&](const learning::BatchMatrix<Scalar>& obs, learning::BatchMatrix<Scalar>& a) {
        for (Eigen::Index e = 0; e < obs.cols(); ++e) {
          auto& actor = actor_for(e);
          const Eigen::Matrix<Scalar, ObservationLayout<3>::kSize, 1> x = obs.col(e);
          const auto out = actor.update(x);
          if (out.valid) {
            a.col(e) = out.action;
          } else {
            a.col(e).setZero();
            ++r.invalid_outputs;
          }
        }
      });
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

// Every inner loop of the options with actor_for (see evaluate()); make_actors() is called
// before each inner loop (fresh per-environment state).
template <class MakeActors>
std::vector<LoopResult> evaluate_all(const Options& o, const std::string& label,
                                     MakeActors&& make_actors) {
  std::vector<LoopResult> results;
  for (const std::string& l : o.inner_loops) {
    std::printf("eval_reach: %s over the %s inner loop, %d goals ...\n", label.c_str(), l.c_str(),
                o.goals);
    std::fflush(stdout);
    auto actor_for = make_actors();
    if (l == "pid")
      results.push_back(evaluate<CascadedPidController<float, 3>>(o, l, actor_for));
    else if (l == "indi")
      results.push_back(evaluate<IndiController<float, 3>>(o, l, actor_for));
    else
      results.push_back(evaluate<DelayEstimatorController<float, 3>>(o, l, actor_for));
  }
  return results;
}

// The table, the CSV and the JSON of the results. `d` is the policy file (nullptr: the
// model-based outer loop).
int report(const Options& o, const MlpFileData* d, const std::vector<LoopResult>& results) {
  std::printf(
      "\nsuccess: mean end-effector error over the last 1 s of a 5 s episode < 5 cm and < 10 "
      "deg\n%-10s %8s %6s %21s %21s %18s %8s\n",
      "inner", "success", "term.", "position p50/p90/p99", "angle p50/p90/p99", "mean error x,y,z",
      "reward");
  std::printf("%-10s %8s %6s %21s %21s %18s %8s\n", "loop", "[%]", "", "[cm]", "[deg]", "[cm]",
              "/step");
  nlohmann::json jl = nlohmann::json::array();
  const auto num = [](double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
  };
  for (const LoopResult& r : results) {
    const learning::ReachEvaluation& e = r.eval;
    // Mean final error in {W}, and in each goal's yaw frame (forward along the goal's heading,
    // left, up: the heading frame's axes up to its fixed turn), where offsets tied to the goal
    // do not average out over the goal yaws.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), mean_goal = Eigen::Vector3d::Zero();
    int n = 0;
    for (const auto& rec : e.records)
      if (!rec.terminated && rec.error_W.allFinite()) {
        mean += rec.error_W;
        const double c = std::cos(rec.goal_rpy_rad.z()), s = std::sin(rec.goal_rpy_rad.z());
        mean_goal += Eigen::Vector3d(c * rec.error_W.x() + s * rec.error_W.y(),
                                     -s * rec.error_W.x() + c * rec.error_W.y(), rec.error_W.z());
        ++n;
      }
    if (n > 0) {
      mean /= double(n);
      mean_goal /= double(n);
    } else {  // no episode ran its course: no mean (null in the JSON, nan in the table)
      mean.setConstant(std::numeric_limits<double>::quiet_NaN());
      mean_goal = mean;
    }
    const double p[3] = {e.position_quantile(0.5), e.position_quantile(0.9),
                         e.position_quantile(0.99)};
    const double a[3] = {e.angle_quantile(0.5), e.angle_quantile(0.9), e.angle_quantile(0.99)};
    std::printf("%-10s %8.1f %6d %6.1f/%6.1f/%7.1f %6.1f/%6.1f/%7.1f %5.1f,%5.1f,%5.1f %8.3f\n",
                r.inner_loop.c_str(), 100 * e.success_rate(), e.terminations, 100 * p[0],
                100 * p[1], 100 * p[2], kDeg * a[0], kDeg * a[1], kDeg * a[2], 100 * mean.x(),
                100 * mean.y(), 100 * mean.z(), e.mean_reward());
    jl.push_back(
        {{"inner_loop", r.inner_loop},
         {"episodes", e.episodes},
         {"success_rate", e.success_rate()},
         {"terminations", e.terminations},
         {"position_error_m", {{"median", num(p[0])}, {"p90", num(p[1])}, {"p99", num(p[2])}}},
         {"orientation_error_deg",
          {{"median", num(kDeg * a[0])}, {"p90", num(kDeg * a[1])}, {"p99", num(kDeg * a[2])}}},
         {"mean_error_W_m", {num(mean.x()), num(mean.y()), num(mean.z())}},
         {"mean_error_goal_yaw_frame_m",
          {num(mean_goal.x()), num(mean_goal.y()), num(mean_goal.z())}},
         {"mean_reward_per_step", num(e.mean_reward())},
         {"inner_loop_saturated_fraction", num(e.inner_saturated_fraction())},
         {"joint_torque_limit_fraction",
          {num(e.joint_torque_limit_fraction(0)), num(e.joint_torque_limit_fraction(1)),
           num(e.joint_torque_limit_fraction(2))}},
         {"invalid_policy_outputs", r.invalid_outputs},
         {"wall_s", r.wall_s}});
  }
  std::printf("(terminated episodes count as infinite error in the quantiles)\n");
  std::printf("\ntorque limits, share of the inner-loop ticks flown:\n%-10s %12s %26s\n", "inner",
              "inner loop", "joint 1 / 2 / 3 at the");
  std::printf("%-10s %12s %26s\n", "loop", "saturated", "servo's torque limit");
  for (const LoopResult& r : results) {
    const learning::ReachEvaluation& e = r.eval;
    std::printf("%-10s %11.1f%% %9.1f%% /%5.1f%% /%5.1f%%\n", r.inner_loop.c_str(),
                100 * e.inner_saturated_fraction(), 100 * e.joint_torque_limit_fraction(0),
                100 * e.joint_torque_limit_fraction(1), 100 * e.joint_torque_limit_fraction(2));
  }

  if (!o.csv.empty()) {
    std::ofstream f(o.csv);
    f << "inner_loop,episode,success,terminated,steps,position_m,angle_deg,ex_m,ey_m,ez_m,"
         "payload_kg,link_length_scale,goal_x_m,goal_y_m,goal_z_m,goal_roll_deg,goal_pitch_deg,"
         "goal_yaw_deg\n";
    for (const LoopResult& r : results)
      for (std::size_t i = 0; i < r.eval.records.size(); ++i) {
        const auto& c = r.eval.records[i];
        f << r.inner_loop << ',' << i << ',' << int(c.success) << ',' << int(c.terminated) << ','
          << c.steps << ',' << c.position_m << ',' << kDeg * c.angle_rad << ',' << c.error_W.x()
          << ',' << c.error_W.y() << ',' << c.error_W.z() << ',' << c.payload_kg << ','
          << c.link_length_scale << ',' << c.goal_W.x() << ',' << c.goal_W.y() << ','
          << c.goal_W.z() << ',' << kDeg * c.goal_rpy_rad.x() << ',' << kDeg * c.goal_rpy_rad.y()
          << ',' << kDeg * c.goal_rpy_rad.z() << '\n';
      }
    if (!f) {
      std::fprintf(stderr, "eval_reach: cannot write %s\n", o.csv.c_str());
      return 1;
    }
  }
  if (!o.json.empty()) {
    nlohmann::json j{{"policy", d ? nlohmann::json(o.policy) : nlohmann::json("model-based")},
                     {"actor_sizes", d ? nlohmann::json(d->sizes) : nlohmann::json(nullptr)},
                     {"dtype", d ? nlohmann::json(to_string(d->dtype)) : nlohmann::json(nullptr)},
                     {"goals", o.goals},
                     {"seed", o.seed},
                     {"randomization", !o.no_randomization},
                     {"goal_speed_max_m_s", o.goal_speed_max},
                     {"goal_turn_rate_max_rad_s", o.goal_turn_rate_max},
                     {"payload_kg", o.payload_kg >= 0 ? nlohmann::json(o.payload_kg)
                                                      : nlohmann::json("randomised")},
                     {"success_position_m", 0.05},
                     {"success_angle_deg", 10.0},
                     {"results", jl}};
    o.controller.report(j);
    std::ofstream f(o.json);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "eval_reach: cannot write %s\n", o.json.c_str());
      return 1;
    }
  }
  return 0;
}

template <class Actor>
int run(const Options& o, const MlpFileData& d) {
  std::unique_ptr<Actor> actor(new Actor());  // the paper's actor is too large for the stack
  const MlpLoadResult lr = load_policy(d, *actor);
  if (!lr.ok()) {
    std::fprintf(stderr, "eval_reach: %s: %s\n", o.policy.c_str(), lr.message.c_str());
    return 2;
  }
  Actor& shared = *actor;  // stateless: one network serves every environment
  return report(o, &d, evaluate_all(o, o.policy, [&] {
                  return [&shared](Eigen::Index) -> Actor& { return shared; };
                }));
}

// The hand-written model-based outer loop (pipeline/model_based_outer_loop.hpp) on the same
// goals: a reference for what the plant, the sensing and the inner loop allow without learning.
int run_model_based(const Options& o) {
  using Outer = ModelBasedOuterLoop<float, 3>;
  Outer::Params p;
  const auto tp = task_params<float>(o, o.inner_loops.front());
  p.arm = tp.plant.platform.arm;
  p.action = default_action_params(p.arm);
  p.dt_s = 1.0f / tp.policy_rate_Hz;
  if (const char* why = p.validate()) {
    std::fprintf(stderr, "eval_reach: model-based outer loop: %s\n", why);
    return 2;
  }
  std::vector<Outer> outers;
  return report(o, nullptr, evaluate_all(o, "model-based outer loop", [&] {
                  outers.assign(std::size_t(o.goals), Outer(p));  // zero integrals
                  return [&outers](Eigen::Index e) -> Outer& { return outers[std::size_t(e)]; };
                }));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Evaluate a reach policy deterministically in the deployed loop"};
  Options o;
  auto* policy_opt =
      app.add_option("--policy", o.policy, "policy file (AEROMLP, e.g. from train_ppo)")
          ->check(CLI::ExistingFile);
  app.add_flag("--model-based", o.model_based,
               "fly the hand-written model-based outer loop instead of a policy (a reference)")
      ->excludes(policy_opt);
  app.add_option("--inner-loop", o.inner_loops,
                 "inner loops to fly it over: tde (ours), pid, indi, tde-literal (the "
                 "estimator as the paper writes it); several for cross-evaluation (tde,pid,indi)")
      ->delimiter(',')
      ->check(CLI::IsMember({"tde", "pid", "indi", "tde-literal"}))
      ->capture_default_str();
  app.add_option("--goals", o.goals, "goals (episodes) per inner loop")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "evaluation seed (goals, plants, sensors)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "environment-stepping threads")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--json", o.json, "write the results as JSON to FILE");
  app.add_option("--csv", o.csv, "write one row per episode to FILE");
  app.add_flag("--no-randomization", o.no_randomization,
               "nominal plant and initial state (no domain randomisation)");
  app.add_option("--payload-kg", o.payload_kg,
                 "fixed payload mass for every episode (0: none; default: randomised)")
      ->check(CLI::Range(0.0, 2.0))
      ->check(aeromanip_apps::kFiniteNumber);
  aeromanip_apps::add_moving_goal_options(app, o.goal_speed_max, o.goal_turn_rate_max);
  aeromanip_apps::add_controller_options(app, o.controller);
  CLI11_PARSE(app, argc, argv);
  // The task's own validation (the options are range-checked and finite already).
  if (const char* why = task_params<float>(o, o.inner_loops.front()).validate()) {
    std::fprintf(stderr, "eval_reach: %s\n", why);
    return 2;
  }
  if (o.model_based) return run_model_based(o);
  if (o.policy.empty()) {
    std::fprintf(stderr, "eval_reach: --policy FILE or --model-based is required\n");
    return 2;
  }

  MlpFileData d;
  const MlpLoadResult rr = read_mlp_file(o.policy, d);
  if (!rr.ok()) {
    std::fprintf(stderr, "eval_reach: %s: %s\n", o.policy.c_str(), rr.message.c_str());
    return 2;
  }
  const std::vector<int> compact{33, 128, 128, 10}, paper{33, 512, 256, 128, 10};
  if (d.activation == Activation::kElu && d.sizes == compact) {
    if (d.dtype == MlpDtype::kBfloat16) return run<CompactActorBf16>(o, d);
    if (d.dtype == MlpDtype::kFloat32) return run<CompactActorf>(o, d);
  }
  if (d.activation == Activation::kElu && d.sizes == paper) {
    if (d.dtype == MlpDtype::kBfloat16) return run<PaperActorBf16>(o, d);
    if (d.dtype == MlpDtype::kFloat32) return run<PaperActorf>(o, d);
  }
  std::ostringstream s;
  for (int x : d.sizes) s << ' ' << x;
  std::fprintf(stderr,
               "eval_reach: %s: a %s ELU actor of sizes%s is not one this app is built for "
               "(33-128-128-10 or 33-512-256-128-10, float32 or bfloat16, ELU)\n",
               o.policy.c_str(), to_string(d.dtype), s.str().c_str());
  return 2;
}
