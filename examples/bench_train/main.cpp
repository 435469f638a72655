// bench_train: one PPO minibatch update (forward, losses, backward, gradient clipping, Adam) of
// the paper's actor 33-[512, 256, 128]-10 and critic 33-[512, 256, 128]-1 (ELU) on 8192 samples,
// ours (include/aeromanip/learning/) against libtorch in the same process, plus the rollout-side
// cost of the networks (normalise, actor + critic forward, sample) per batched policy step.
// Google Benchmark runs the cases (randomly interleaved by default, wall-clock time); a table of
// medians and ratios follows, and --json FILE writes the figures. docs/learning.md has the
// command and the measured table.
//
// The whole rollout step (ours_rollout_policy): the trainer's own collection
// (PpoTrainer::collect) with the paper's networks and horizon on the batched reach task in the
// deployed loop (learning/reach_task.hpp: 3 ticks of the estimator inner loop with allocation,
// plant and sensors, reward, termination), on --threads threads.
//
//   bench_train [--json FILE] [--threads 2] [--samples 8192] [--rollout-envs 1024,8192]
//               [--policy-envs 1024] [--no-torch]
//               [google-benchmark flags, e.g. --benchmark_repetitions=9]
#include <benchmark/benchmark.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../blas_runtime.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/learning/adam.hpp"
#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/gaussian_policy.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/learning/ppo_loss.hpp"
#include "aeromanip/learning/reach_task.hpp"
#include "aeromanip/learning/running_mean_std.hpp"
#ifdef AEROMANIP_BENCH_HAVE_TORCH
#include "torch_peer.hpp"
#endif
#ifdef _OPENMP
#include <omp.h>
#endif

#ifndef AEROMANIP_BENCH_FLAGS
#define AEROMANIP_BENCH_FLAGS "unknown"
#endif
#ifndef AEROMANIP_BENCH_GEMM
#define AEROMANIP_BENCH_GEMM "Eigen"
#endif

namespace {

using aeromanip::Activation;
using namespace aeromanip::learning;
using Matrix = BatchMatrix<float>;
using Vector = BatchVector<float>;

constexpr int kObs = 33, kAct = 10;
const std::vector<int> kHidden = {512, 256, 128};

// ---------------------------------------------------------------- BLAS threads (run time)
std::string blas_description(int threads) {
  const aeromanip_apps::BlasRuntime b = aeromanip_apps::blas_runtime(threads);
  aeromanip_apps::warn_pthreads_blas(b, "bench_train");
  if (!b.found) return "no OpenBLAS in the process";
  return "OpenBLAS " + b.config + (b.core.empty() ? "" : ", core " + b.core);
}

// ---------------------------------------------------------------- our side
struct Ours {
  BatchedMlp<float> actor, critic;
  Vector params, grads;
  std::size_t na = 0;
  Adam<float> adam;
  PpoLossParams lp;
  RunningMeanStd obs_rms, value_rms;
  Matrix x, actions, old_mu, old_sigma, d_mu, d_v, xr, xn_r, act_r, v_r;
  Vector old_nlp, old_v, adv, ret, d_ls, nl_r;
  aeromanip::sim::Rng rng{5};

