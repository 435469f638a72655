// train_ppo: PPO on the paper's reach task in the deployed loop (learning/reach_task.hpp on
// learning/ppo.hpp); --help lists the options. Thin: the task, the trainer and the export live in
// the headers. docs/learning.md ("Training in the deployed loop") has the command and figures.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "../blas_runtime.hpp"
#include "../cli_checks.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/learning/checkpoint.hpp"
#include "aeromanip/learning/export.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/learning/reach_evaluation.hpp"
#include "aeromanip/learning/reach_task.hpp"
#include "aeromanip/policy/mlp_format.hpp"
#include "aeromanip/policy/mlp_header_export.hpp"

namespace {

using namespace aeromanip;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
// Process CPU time of all threads [s]: on a shared machine, wall time alone misleads.
double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

struct Options {
  std::string preset = "paper";
  std::string inner_loop = "tde";
  std::vector<int> actor_hidden, critic_hidden;
  int envs = 0, horizon = 0, minibatch = 0, epochs = 0;
  double bounds_coef = -1, soft_bound = -1;  // the bounds loss (default rl_games' 1e-4, 1.1)
  double lr = 0, lr_max = 0, kl_threshold = 0, gamma = 0, tau = 0, e_clip = 0, entropy_coef = -1;
  double sigma_init = std::nan("");
  double sigma_max = std::nan(""), sigma_max_end = std::nan("");  // exploration cap schedule
  int sigma_anneal = 0;
  double lr_max_end = std::nan("");  // learning-rate cap schedule: the cap at the end
  std::vector<int> lr_anneal;        // first and last iteration of the cap's move (this run's)
  double goal_speed_max = 0;         // moving goals in training (0: the paper's static goals)
  double goal_turn_rate_max = 0;     // turning moving goals (0: straight paths)
  aeromanip_apps::ControllerOptions controller;  // beyond the paper's (off by default)
  std::vector<double> reward_pos;  // r1, r2, r3, r4 of the position reward (default: the paper's)
  int iterations = 10;
  int threads = 1;
  int goldens = 16;
  std::uint64_t seed = 1;
  std::string out = "train_ppo_out";
  std::string json;
  std::string resume;
  int checkpoint_every = 0;
  int eval_every = 100;
  int eval_envs = 256;
  bool keep_evaluated = false;
  std::uint64_t eval_seed = 0xe7a1;
  bool no_randomization = false;
  bool privileged_critic = false;  // asymmetric critic (not the paper's)
  int freeze_input_stats = -1;  // freeze the observation statistics from this iteration of the run
};

// The presets: "paper" (the paper's sizes, ppo.hpp's defaults) and "cpu" (smaller networks and
// batch for a 2-core machine; docs/learning.md).
void apply_preset(Options& o, learning::PpoConfig& c, int& envs) {
  if (o.preset == "cpu") {
    c.actor_hidden = {128, 128};
    c.critic_hidden = {128, 128};
    envs = 512;
    c.horizon = 32;
    c.minibatch_size = 4096;
  } else {
    envs = 8192;  // 8192 x 32 = 262,144 samples per iteration, 32 minibatches of 8192
  }
  if (!o.actor_hidden.empty()) c.actor_hidden = o.actor_hidden;
  if (!o.critic_hidden.empty()) c.critic_hidden = o.critic_hidden;
  if (o.envs > 0) envs = o.envs;
  if (o.horizon > 0) c.horizon = o.horizon;
  if (o.minibatch > 0) c.minibatch_size = o.minibatch;
  if (o.epochs > 0) c.mini_epochs = o.epochs;
  if (o.lr > 0) c.adam.lr = o.lr;
  if (o.kl_threshold > 0) c.schedule.kl_threshold = o.kl_threshold;
  if (o.lr_max > 0) c.schedule.max_lr = o.lr_max;
  if (o.gamma > 0) c.gamma = o.gamma;
  if (o.tau > 0) c.tau = o.tau;
  if (o.e_clip > 0) c.loss.e_clip = o.e_clip;
  if (o.entropy_coef >= 0) c.loss.entropy_coef = o.entropy_coef;
  if (o.bounds_coef >= 0) c.loss.bounds_loss_coef = o.bounds_coef;
  if (o.soft_bound >= 0) c.loss.soft_bound = o.soft_bound;
  if (std::isfinite(o.sigma_init)) c.sigma_init = o.sigma_init;
  c.seed = o.seed;
}

// The exploration cap for iteration `it` of this run (counted from its start, after a resume
// too): log(sigma_max), moving geometrically to log(sigma_max_end) over sigma_anneal iterations;
// +inf without --sigma-max.
double log_std_cap(const Options& o, int it) {
  if (!std::isfinite(o.sigma_max)) return std::numeric_limits<double>::infinity();
  const double a = std::log(o.sigma_max);
  if (!std::isfinite(o.sigma_max_end) || o.sigma_anneal <= 0) return a;
  const double f = std::min(1.0, double(it) / double(o.sigma_anneal));
  return a + (std::log(o.sigma_max_end) - a) * f;
}

// The learning-rate cap for iteration `it` of this run (counted from its start, after a resume
// too): `max_lr` (--lr-max or the schedule's default) until the first iteration of --lr-anneal,
// then moving geometrically to --lr-max-end at its last, and --lr-max-end from there on.
double lr_cap(const Options& o, double max_lr, int it) {
  if (!std::isfinite(o.lr_max_end) || o.lr_anneal.size() != 2) return max_lr;
  const int a = o.lr_anneal[0], b = o.lr_anneal[1];
  if (it <= a) return max_lr;
  if (it >= b) return o.lr_max_end;
  const double f = double(it - a) / double(b - a);
  return std::exp(std::log(max_lr) + (std::log(o.lr_max_end) - std::log(max_lr)) * f);
}

// The rollout's and the update's element-wise work (the observation and loss passes, the ELU's
// backward) is compiled for the build's instruction set only; the GEMMs (OpenBLAS) and the ELU's
// forward (learning/elu_kernel.hpp) pick their kernels at run time either way. A baseline x86-64
// build on a CPU with AVX2 still leaves some speed on the table: say so once (docs/learning.md
// measures both presets).
void hint_instruction_set() {
#if defined(__x86_64__) && !defined(__AVX2__) && (defined(__GNUC__) || defined(__clang__))
  if (__builtin_cpu_supports("avx2"))
    std::printf(
        "train_ppo: this build targets baseline x86-64 and the CPU has AVX2%s: a build with "
        "-march=native (cmake --preset native) trains faster (1.1x the samples/s measured, "
        "docs/learning.md)\n",
        __builtin_cpu_supports("avx512f") ? " and AVX-512" : "");
#endif
}

// A log a resumed run appends to (an empty file gets a header, like a new one).
bool nonempty_file(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return !ec && n > 0;
}

// The best row of an existing eval_log.csv by the selection rule (highest success rate, ties: lower
// median position error), so that a resumed run keeps OUT/policy_best.amlp unless it beats it.
// false when the file has no readable row.
bool best_logged_evaluation(const std::string& path, double& success, double& p50,
                            long& iteration) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return false;  // header
  bool any = false;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream row(line);
    for (std::string field; std::getline(row, field, ',');) f.push_back(field);
    if (f.size() < 7) continue;  // a row cut short (a run stopped while writing it)
    char* end = nullptr;
    const long it = std::strtol(f[0].c_str(), &end, 10);
    const double s = std::strtod(f[4].c_str(), nullptr), q = std::strtod(f[6].c_str(), nullptr);
    if (end == f[0].c_str() || !std::isfinite(s)) continue;
    if (!any || s > success || (s == success && q < p50)) {
      success = s;
      p50 = q;
      iteration = it;
      any = true;
    }
  }
  return any;
}

