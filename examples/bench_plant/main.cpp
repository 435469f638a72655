// bench_plant: steps/s of our plant (sim::Plant) and of MuJoCo's mj_step on the same model
// (written by sim::write_mjcf from the same parameters), same integrator kind (Euler, implicit
// joint damping) and timestep (1/300 s, one physics step per call), single thread, in one run,
// repetitions alternated, medians reported; then batch throughput of step_batch on 1 and 2
// threads. Usage: bench_plant [--steps N] [--reps R] [--envs E] [--pin CPU] [--json FILE]
// --pin pins the single-thread part to one CPU (Linux); the batch part runs unpinned.
#include <sched.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "aeromanip/sim/batch.hpp"
#include "aeromanip/sim/plant.hpp"
#ifdef AEROMANIP_BENCH_WITH_MUJOCO
#include "mujoco_plant.hpp"
#endif

using namespace aeromanip;
using namespace aeromanip::sim;
using Clock = std::chrono::steady_clock;

namespace {
constexpr int kResetEvery = 3000;  // 10 s of flight, then back to the start state (both engines)

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <typename S>
double time_ours(Plant<S, 3>& plant, const PlantState<S, 3>& x0, int steps) {
  const Eigen::Matrix<S, 4, 1> thrust = plant.rotor_thrust_N();
  const Vector3<S> tau(S(0.05), S(-0.03), S(0.01));
  const auto t0 = Clock::now();
  for (int k = 0; k < steps; ++k) {
    if (k % kResetEvery == 0) plant.set_state(x0);
    plant.step(thrust, tau);
  }
  return steps / std::chrono::duration<double>(Clock::now() - t0).count();
}

const char* flags() {
#if defined(__AVX512F__)
  return "-O3 -march=native (AVX-512)";
#elif defined(__AVX2__)
  return "-O3 AVX2";
#else
  return "-O3 (SSE2 baseline)";
#endif
}
}  // namespace

int main(int argc, char** argv) {
  int steps = 200000, reps = 5, envs = 512, pin = -1;
  std::string json;
  CLI::App app{
      "bench_plant: steps/s of our plant against MuJoCo's mj_step on the same model, "
      "then batch throughput on 1 and 2 threads"};
  app.add_option("--steps", steps, "physics steps per repetition")->check(CLI::PositiveNumber);
  app.add_option("--reps", reps, "repetitions (alternated, medians reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--envs", envs, "environments of the batch part")->check(CLI::PositiveNumber);
  app.add_option("--pin", pin, "pin the single-thread part to this CPU (Linux)");
  app.add_option("--json", json, "also write the figures to this JSON file");
  CLI11_PARSE(app, argc, argv);
  if (steps < 1 || reps < 1 || envs < 1) return 2;

  // Same model for both engines: one randomised reset (payload in the gripper), Euler,
  // dt = 1/300 s, one physics step per call.
  PlantParams<double, 3> pp;
  pp.physics_substeps = 1;
  pp.integrator = Integrator::kSemiImplicitEuler;
  if (const char* err = pp.validate()) {
    std::fprintf(stderr, "invalid parameters: %s\n", err);
    return 1;
  }
  Plant<double, 3> ours(pp);
  ours.reset(1);
  const PlantState<double, 3> x0 = ours.state();
  PlantParams<float, 3> ppf;
  ppf.physics_substeps = 1;
  Plant<float, 3> ours_f(ppf);
  ours_f.reset(1);
  const PlantState<float, 3> x0f = ours_f.state();

  cpu_set_t all_cpus;
  sched_getaffinity(0, sizeof(all_cpus), &all_cpus);
  if (pin >= 0) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(static_cast<std::size_t>(pin), &one);
    if (sched_setaffinity(0, sizeof(one), &one) != 0)
      std::fprintf(stderr, "cannot pin to CPU %d\n", pin);
  }
  std::vector<double> r_ours, r_ours_f, r_mj, r_adapter;
#ifdef AEROMANIP_BENCH_WITH_MUJOCO
  mujoco_adapter::MujocoPlant<3> mj(ours);
  if (!mj.ok()) {
    std::fprintf(stderr, "MuJoCo model failed: %s\n", mj.error().c_str());
    return 1;
  }
  mjModel* m = mj.model();
  mjData* d = mj.data();
  std::vector<double> qpos0(d->qpos, d->qpos + m->nq), qvel0(d->qvel, d->qvel + m->nv);
  const Eigen::Vector4d hover = ours.rotor_thrust_N();
  const Eigen::Vector3d tau(0.05, -0.03, 0.01);
  // Raw mj_step: the rotor wrench and joint torques set once (constant), MuJoCo does the rest.
  mj.step(hover, tau);  // fills xfrc_applied / qfrc_applied through the adapter