  Ours(int n, int max_rollout) {
    std::vector<int> as{kObs}, cs{kObs};
    as.insert(as.end(), kHidden.begin(), kHidden.end());
    cs.insert(cs.end(), kHidden.begin(), kHidden.end());
    as.push_back(kAct);
    cs.push_back(1);
    const int max_batch = std::max(n, max_rollout);
    actor.init(as, Activation::kElu, max_batch);
    critic.init(cs, Activation::kElu, max_batch);
    na = actor.parameter_count();
    params.setZero(Eigen::Index(na + kAct + critic.parameter_count()));
    grads.setZero(params.size());
    actor.initialize(params.data(), rng);
    critic.initialize(params.data() + na + kAct, rng);
    params.segment(Eigen::Index(na), kAct).setConstant(-0.5f);
    adam.init(std::size_t(params.size()), AdamParams{});
    obs_rms.init(kObs);
    value_rms.init(1);
    // a minibatch as a rollout would leave it: normalised observations, actions sampled from a
    // slightly older policy, normalised values and returns, normalised advantages
    x.resize(kObs, n);
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = rng.normal<float>();
    const Matrix mu = actor.forward(params.data(), x);
    const Matrix v = critic.forward(params.data() + na + kAct, x);
    old_mu = mu;
    old_sigma.setConstant(kAct, n, std::exp(-0.5f));
    actions.resize(kAct, n);
    for (Eigen::Index i = 0; i < actions.size(); ++i) {
      actions(i) = old_mu(i) + old_sigma(i) * rng.normal<float>();
    }
    old_nlp.resize(n);
    gaussian_neglogp<float>(actions, old_mu, params.segment(Eigen::Index(na), kAct), old_nlp);
    old_v = v.row(0).transpose();
    adv.resize(n);
    ret.resize(n);
    for (int j = 0; j < n; ++j) {
      adv(j) = rng.normal<float>();
      ret(j) = old_v(j) + 0.3f * rng.normal<float>();
    }
    d_mu.setZero(kAct, n);
    d_v.setZero(1, n);
    d_ls.setZero(kAct);
    xr.setZero(kObs, max_rollout);
    for (Eigen::Index i = 0; i < xr.size(); ++i) xr(i) = 3.0f * rng.normal<float>();
    xn_r.setZero(kObs, max_rollout);
    act_r.setZero(kAct, max_rollout);
    v_r.setZero(1, max_rollout);
    nl_r.setZero(max_rollout);
  }

  void set_elu_kernel(EluKernel k) {
    actor.set_elu_kernel(k);
    critic.set_elu_kernel(k);
  }

  double update() {
    const float* cp = params.data() + na + kAct;
    const auto mu = actor.forward(params.data(), x);
    const auto v = critic.forward(cp, x);
    const auto ls = params.segment(Eigen::Index(na), kAct);
    const PpoLosses l = ppo_loss<float>(lp, mu, ls, v, actions, old_nlp, old_v, adv, ret, old_mu,
                                        old_sigma, d_mu, d_ls, d_v);
    actor.backward(params.data(), x, d_mu, grads.data());
    critic.backward(cp, x, d_v, grads.data() + na + kAct);
    grads.segment(Eigen::Index(na), kAct) = d_ls;
    clip_gradient_norm(grads.data(), std::size_t(grads.size()), 1.0);
    adam.step(params.data(), grads.data());
    return l.total;
  }

  // What the trainer does per policy step for n environments, apart from the environments.
  void rollout_forward(int n) {
    auto xn = xn_r.leftCols(n);
    obs_rms.normalize(xr.leftCols(n), xn);
    const auto mu = actor.forward(params.data(), xn);
    const auto v = critic.forward(params.data() + na + kAct, xn);
    auto vd = v_r.leftCols(n);
    value_rms.denormalize(v, vd);
    auto a = act_r.leftCols(n);
    auto nl = nl_r.head(n);
    const auto ls = params.segment(Eigen::Index(na), kAct);
    gaussian_sample<float>(mu, ls, rng, a);
    gaussian_neglogp<float>(a, mu, ls, nl);
  }