std::string sizes_string(const std::vector<int>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s + "]";
}

template <typename Inner>
int train(const Options& o) {
  using Scalar = typename Inner::Scalar;
  using Task = learning::ReachTask<Inner>;
  learning::PpoConfig cfg;
  int envs = 0;
  Options opt = o;
  hint_instruction_set();
  aeromanip_apps::warn_pthreads_blas(aeromanip_apps::blas_runtime(), "train_ppo");
  apply_preset(opt, cfg, envs);
  cfg.rollout_threads = o.threads;  // the rollout's network passes split like the environments
  if (cfg.minibatch_size > cfg.horizon * envs) cfg.minibatch_size = cfg.horizon * envs;
  if (cfg.adam.lr > cfg.schedule.max_lr) {
    std::fprintf(stderr, "train_ppo: --lr %g exceeds --lr-max %g\n", cfg.adam.lr,
                 cfg.schedule.max_lr);
    return 2;
  }
  if (std::isfinite(o.lr_max_end) &&
      (o.lr_max_end > cfg.schedule.max_lr || o.lr_max_end < cfg.schedule.min_lr)) {
    std::fprintf(stderr, "train_ppo: --lr-max-end %g must lie in [%g, --lr-max %g]\n", o.lr_max_end,
                 cfg.schedule.min_lr, cfg.schedule.max_lr);
    return 2;
  }
  if (o.lr_anneal.size() == 2 && !(o.lr_anneal[0] >= 0 && o.lr_anneal[1] > o.lr_anneal[0])) {
    std::fprintf(stderr, "train_ppo: --lr-anneal %d,%d: expected 0 <= START < END\n",
                 o.lr_anneal[0], o.lr_anneal[1]);
    return 2;
  }

  learning::ReachTaskParams<Scalar> tp;
  tp.threads = o.threads;
  tp.plant.randomization.enabled = !o.no_randomization;
  tp.stagger_first_episodes = true;  // spread the time limits over the episode (reach_task.hpp)
  tp.goal_speed_max_m_s = Scalar(o.goal_speed_max);
  tp.goal_turn_rate_max_rad_s = Scalar(o.goal_turn_rate_max);
  o.controller.apply(tp);
  tp.literal_estimator = o.inner_loop == "tde-literal";
  if (o.reward_pos.size() == 4)
    tp.reward.pos = {Scalar(o.reward_pos[0]), Scalar(o.reward_pos[1]), Scalar(o.reward_pos[2]),
                     Scalar(o.reward_pos[3])};
  if (const char* why = Task::check(tp)) {
    std::fprintf(stderr, "train_ppo: %s\n", why);
    return 2;
  }
  if (tp.literal_estimator)
    std::printf(
        "train_ppo: the estimator as the paper writes it: H-hat from the raw command tau(t - L), "
        "no actuator model, no mixer feedback (not the project's default form)\n");
  if (o.goal_speed_max > 0)
    std::printf(
        "train_ppo: training goals move at up to %g m/s, turning at up to %g rad/s (not the "
        "paper's task)\n",
        o.goal_speed_max, o.goal_turn_rate_max);
  if (o.controller.heading_frame)
    std::printf(
        "train_ppo: the policy sees the heading frame, goal heading %g deg (not the "
        "paper's world frame)\n",
        o.controller.heading_deg);
  if (o.controller.goal_trim)
    std::printf("train_ppo: goal trim on, gains %g,%g 1/s (not the paper's controller)\n",
                o.controller.trim_gains[0], o.controller.trim_gains[1]);
  if (o.controller.calibrated_arm)
    std::printf("train_ppo: the controllers' kinematics know each episode's arm\n");
  if (o.controller.yaw_range_deg < 180)
    std::printf("train_ppo: yaw action in [-%g, %g] deg of the heading frame (not the full turn)\n",
                o.controller.yaw_range_deg, o.controller.yaw_range_deg);
  if (o.controller.joint_slew > 0)
    std::printf("train_ppo: joint reference slewed at %g rad/s (not the paper's controller)\n",
                o.controller.joint_slew);
  if (o.bounds_coef >= 0 || o.soft_bound >= 0)
    std::printf(
        "train_ppo: bounds loss %g sum max(|mu| - %g, 0)^2 (rl_games' default: 1e-4, 1.1)\n",
        cfg.loss.bounds_loss_coef, cfg.loss.soft_bound);
  if (o.reward_pos.size() == 4)
    std::printf("train_ppo: position reward %g exp(-%g d^2) + %g exp(-%g d^2) (not the paper's)\n",
                o.reward_pos[0], o.reward_pos[1], o.reward_pos[2], o.reward_pos[3]);
  Task task(tp, envs);
  if (o.privileged_critic) {
    cfg.privileged_size = task.privileged_size();
    std::printf(
        "train_ppo: asymmetric critic: it also sees each episode's domain-randomisation draw "
        "(%d inputs: payload mass, link-length, motor time-constant, joint stiffness and "
        "damping factors; not the paper's)\n",
        cfg.privileged_size);
  }
  learning::PpoTrainer<Scalar> trainer;
  if (!trainer.init(cfg, task.observation_size(), task.action_size(), task.num_envs())) {
    std::fprintf(stderr,
                 "train_ppo: invalid PPO settings (the minibatch %d must divide horizon %d x "
                 "envs %d)\n",
                 cfg.minibatch_size, cfg.horizon, envs);
    return 2;
  }
  if (const char* why = trainer.check_environment(task)) {
    std::fprintf(stderr, "train_ppo: %s\n", why);
    return 2;
  }
  const long long batch = trainer.batch_size();
  if (!o.resume.empty()) {
    if (const char* why = learning::load_checkpoint(o.resume, trainer)) {
      std::fprintf(stderr, "train_ppo: --resume %s: %s\n", o.resume.c_str(), why);
      return 2;
    }
    std::printf("train_ppo: resumed from %s at iteration %ld (%lld samples, lr %.3g)\n",
                o.resume.c_str(), trainer.iteration(), trainer.samples(), trainer.learning_rate());
  }
  if (std::isfinite(o.sigma_max) && std::isfinite(o.sigma_max_end) && o.sigma_anneal > 0) {
    std::printf("train_ppo: action std capped at %.4g, moving to %.4g over %d iterations\n",
                o.sigma_max, o.sigma_max_end, o.sigma_anneal);
  } else if (std::isfinite(o.sigma_max)) {
    std::printf("train_ppo: action std capped at %.4g\n", o.sigma_max);
  }
  if (std::isfinite(o.lr_max_end))
    std::printf(
        "train_ppo: learning rate capped at %.3g, moving to %.3g from iteration %d to %d of this "
        "run\n",
        cfg.schedule.max_lr, o.lr_max_end, o.lr_anneal[0], o.lr_anneal[1]);

  std::printf(
      "train_ppo: inner loop %s, actor %s, critic %s, %d envs x horizon %d = %lld "
      "samples/iteration, minibatch %d, %d epochs, lr %.3g (adaptive, at most %.3g), KL %.3g, "
      "seed %llu, %d thread(s)\n",
      o.inner_loop.c_str(), sizes_string(cfg.actor_hidden).c_str(),
      sizes_string(cfg.critic_hidden).c_str(), envs, cfg.horizon, batch, cfg.minibatch_size,
      cfg.mini_epochs, cfg.adam.lr, cfg.schedule.max_lr, cfg.schedule.kl_threshold,
      static_cast<unsigned long long>(o.seed), o.threads);

  // Probe: a few policy steps of the batched task with the networks' rollout forward, and the
  // forward + backward of one minibatch, scaled to one iteration.
  {
    learning::BatchMatrix<Scalar> obs, act;
    learning::BatchMatrix<Scalar> critic_in =
        learning::BatchMatrix<Scalar>::Zero(trainer.critic().inputs(), envs);
    learning::EnvStep<Scalar> st;
    task.reset(o.seed ^ 0x5deece66dULL, obs);
    act.setZero(task.action_size(), envs);
    const int probe_steps = 3;
    const auto t0 = Clock::now();
    for (int k = 0; k < probe_steps; ++k) {
      act = trainer.actor().forward(trainer.actor_parameters(), obs);
      critic_in.topRows(task.observation_size()) = obs;
      (void)trainer.critic().forward(trainer.critic_parameters(), critic_in);
      act = act.cwiseMax(Scalar(-1)).cwiseMin(Scalar(1));
      task.step(act, st);
      obs = st.obs;
    }
    const double t_step = seconds_since(t0) / probe_steps;
    const int M = cfg.minibatch_size;
    learning::BatchMatrix<Scalar> x =
        learning::BatchMatrix<Scalar>::Random(task.observation_size(), M);
    learning::BatchMatrix<Scalar> xc =
        learning::BatchMatrix<Scalar>::Random(trainer.critic().inputs(), M);
    learning::BatchMatrix<Scalar> dmu =
        learning::BatchMatrix<Scalar>::Random(task.action_size(), M);
    learning::BatchMatrix<Scalar> dv = learning::BatchMatrix<Scalar>::Random(1, M);
    std::vector<Scalar> ga(trainer.actor().parameter_count()),
        gc(trainer.critic().parameter_count());
    const auto t1 = Clock::now();
    (void)trainer.actor().forward(trainer.actor_parameters(), x);
    trainer.actor().backward(trainer.actor_parameters(), x, dmu, ga.data());
    (void)trainer.critic().forward(trainer.critic_parameters(), xc);
    trainer.critic().backward(trainer.critic_parameters(), xc, dv, gc.data());
    const double t_mb = seconds_since(t1);
    const double per_it =
        cfg.horizon * t_step + double(cfg.mini_epochs) * double(batch / cfg.minibatch_size) * t_mb;
    std::printf(
        "probe: %.1f ms per batched policy step (%d envs, networks included), %.1f ms per "
        "minibatch update -> expected %.1f s per iteration, %.0f s (%.1f min) for %d "
        "iterations\n",
        1e3 * t_step, envs, 1e3 * t_mb, per_it, per_it * o.iterations, per_it * o.iterations / 60.0,
        o.iterations);
    std::fflush(stdout);
  }

  const std::string csv_path = o.out + "/train_log.csv";
  // A resumed run appends to the log of the run it continues (same --out).
  const bool append = !o.resume.empty() && nonempty_file(csv_path);
  std::FILE* csv = std::fopen(csv_path.c_str(), append ? "a" : "w");
  if (!csv) {
    std::fprintf(stderr, "train_ppo: cannot open %s (does --out exist?)\n", csv_path.c_str());
    return 2;
  }
  if (!append)
    std::fprintf(csv,
                 "iteration,wall_s,cpu_s,samples,samples_per_s,mean_reward,mean_return,mean_length,"
                 "episodes,success_rate,actor_loss,critic_loss,entropy,kl,clip_fraction,grad_norm,"
                 "lr\n");
  // A resumed run restarts its environments with a seed of its own (learning/checkpoint.hpp).
  trainer.reset(task, o.seed + std::uint64_t(trainer.iteration()));
  const std::string ckpt = o.out + "/checkpoint.bin";
  const std::string amlp_now = o.out + "/policy.amlp";  // rewritten at every checkpoint
  {
    long long e0, s0;
    task.take_episode_counts(e0, s0);
  }
  // Export: the actor with its observation statistics, goldens on raw observations of the last
  // rollout (spread over the batch); AEROMLP and a generated C++ header.
  const auto export_policy = [&](const std::string& amlp_path, const std::string& hpp_path) {
    const int ng = std::max(1, std::min({o.goldens, int(batch), cfg.minibatch_size, 256}));
    learning::BatchMatrix<Scalar> golden(task.observation_size(), ng);
    for (int j = 0; j < ng; ++j)
      golden.col(j) = trainer.batch_observations().col(Eigen::Index(j) * (batch / ng));
    const MlpFileData d = learning::export_actor(trainer, golden);
    if (!write_mlp_file(amlp_path, d)) {
      std::fprintf(stderr, "train_ppo: cannot write %s\n", amlp_path.c_str());
      return false;
    }
    if (hpp_path.empty()) return true;
    const std::string h = export_cpp_header(d, "trained_policy", "train_ppo");
    std::ofstream f(hpp_path);
    f << h;
    if (h.empty() || !f) {
      std::fprintf(stderr, "train_ppo: cannot write %s\n", hpp_path.c_str());
      return false;
    }
    return true;
  };

  // Deterministic evaluation every --eval-every iterations: --eval-envs episodes of the trainer's
  // mean action (clipped to [-1, 1]) from a fixed seed that training never uses; the policy with
  // the best success rate so far (ties: lower median position error) is kept as policy_best.amlp.
  std::unique_ptr<Task> eval_task;
  std::FILE* eval_csv = nullptr;
  const std::string eval_path = o.out + "/eval_log.csv";
  if (o.eval_every > 0) {
    learning::ReachTaskParams<Scalar> ep = tp;
    ep.stagger_first_episodes = false;
    ep.goal_speed_max_m_s = 0;  // the evaluation is the paper's task: static goals
    ep.goal_turn_rate_max_rad_s = 0;
    eval_task = std::make_unique<Task>(ep, o.eval_envs);
    const bool eval_append = !o.resume.empty() && nonempty_file(eval_path);
    eval_csv = std::fopen(eval_path.c_str(), eval_append ? "a" : "w");
    if (!eval_csv) {
      std::fprintf(stderr, "train_ppo: cannot open %s\n", eval_path.c_str());
      return 2;
    }
    if (!eval_append)
      std::fprintf(eval_csv,
                   "iteration,wall_s,samples,episodes,success_rate,terminations,position_p50_m,"
                   "position_p90_m,angle_p50_deg,angle_p90_deg\n");
  }
  double best_success = -1, best_p50 = 0, last_eval_success = std::nan("");
  long best_iteration = -1;
  // A resumed run continues the selection of the run it continues: the best evaluation logged
  // so far (whose policy is OUT/policy_best.amlp) stays the best unless an evaluation beats it.
  if (eval_csv && !o.resume.empty() && std::filesystem::exists(o.out + "/policy_best.amlp") &&
      best_logged_evaluation(eval_path, best_success, best_p50, best_iteration)) {
    std::printf(
        "train_ppo: best evaluation so far %.1f%% at iteration %ld (%s/policy_best.amlp is kept "
        "unless an evaluation beats it)\n",
        100 * best_success, best_iteration, o.out.c_str());
  }
  const auto evaluate = [&](double wall) {
    learning::BatchMatrix<Scalar> mu;
    const learning::ReachEvaluation r = learning::evaluate_reach(
        *eval_task, o.eval_seed,
        [&](const learning::BatchMatrix<Scalar>& obs, learning::BatchMatrix<Scalar>& a) {
          trainer.deterministic_action(obs, mu);
          a = mu.cwiseMax(Scalar(-1)).cwiseMin(Scalar(1));
        });
    const double deg = 180.0 / 3.14159265358979323846;
    const double p50 = r.position_quantile(0.5);
    std::printf(
        "eval it %ld: success %.1f%% of %d, %d terminated, position p50 %.3f m p90 %.3f m, "
        "angle p50 %.1f deg\n",
        trainer.iteration(), 100 * r.success_rate(), r.episodes, r.terminations, p50,
        r.position_quantile(0.9), deg * r.angle_quantile(0.5));
    std::fprintf(eval_csv, "%ld,%.3f,%lld,%d,%.6g,%d,%.6g,%.6g,%.6g,%.6g\n", trainer.iteration(),
                 wall, trainer.samples(), r.episodes, r.success_rate(), r.terminations, p50,
                 r.position_quantile(0.9), deg * r.angle_quantile(0.5),
                 deg * r.angle_quantile(0.9));
    std::fflush(eval_csv);
    last_eval_success = r.success_rate();
    if (o.keep_evaluated) {
      const std::string snap =
          o.out + "/evaluated/policy_" + std::to_string(trainer.iteration()) + ".amlp";
      if (!export_policy(snap, "")) return false;
    }
    if (r.success_rate() > best_success || (r.success_rate() == best_success && p50 < best_p50)) {
      best_success = r.success_rate();
      best_p50 = p50;
      best_iteration = trainer.iteration();
      if (!export_policy(o.out + "/policy_best.amlp", "")) return false;
    }
    return true;
  };

  const auto t_start = Clock::now();
  const double cpu_start = cpu_seconds();
  const long long samples_start = trainer.samples();  // > 0 after --resume
  learning::PpoIterationStats last;
  double last_sps = 0, last_success = std::nan("");
  bool any_success = false;  // some iteration ended an episode (the success column is defined)
  for (int it = 0; it < o.iterations; ++it) {
    const auto ti = Clock::now();
    trainer.set_log_std_max(log_std_cap(o, it));
    trainer.set_max_learning_rate(lr_cap(o, cfg.schedule.max_lr, it));  // also after --resume
    if (it == o.freeze_input_stats) {
      trainer.set_input_statistics_frozen(true);
      std::printf("train_ppo: observation statistics frozen from iteration %ld on\n",
                  trainer.iteration() + 1);
    }
    last = trainer.iterate(task);
    const double dt = seconds_since(ti), wall = seconds_since(t_start);
    long long episodes, successes;
    task.take_episode_counts(episodes, successes);
    last_success = episodes > 0 ? double(successes) / double(episodes) : std::nan("");
    any_success = any_success || episodes > 0;
    last_sps = double(batch) / dt;
    const double eta = wall / (it + 1) * (o.iterations - it - 1);
    std::printf(
        "it %4ld  %9.0f samples/s  reward/step %8.4f  return %9.3f  success %5.1f%% "
        "(%lld ep)  lr %.2e  KL %.4f  ETA %.0f s\n",
        last.iteration, last_sps, last.mean_reward, last.mean_return, 100 * last_success, episodes,
        last.lr, last.kl, eta);
    std::fflush(stdout);
    std::fprintf(
        csv,
        "%ld,%.3f,%.3f,%lld,%.1f,%.6g,%.6g,%.6g,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
        last.iteration, wall, cpu_seconds() - cpu_start, last.samples, last_sps, last.mean_reward,
        last.mean_return, last.mean_length, episodes, last_success, last.actor_loss,
        last.critic_loss, last.entropy, last.kl, last.clip_fraction, last.grad_norm, last.lr);
    std::fflush(csv);
    const bool last_it = it + 1 == o.iterations;
    if (last_it || (o.checkpoint_every > 0 && (it + 1) % o.checkpoint_every == 0)) {
      if (!learning::save_checkpoint(ckpt, trainer)) {
        std::fprintf(stderr, "train_ppo: cannot write %s\n", ckpt.c_str());
        return 1;
      }
      if (!export_policy(amlp_now, "")) return 1;
    }
    if (eval_task && (last_it || (it + 1) % o.eval_every == 0)) {
      if (!evaluate(seconds_since(t_start))) return 1;
    }
  }
  std::fclose(csv);
  if (eval_csv) std::fclose(eval_csv);
  const double wall = seconds_since(t_start);
  const double cpu = cpu_seconds() - cpu_start;
  const double run_samples = double(trainer.samples() - samples_start);

  const std::string& amlp = amlp_now;
  const std::string hpp = o.out + "/policy.hpp";
  if (!export_policy(amlp, hpp)) return 1;
  // Learning curve against wall time (gnuplot, when installed): PNG and SVG next to the log.
  const std::string gp = o.out + "/learning_curve.gp";
  {
    std::ofstream f(gp);
    f << "set datafile separator ','\nset key autotitle columnhead\nset xlabel 'wall time [s]'\n"
         "set ylabel 'mean reward per step'\nset y2label 'success rate'\nset y2tics\n"
         "set grid\nplot_it = \"plot '"
      << csv_path << "' using 2:6 with lines title 'reward / step'"
      << (any_success ? ", '' using 2:10 axes x1y2 with lines title 'success rate'" : "")
      << "\"\nset terminal pngcairo size 900,500\nset output '" << o.out
      << "/learning_curve.png'\neval(plot_it)\nset terminal svg size 900,500\n"
      << "set output '" << o.out << "/learning_curve.svg'\neval(plot_it)\n";
  }
  const bool plotted = std::system(("gnuplot '" + gp + "' 2>/dev/null").c_str()) == 0;
  std::printf(
      "train_ppo: %ld iterations, %lld samples in %.1f s wall, %.1f s CPU (%.0f samples/s "
      "wall, %.0f per CPU-second); wrote %s and %s\n",
      last.iteration, last.samples, wall, cpu, run_samples / wall, run_samples / cpu,
      csv_path.c_str(), amlp.c_str());
  if (!o.json.empty()) {
    nlohmann::json j{
        {"inner_loop", o.inner_loop},
        {"preset", o.preset},
        {"actor_hidden", cfg.actor_hidden},
        {"critic_hidden", cfg.critic_hidden},
        {"privileged_critic_inputs", cfg.privileged_size},
        {"num_envs", envs},
        {"horizon", cfg.horizon},
        {"minibatch_size", cfg.minibatch_size},
        {"mini_epochs", cfg.mini_epochs},
        {"seed", o.seed},
        {"threads", o.threads},
        {"goal_speed_max_m_s", o.goal_speed_max},
        {"goal_turn_rate_max_rad_s", o.goal_turn_rate_max},
        {"iterations", last.iteration},
        {"samples", last.samples},
        {"wall_s", wall},
        {"samples_per_s", run_samples / wall},
        {"cpu_s", cpu},
        {"samples_per_cpu_s", run_samples / cpu},
        {"last_samples_per_s", last_sps},
        {"mean_reward", last.mean_reward},
        {"mean_return", std::isfinite(last.mean_return) ? nlohmann::json(last.mean_return)
                                                        : nlohmann::json(nullptr)},
        {"success_rate",
         std::isfinite(last_success) ? nlohmann::json(last_success) : nlohmann::json(nullptr)},
        {"kl", last.kl},
        {"lr", last.lr},
        {"lr_max", cfg.schedule.max_lr},
        {"lr_max_end",
         std::isfinite(o.lr_max_end) ? nlohmann::json(o.lr_max_end) : nlohmann::json(nullptr)},
        {"lr_anneal",
         o.lr_anneal.size() == 2 ? nlohmann::json(o.lr_anneal) : nlohmann::json(nullptr)},
        {"bounds_loss_coef", cfg.loss.bounds_loss_coef},
        {"soft_bound", cfg.loss.soft_bound},
        {"freeze_obs_stats_after", o.freeze_input_stats >= 0 ? nlohmann::json(o.freeze_input_stats)
                                                             : nlohmann::json(nullptr)},
        {"sigma_mean",
         [&] {
           double m = 0.0;
           for (int a = 0; a < trainer.action_size(); ++a)
             m += std::exp(double(trainer.log_std()(a)));
           return m / trainer.action_size();
         }()},
        {"action_std",
         [&] {
           std::vector<double> v;
           for (int a = 0; a < trainer.action_size(); ++a)
             v.push_back(std::exp(double(trainer.log_std()(a))));
           return v;
         }()},
        {"sigma_max_last", std::isfinite(trainer.log_std_max())
                               ? nlohmann::json(std::exp(trainer.log_std_max()))
                               : nlohmann::json(nullptr)},
        {"eval_success_rate", std::isfinite(last_eval_success) ? nlohmann::json(last_eval_success)
                                                               : nlohmann::json(nullptr)},
        {"best_eval_success_rate",
         best_success >= 0 ? nlohmann::json(best_success) : nlohmann::json(nullptr)},
        {"best_eval_iteration", best_iteration},
        {"policy", amlp},
        {"checkpoint", ckpt},
        {"header", hpp},
        {"plotted", plotted},
        {"log", csv_path}};
    o.controller.report(j);
    std::ofstream f(o.json);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "train_ppo: cannot write %s\n", o.json.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"PPO on the paper's reach task, in the deployed loop (controller + simulator)"};
  Options o;
  app.add_option("--preset", o.preset,
                 "paper: the paper's settings ([512,256,128] actor and critic, 8192 envs, "
                 "horizon 32, minibatch 8192); cpu: [128,128], 512 envs, horizon 32, minibatch "
                 "4096")
      ->check(CLI::IsMember({"paper", "cpu"}))
      ->capture_default_str();
  app.add_option("--inner-loop", o.inner_loop,
                 "tde (ours), pid, indi, or tde-literal (the estimator as the paper writes it: "
                 "raw tau(t - L) fed back, no actuator model)")
      ->check(CLI::IsMember({"tde", "pid", "indi", "tde-literal"}))
      ->capture_default_str();
  app.add_option("--iterations", o.iterations, "PPO iterations to run (more after --resume)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--seed", o.seed, "trainer and environment seed")->capture_default_str();
  app.add_option("--out", o.out,
                 "output folder (train_log.csv, policy.amlp, checkpoint.bin); created")
      ->capture_default_str();
  app.add_option("--json", o.json, "write the final figures as JSON to FILE");
  app.add_option("--threads", o.threads,
                 "threads of the rollout: environment stepping and the network passes")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--actor-hidden", o.actor_hidden, "actor hidden sizes (overrides the preset)")
      ->delimiter(',');
  app.add_option("--critic-hidden", o.critic_hidden, "critic hidden sizes (overrides the preset)")
      ->delimiter(',');
  app.add_option("--envs", o.envs, "environments (overrides the preset)")
      ->check(CLI::PositiveNumber);
  app.add_option("--horizon", o.horizon, "rollout horizon (default 32)")
      ->check(CLI::PositiveNumber);
  app.add_option("--minibatch", o.minibatch, "minibatch size (must divide envs x horizon)")
      ->check(CLI::Range(2, 1 << 24));
  app.add_option("--epochs", o.epochs, "mini-epochs (default 4)")->check(CLI::PositiveNumber);
  app.add_option("--lr", o.lr, "initial learning rate (default 1e-4, adaptive)")
      ->check(CLI::PositiveNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--kl-threshold", o.kl_threshold, "adaptive-lr KL threshold (default 0.008)")
      ->check(CLI::PositiveNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--lr-max", o.lr_max,
                 "upper bound of the adaptive learning rate (default 1e-2, rl_games'; the initial "
                 "--lr must not exceed it)")
      ->check(CLI::Range(1e-6, 1.0))
      ->check(aeromanip_apps::kFiniteNumber);
  auto* lr_end_opt =
      app.add_option("--lr-max-end", o.lr_max_end,
                     "learning-rate cap schedule: the cap moves geometrically from --lr-max to "
                     "this over the iterations of --lr-anneal (not the paper's; none by default)")
          ->check(CLI::Range(1e-6, 1.0))
          ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--lr-anneal", o.lr_anneal,
                 "START,END: the iterations of this run over which the cap moves to --lr-max-end")
      ->delimiter(',')
      ->expected(2)
      ->needs(lr_end_opt);
  lr_end_opt->needs(app.get_option("--lr-anneal"));
  app.add_option("--gamma", o.gamma, "discount (default 0.99)")
      ->check(CLI::Range(0.0, 1.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--tau", o.tau,
                 "GAE lambda (default 0.95, rl_games' usual value; reach-task runs collapse after "
                 "their peak less often with 1: docs/learning.md)")
      ->check(CLI::Range(0.0, 1.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--clip", o.e_clip, "PPO clip (default 0.1)")
      ->check(CLI::PositiveNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--entropy-coef", o.entropy_coef, "entropy coefficient (default 0)")
      ->check(CLI::NonNegativeNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--sigma-init", o.sigma_init,
                 "initial log standard deviation of the actions (default 0: std 1)")
      ->check(CLI::Range(-5.0, 1.0))
      ->check(aeromanip_apps::kFiniteNumber);
  auto* sigma_max_opt =
      app.add_option("--sigma-max", o.sigma_max,
                     "cap on every action standard deviation from the start of this run (none by "
                     "default)")
          ->check(CLI::Range(1e-3, 10.0))
          ->check(aeromanip_apps::kFiniteNumber);
  auto* sigma_end_opt =
      app.add_option("--sigma-max-end", o.sigma_max_end,
                     "cap reached after --sigma-anneal iterations (geometric from --sigma-max)")
          ->check(CLI::Range(1e-3, 10.0))
          ->needs(sigma_max_opt)
          ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--sigma-anneal", o.sigma_anneal,
                 "iterations over which the cap moves from --sigma-max to --sigma-max-end")
      ->check(CLI::Range(1, 100000000))
      ->needs(sigma_end_opt);
  sigma_end_opt->needs(app.get_option("--sigma-anneal"));
  aeromanip_apps::add_moving_goal_options(app, o.goal_speed_max, o.goal_turn_rate_max,
                                          "; the periodic evaluation stays static");
  aeromanip_apps::add_controller_options(app, o.controller);
  app.add_option("--reward-pos", o.reward_pos,
                 "r1,r2,r3,r4 of the position reward r1 exp(-r2 d^2) + r3 exp(-r4 d^2) instead of "
                 "the paper's 10,10,2,2 (an experiment: the shipped policies use the paper's)")
      ->delimiter(',')
      ->expected(4)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--goldens", o.goldens, "golden vectors in the exported file")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--checkpoint-every", o.checkpoint_every,
                 "also write OUT/checkpoint.bin every N iterations (always at the end)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--resume", o.resume, "continue from a checkpoint of the same configuration")
      ->check(CLI::ExistingFile);
  app.add_option("--eval-every", o.eval_every,
                 "deterministic evaluation every N iterations (0: off); OUT/eval_log.csv, "
                 "OUT/policy_best.amlp")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--eval-envs", o.eval_envs, "episodes per evaluation")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_flag("--keep-evaluated", o.keep_evaluated,
               "also keep every evaluated policy as OUT/evaluated/policy_<iteration>.amlp");
  app.add_option("--eval-seed", o.eval_seed, "seed of the evaluation episodes")
      ->capture_default_str();
  app.add_flag("--no-randomization", o.no_randomization,
               "nominal plant and initial state (no domain randomisation)");
  app.add_option("--bounds-coef", o.bounds_coef,
                 "coefficient of the bounds loss on the mean action (default 1e-4, rl_games')")
      ->check(CLI::NonNegativeNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--soft-bound", o.soft_bound,
                 "soft bound of the bounds loss (default 1.1, rl_games'; 0 makes it an L2 penalty "
                 "on the mean action)")
      ->check(CLI::NonNegativeNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--freeze-obs-stats", o.freeze_input_stats,
                 "stop updating the observation normaliser after N iterations of this run (an "
                 "experiment; rl_games updates it throughout)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--privileged-critic", o.privileged_critic,
               "asymmetric critic: the critic also sees each episode's domain-randomisation draw "
               "(payload mass, link-length, motor and joint factors), the policy does not (not the "
               "paper's)");
  CLI11_PARSE(app, argc, argv);

  std::error_code ec;
  std::filesystem::create_directories(o.keep_evaluated ? o.out + "/evaluated" : o.out, ec);
  if (ec) {
    std::fprintf(stderr, "train_ppo: cannot create %s: %s\n", o.out.c_str(), ec.message().c_str());
    return 2;
  }
  if (o.inner_loop == "pid") return train<CascadedPidController<float, 3>>(o);
  if (o.inner_loop == "indi") return train<IndiController<float, 3>>(o);
  return train<DelayEstimatorController<float, 3>>(o);
}