#endif
  for (int r = 0; r < reps; ++r) {
    r_ours.push_back(time_ours(ours, x0, steps));
    r_ours_f.push_back(time_ours(ours_f, x0f, steps));
#ifdef AEROMANIP_BENCH_WITH_MUJOCO
    {
      const auto t0 = Clock::now();
      for (int k = 0; k < steps; ++k) {
        if (k % kResetEvery == 0) {
          mju_copy(d->qpos, qpos0.data(), m->nq);
          mju_copy(d->qvel, qvel0.data(), m->nv);
        }
        mj_step(m, d);
      }
      r_mj.push_back(steps / std::chrono::duration<double>(Clock::now() - t0).count());
    }
    {
      // The adapter: our motor lag + actuator model + mj_step (what a controller sees).
      const auto t0 = Clock::now();
      for (int k = 0; k < steps; ++k) {
        if (k % kResetEvery == 0) mj.set_state(x0);
        mj.step(hover, tau);
      }
      r_adapter.push_back(steps / std::chrono::duration<double>(Clock::now() - t0).count());
    }
#endif
  }

  sched_setaffinity(0, sizeof(all_cpus), &all_cpus);  // batch threads may use every CPU
  // Batch: envs environments (float, default 4 physics sub-steps per 300 Hz control step).
  PlantParams<float, 3> pb;
  std::vector<Plant<float, 3>> batch(static_cast<std::size_t>(envs), Plant<float, 3>(pb));
  std::vector<Eigen::Vector4f> thrust(static_cast<std::size_t>(envs));
  std::vector<Eigen::Vector3f> torque(static_cast<std::size_t>(envs), Eigen::Vector3f(0.05f, 0, 0));
  std::vector<StepStatus> status(static_cast<std::size_t>(envs));
  for (int i = 0; i < envs; ++i) {
    batch[static_cast<std::size_t>(i)].reset(static_cast<std::uint64_t>(i + 1));
    thrust[static_cast<std::size_t>(i)] = batch[static_cast<std::size_t>(i)].rotor_thrust_N();
  }
  const int batch_steps = std::max(1, steps / (envs * pb.physics_substeps) * 2);
  double batch_rate[3] = {0, 0, 0};
  for (int threads : {1, 2}) {
    BatchStepper pool(threads);
    std::vector<double> rr;
    for (int r = 0; r < reps; ++r) {
      for (int i = 0; i < envs; ++i)
        batch[static_cast<std::size_t>(i)].reset(static_cast<std::uint64_t>(i + 1));
      const auto t0 = Clock::now();
      for (int k = 0; k < batch_steps; ++k)
        step_batch(pool, batch.data(), thrust.data(), torque.data(), status.data(), envs);
      rr.push_back(double(batch_steps) * envs /
                   std::chrono::duration<double>(Clock::now() - t0).count());
    }
    batch_rate[threads] = median(rr);
  }

  const double ours_med = median(r_ours), ours_f_med = median(r_ours_f);
  const double mj_med = r_mj.empty() ? 0.0 : median(r_mj);
  const double ad_med = r_adapter.empty() ? 0.0 : median(r_adapter);
  std::printf(
      "bench_plant: quadrotor + 3-DoF arm + payload, nv = 9, Euler (implicit damping), "
      "dt = 1/300 s, no contacts; %d steps x %d reps, medians; flags %s\n",
      steps, reps, flags());
  std::printf(
      "| engine (single thread)                         | steps/s    | us/step | vs mj_step |\n");
  std::printf(
      "|------------------------------------------------|-----------:|--------:|-----------:|\n");
  const auto row = [&](const char* name, double rate) {
    if (rate <= 0) return;
    std::printf("| %-46s | %10.0f | %7.3f | %10s |\n", name, rate, 1e6 / rate,
                mj_med > 0 ? (std::to_string(rate / mj_med).substr(0, 5) + "x").c_str() : "n/a");
  };
  row("ours, double (motors + actuators + dynamics)", ours_med);
  row("ours, float", ours_f_med);
  row("MuJoCo 2.2.2 mj_step (forces held)", mj_med);
  row("MuJoCo adapter (our motors/actuators + mj_step)", ad_med);
  std::printf(
      "\n| batch (float, 4 sub-steps per 300 Hz step, %d envs) | env-steps/s | physics steps/s |\n",
      envs);
  std::printf(
      "|---------------------------------------------------|------------:|----------------:|\n");
  std::printf("| 1 thread                                          | %11.0f | %15.0f |\n",
              batch_rate[1], batch_rate[1] * pb.physics_substeps);
  std::printf("| 2 threads                                         | %11.0f | %15.0f |\n",
              batch_rate[2], batch_rate[2] * pb.physics_substeps);
  std::printf("2-thread speed-up: %.2fx\n", batch_rate[2] / batch_rate[1]);
  if (mj_med > 0)
    std::printf("ratio ours / mj_step (double, single thread): %.2f (goal >= 3)\n",
                ours_med / mj_med);

  if (!json.empty()) {
    const nlohmann::ordered_json out = {
        {"model", "quadrotor + 3-DoF arm + payload, nv 9, Euler, dt 1/300 s"},
        {"flags", flags()},
        {"steps", steps},
        {"reps", reps},
        {"ours_steps_per_s", ours_med},
        {"ours_float_steps_per_s", ours_f_med},
        {"mujoco_steps_per_s", mj_med},
        {"mujoco_adapter_steps_per_s", ad_med},
        {"ratio_ours_over_mujoco", mj_med > 0 ? ours_med / mj_med : 0.0},
        {"batch_envs", envs},
        {"batch_physics_substeps", pb.physics_substeps},
        {"batch_1thread_env_steps_per_s", batch_rate[1]},
        {"batch_2thread_env_steps_per_s", batch_rate[2]}};
    std::ofstream f(json);
    f << out.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json.c_str());
      return 1;
    }
  }
  return 0;
}