  std::size_t flops_per_sample_update() const {
    // forward + two backward products (dX, dW) per layer, minus the unused dX of the first
    const std::size_t f = actor.flops_per_sample() + critic.flops_per_sample();
    return 3 * f - 2 * std::size_t(kObs) * std::size_t(kHidden.front()) * 2;
  }
};

#ifdef AEROMANIP_BENCH_HAVE_TORCH
bench::NetF32 export_net(const BatchedMlp<float>& net, const float* p) {
  bench::NetF32 n;
  n.sizes = net.sizes();
  for (int l = 0; l < net.layers(); ++l) {
    const float* w = p + net.weight_offset(l);
    const float* b = p + net.bias_offset(l);
    n.weight.emplace_back(w, w + std::size_t(net.out_size(l) * net.in_size(l)));
    n.bias.emplace_back(b, b + net.out_size(l));
  }
  return n;
}
std::vector<float> flat(const Matrix& m) {
  return std::vector<float>(m.data(), m.data() + m.size());
}
std::vector<float> flat(const Vector& v) {
  return std::vector<float>(v.data(), v.data() + v.size());
}
#endif

// ---------------------------------------------------------------- reporting
struct Figure {
  double median_ms = std::nan("");
  double min_ms = std::nan("");
  double cpu_median_ms = std::nan("");  // process CPU time, all threads
  int runs = 0;
};
std::map<std::string, std::vector<double>> g_times_ms, g_cpu_ms;

class Collector : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.error_occurred) continue;
      const double unit = r.time_unit == benchmark::kMillisecond   ? 1.0
                          : r.time_unit == benchmark::kMicrosecond ? 1e-3
                                                                   : 1e-6;
      g_times_ms[r.run_name.function_name].push_back(r.GetAdjustedRealTime() * unit);
      g_cpu_ms[r.run_name.function_name].push_back(r.GetAdjustedCPUTime() * unit);
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

Figure figure(const std::string& name) {
  Figure f;
  auto it = g_times_ms.find(name);
  if (it == g_times_ms.end() || it->second.empty()) return f;
  std::vector<double> v = it->second;
  std::sort(v.begin(), v.end());
  f.median_ms = v[v.size() / 2];
  f.min_ms = v.front();
  f.runs = int(v.size());
  auto ic = g_cpu_ms.find(name);
  if (ic != g_cpu_ms.end() && !ic->second.empty()) {
    std::vector<double> c = ic->second;
    std::sort(c.begin(), c.end());
    f.cpu_median_ms = c[c.size() / 2];
  }
  return f;
}

std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : fallback;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"PPO minibatch update and rollout forward: ours vs libtorch"};
  std::string json_path;
  int threads = 2, samples = 8192;
  std::vector<int> rollout_envs = {1024, 8192};
  int policy_envs = 1024;
  bool no_torch = false;
  app.add_option("--json", json_path, "write the figures as JSON");
  app.add_option("--threads", threads, "threads for both sides (BLAS / OpenMP / libtorch)")
      ->check(CLI::Range(1, 64));
  app.add_option("--samples", samples, "minibatch size of the update")
      ->check(CLI::Range(2, 1 << 20));
  app.add_option("--rollout-envs", rollout_envs, "batch sizes of the rollout forward")
      ->delimiter(',')
      ->check(CLI::Range(1, 1 << 16));
  // The trainer's collect() with the paper's horizon (32) and minibatch (8192) needs 32 x envs
  // to be a multiple of 8192.
  app.add_option("--policy-envs", policy_envs,
                 "environments of the whole-rollout-step case (the trainer's collect(): a "
                 "multiple of 256)")
      ->check(CLI::Range(256, 1 << 16))
      ->check(CLI::Validator(
          [](std::string& v) {
            return std::strtol(v.c_str(), nullptr, 10) % 256 == 0
                       ? std::string()
                       : "must be a multiple of 256 (horizon 32 x envs "
                         "divisible by the minibatch of 8192)";
          },
          "MULTIPLE OF 256"));
  app.add_flag("--no-torch", no_torch, "skip the libtorch rows");
  app.allow_extras();
  CLI11_PARSE(app, argc, argv);
  std::vector<std::string> extras = app.remaining();
  bool has_reps = false, has_interleave = false;
  for (const auto& e : extras) {
    has_reps = has_reps || e.rfind("--benchmark_repetitions", 0) == 0;
    has_interleave = has_interleave || e.rfind("--benchmark_enable_random_interleaving", 0) == 0;
  }
  if (!has_reps) extras.push_back("--benchmark_repetitions=7");
  if (!has_interleave) extras.push_back("--benchmark_enable_random_interleaving=true");
  extras.push_back("--benchmark_report_aggregates_only=false");
  std::vector<char*> bargv{argv[0]};
  for (auto& e : extras) bargv.push_back(&e[0]);
  int bargc = int(bargv.size());

#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  Eigen::setNbThreads(threads);
  const std::string blas = blas_description(threads);
  const int max_rollout =
      std::max(policy_envs, *std::max_element(rollout_envs.begin(), rollout_envs.end()));
  auto ours = std::make_unique<Ours>(samples, max_rollout);

#ifdef AEROMANIP_BENCH_HAVE_TORCH
  std::unique_ptr<bench::TorchPeer> torch;
  if (!no_torch) {
    bench::BatchF32 b;
    b.n = samples;
    b.obs = kObs;
    b.act = kAct;
    b.x = flat(ours->x);
    b.actions = flat(ours->actions);
    b.old_mu = flat(ours->old_mu);
    b.old_sigma = flat(ours->old_sigma);
    b.old_neglogp = flat(ours->old_nlp);
    b.old_values = flat(ours->old_v);
    b.advantages = flat(ours->adv);
    b.returns = flat(ours->ret);
    const std::vector<float> ls(ours->params.data() + ours->na,
                                ours->params.data() + ours->na + kAct);
    torch.reset(new bench::TorchPeer(
        export_net(ours->actor, ours->params.data()),
        export_net(ours->critic, ours->params.data() + ours->na + kAct), ls, b, threads));
  }
#else
  if (!no_torch) std::printf("libtorch not found at configure time: its rows are skipped\n");
  no_torch = true;
#endif

  benchmark::RegisterBenchmark("ours_update",
                               [&](benchmark::State& st) {
                                 for (auto _ : st) benchmark::DoNotOptimize(ours->update());
                               })
      ->Unit(benchmark::kMillisecond)
      ->MeasureProcessCPUTime()
      ->UseRealTime()
      ->MinTime(0.5);
  // In a generic x86-64 build on an AVX2 CPU the ELU runs a run-time AVX2 kernel
  // (learning/elu_kernel.hpp); these cases time Eigen's own ELU in the same run.
  const EluKernel elu = ours->actor.elu_kernel();
  const bool compare_elu = elu != EluKernel::kEigen;
  auto with_eigen_elu = [&](auto body) {
    return [&, body](benchmark::State& st) {
      ours->set_elu_kernel(EluKernel::kEigen);
      for (auto _ : st) body();
      ours->set_elu_kernel(elu);
    };
  };
  if (compare_elu) {
    benchmark::RegisterBenchmark("ours_update_eigen_elu",
                                 with_eigen_elu([&] { benchmark::DoNotOptimize(ours->update()); }))
        ->Unit(benchmark::kMillisecond)
        ->MeasureProcessCPUTime()
        ->UseRealTime()
        ->MinTime(0.5);
  }
  for (int n : rollout_envs) {
    benchmark::RegisterBenchmark(("ours_rollout/" + std::to_string(n)).c_str(),
                                 [&, n](benchmark::State& st) {
                                   for (auto _ : st) ours->rollout_forward(n);
                                 })
        ->Unit(benchmark::kMillisecond)
        ->MeasureProcessCPUTime()
        ->UseRealTime()
        ->MinTime(0.3);
  }
  // The whole rollout step as the trainer runs it: PpoTrainer::collect() on the reach task with
  // the paper's networks and horizon (normalise, actor and critic in --threads column blocks,
  // sample, store; the environments stepped on --threads threads; GAE once per collection).
  using Task = ReachTask<aeromanip::DelayEstimatorController<float, 3>>;
  ReachTaskParams<float> tp;
  tp.threads = threads;
  Task task(tp, policy_envs);
  PpoConfig pc;  // the paper's settings
  pc.rollout_threads = threads;
  PpoTrainer<float> trainer;
  if (!trainer.init(pc, kObs, kAct, policy_envs)) {  // not reached: the option's checks
    std::fprintf(stderr, "bench_train: --policy-envs %d does not fit the paper's minibatch\n",
                 policy_envs);
    return 2;
  }
  trainer.reset(task, 3);
  // the same with the networks as one block (rollout_threads 1: only the BLAS's own threads)
  PpoConfig pc1 = pc;
  pc1.rollout_threads = 1;
  PpoTrainer<float> trainer1;
  if (!trainer1.init(pc1, kObs, kAct, policy_envs)) return 2;  // as valid as pc, checked above
  trainer1.reset(task, 3);
  PpoIterationStats collect_stats;
  auto collect_case = [&](PpoTrainer<float>& tr, EluKernel k) {
    return [&, k](benchmark::State& st) {
      tr.set_elu_kernel(k);
      for (auto _ : st) tr.collect(task, collect_stats);
      tr.set_elu_kernel(elu);
    };
  };
  const auto add_collect = [](const char* name, auto body) {
    benchmark::RegisterBenchmark(name, body)
        ->Unit(benchmark::kMillisecond)
        ->MeasureProcessCPUTime()
        ->UseRealTime()
        ->MinTime(1.0);
  };
  add_collect("ours_rollout_policy", collect_case(trainer, elu));
  if (threads > 1) add_collect("ours_rollout_policy_one_block", collect_case(trainer1, elu));
  if (compare_elu) {
    add_collect("ours_rollout_policy_eigen_elu", collect_case(trainer, EluKernel::kEigen));
  }
#ifdef AEROMANIP_BENCH_HAVE_TORCH
  if (torch) {
    benchmark::RegisterBenchmark("libtorch_update",
                                 [&](benchmark::State& st) {
                                   for (auto _ : st) benchmark::DoNotOptimize(torch->update());
                                 })
        ->Unit(benchmark::kMillisecond)
        ->MeasureProcessCPUTime()
        ->UseRealTime()
        ->MinTime(0.5);
    for (int n : rollout_envs) {
      if (n > samples) continue;  // the peer's forward reads the first n minibatch rows
      benchmark::RegisterBenchmark(("libtorch_rollout/" + std::to_string(n)).c_str(),
                                   [&, n](benchmark::State& st) {
                                     for (auto _ : st) torch->rollout_forward(n);
                                   })
          ->Unit(benchmark::kMillisecond)
          ->MeasureProcessCPUTime()
          ->UseRealTime()
          ->MinTime(0.3);
    }
  }
#endif

  benchmark::Initialize(&bargc, bargv.data());
  Collector rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();

  const Figure fo = figure("ours_update");
  const Figure ft = figure("libtorch_update");
  const double gflop = double(ours->flops_per_sample_update()) * samples * 1e-9;
  std::printf(
      "\nPPO minibatch update, actor 33-512-256-128-10 + critic 33-512-256-128-1 ELU, "
      "%d samples, %d threads\n",
      samples, threads);
  std::printf("  ours: GEMM via %s; flags %s; ELU kernel %s\n  %s\n", AEROMANIP_BENCH_GEMM,
              AEROMANIP_BENCH_FLAGS, elu_kernel_name(elu), blas.c_str());
  std::printf("  env: OPENBLAS_CORETYPE=%s ATEN_CPU_CAPABILITY=%s GLIBC_TUNABLES=%s\n",
              env_or("OPENBLAS_CORETYPE", "-").c_str(), env_or("ATEN_CPU_CAPABILITY", "-").c_str(),
              env_or("GLIBC_TUNABLES", "-").c_str());
  std::printf(
      "| case | median ms | min ms | CPU ms (all threads, median) | GFLOP/s (median) | runs "
      "|\n|---|---|---|---|---|---|\n");
  auto row = [&](const char* name, const Figure& f, double gf) {
    std::printf("| %s | %.2f | %.2f | %.2f | %.0f | %d |\n", name, f.median_ms, f.min_ms,
                f.cpu_median_ms, gf / (f.median_ms * 1e-3), f.runs);
  };
  row("ours update", fo, gflop);
  const Figure fe = figure("ours_update_eigen_elu");
  if (compare_elu) row("ours update, Eigen's ELU", fe, gflop);
  if (!no_torch) row("libtorch update", ft, gflop);
  if (!no_torch) {
    std::printf("libtorch / ours: %.2fx wall (median), %.2fx wall (min), %.2fx CPU time\n",
                ft.median_ms / fo.median_ms, ft.min_ms / fo.min_ms,
                ft.cpu_median_ms / fo.cpu_median_ms);
  }
  std::printf(
      "\nRollout side: normalise + actor + critic forward + sample, per batched policy step\n");
  std::printf(
      "| case | envs | median ms | us per env-step | env-steps/s |\n|---|---|---|---|---|\n");
  nlohmann::json j;
  j["samples"] = samples;
  j["threads"] = threads;
  j["gemm"] = AEROMANIP_BENCH_GEMM;
  j["flags"] = AEROMANIP_BENCH_FLAGS;
  j["blas"] = blas;
  j["elu_kernel"] = elu_kernel_name(elu);
  if (compare_elu) j["ours_update_eigen_elu_ms"] = fe.median_ms;
  j["ours_update_ms"] = fo.median_ms;
  j["ours_update_min_ms"] = fo.min_ms;
  j["ours_update_cpu_ms"] = fo.cpu_median_ms;
  j["update_gflop"] = gflop;
  if (!no_torch) {
    j["libtorch_update_ms"] = ft.median_ms;
    j["libtorch_update_min_ms"] = ft.min_ms;
    j["libtorch_update_cpu_ms"] = ft.cpu_median_ms;
    j["libtorch_over_ours"] = ft.median_ms / fo.median_ms;
  } else {
    j["libtorch_update_ms"] = nullptr;
  }
  for (int n : rollout_envs) {
    for (const char* side : {"ours", "libtorch"}) {
      const Figure f = figure(std::string(side) + "_rollout/" + std::to_string(n));
      if (f.runs == 0) continue;
      const double us = f.median_ms * 1e3 / n;
      std::printf("| %s | %d | %.3f | %.3f | %.0f |\n", side, n, f.median_ms, us, 1e6 / us);
      j[std::string(side) + "_rollout_networks_us_per_step_" + std::to_string(n)] = us;
    }
  }
  {
    // one collect() is horizon policy steps of every environment
    const double steps = double(policy_envs) * pc.horizon;
    const Figure f = figure("ours_rollout_policy");
    const double sps = f.runs > 0 ? steps / (f.median_ms * 1e-3) : 0.0;
    const double cps = f.runs > 0 ? steps / (f.cpu_median_ms * 1e-3) : 0.0;
    std::printf(
        "\nWhole rollout step (the trainer's collect(): networks + reach task, estimator inner "
        "loop, %d envs x horizon %d, %d threads): %.3f ms per policy step of all envs, %.0f "
        "policy steps/s (%.0f per CPU-second)\n",
        policy_envs, pc.horizon, threads, f.median_ms / pc.horizon, sps, cps);
    j["rollout_policy_envs"] = policy_envs;
    j["rollout_policy_steps_per_s"] = sps;
    j["rollout_policy_steps_per_cpu_s"] = cps;
    const Figure f1 = figure("ours_rollout_policy_one_block");
    if (f1.runs > 0) {
      std::printf("  networks as one block (BLAS threads only): %.0f policy steps/s\n",
                  steps / (f1.median_ms * 1e-3));
      j["rollout_policy_one_block_steps_per_s"] = steps / (f1.median_ms * 1e-3);
    }
    const Figure fp = figure("ours_rollout_policy_eigen_elu");
    if (compare_elu && fp.runs > 0) {
      std::printf("  with Eigen's ELU: %.0f policy steps/s\n", steps / (fp.median_ms * 1e-3));
      j["rollout_policy_eigen_elu_steps_per_s"] = steps / (fp.median_ms * 1e-3);
    }
  }
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json_path.c_str());
      return 1;
    }
  }
  return 0;
}
