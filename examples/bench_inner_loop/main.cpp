// bench_inner_loop: one update() of each inner loop and one Mellinger decomposition + quad-X
// allocation (+ motor step), float and double, on a ring of 256 pre-generated random
// references/measurements (so nothing is constant-folded and the branch mix is realistic).
// Prints a table of medians over repetitions and, with --json FILE, the per-case ns.
// Usage: bench_inner_loop [--json FILE] [google-benchmark flags, e.g.
//        --benchmark_repetitions=9 --benchmark_min_time=0.2]
// Run pinned for stable numbers: taskset -c 1 bench_inner_loop --json out.json
#include <benchmark/benchmark.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/control/motor_model.hpp"
#include "aeromanip/control/pid.hpp"

namespace {

using namespace aeromanip;

constexpr int kRing = 256;

template <typename S>
struct Inputs {
  std::array<InnerLoopReference<S, 3>, kRing> ref;
  std::array<InnerLoopMeasurement<S, 3>, kRing> meas;
  std::array<Vector3<S>, kRing> a_W_d;
  std::array<S, kRing> yaw_d;
  Inputs() {
    std::mt19937_64 g(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto r = [&](double s) { return static_cast<S>(s * u(g)); };
    for (int i = 0; i < kRing; ++i) {
      const auto k = static_cast<std::size_t>(i);
      ref[k].R_WB_d = rotation_from_euler_zyx(Vector3<S>(r(0.3), r(0.3), r(3.0)));
      ref[k].omega_B_d = Vector3<S>(r(1), r(1), r(1));
      ref[k].theta_d = Eigen::Matrix<S, 3, 1>(r(1), r(1), r(1));
      meas[k].R_WB = rotation_from_euler_zyx(Vector3<S>(r(0.3), r(0.3), r(3.0)));
      meas[k].omega_B = Vector3<S>(r(1), r(1), r(1));
      meas[k].theta = Eigen::Matrix<S, 3, 1>(r(1), r(1), r(1));
      meas[k].theta_dot = Eigen::Matrix<S, 3, 1>(r(1), r(1), r(1));
      a_W_d[k] = Vector3<S>(r(4), r(4), r(4));
      yaw_d[k] = r(3);
    }
  }
};

template <typename Ctrl>
void bm_inner_loop(benchmark::State& state, Ctrl& ctrl) {
  using S = typename Ctrl::Scalar;
  static const Inputs<S> in;
  const S dt = S(1) / S(300);
  int i = 0;
  for (auto _ : state) {
    const auto k = static_cast<std::size_t>(i);
    auto c = ctrl.update(in.ref[k], in.meas[k], dt);
    benchmark::DoNotOptimize(c);
    i = (i + 1) & (kRing - 1);
  }
}

template <typename S>
void BM_DelayEstimator(benchmark::State& state) {
  static DelayEstimatorController<S, 3> c(default_delay_estimator_params(default_platform<S>()));
  bm_inner_loop(state, c);
}
template <typename S>
void BM_CascadedPid(benchmark::State& state) {
  static CascadedPidController<S, 3> c(default_pid_params(default_platform<S>()));
  bm_inner_loop(state, c);
}
template <typename S>
void BM_Indi(benchmark::State& state) {
  static IndiController<S, 3> c(default_indi_params(default_platform<S>()));
  bm_inner_loop(state, c);
}
template <typename S>
void BM_MellingerAllocation(benchmark::State& state) {
  static const Inputs<S> in;
  const auto plat = default_platform<S>();
  MellingerParams<S> mp;
  mp.mass_kg = plat.total_mass_kg();
  QuadXAllocator<S> alloc(allocator_params_from_platform(plat));
  int i = 0;
  for (auto _ : state) {
    const auto k = static_cast<std::size_t>(i);
    const auto d = mellinger_decompose(in.a_W_d[k], in.yaw_d[k], mp);
    Eigen::Matrix<S, 4, 1> w;
    w << d.thrust_N, in.ref[k].omega_B_d;  // stands in for the inner loop's torque
    const auto& r = alloc.allocate(w);
    benchmark::DoNotOptimize(r.thrust_N);
    i = (i + 1) & (kRing - 1);
  }
}
template <typename S>
void BM_MotorStep(benchmark::State& state) {
  FirstOrderMotors<S, 4> m(motor_params_from_platform(default_platform<S>()));
  Eigen::Matrix<S, 4, 1> cmd(S(3), S(9), S(12), S(1));
  for (auto _ : state) {
    const auto& t = m.step(cmd, S(1) / S(300));
    benchmark::DoNotOptimize(t);
    cmd = cmd.reverse().eval();
  }
}

BENCHMARK_TEMPLATE(BM_DelayEstimator, float);
BENCHMARK_TEMPLATE(BM_DelayEstimator, double);
BENCHMARK_TEMPLATE(BM_CascadedPid, float);
BENCHMARK_TEMPLATE(BM_CascadedPid, double);
BENCHMARK_TEMPLATE(BM_Indi, float);
BENCHMARK_TEMPLATE(BM_Indi, double);
BENCHMARK_TEMPLATE(BM_MellingerAllocation, float);
BENCHMARK_TEMPLATE(BM_MellingerAllocation, double);
BENCHMARK_TEMPLATE(BM_MotorStep, float);
BENCHMARK_TEMPLATE(BM_MotorStep, double);

/// Collects ns per iteration: the median aggregate when repetitions are used, else the run.
class Collector : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ns;
  std::map<std::string, bool> from_median;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      std::string name = r.run_name.function_name;
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      const double t = r.GetAdjustedRealTime();  // in the benchmark's unit (ns by default)
      if (r.run_type == Run::RT_Aggregate) {
        ns[name] = t;
        from_median[name] = true;
      } else if (!from_median[name]) {
        ns[name] = t;
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench_inner_loop: ns per update of each inner loop, Mellinger + allocation and the "
      "motor model, float and double (Google Benchmark)"};
  std::string json;
  app.add_option("--json", json, "also write the per-case medians to this JSON file");
  app.allow_extras();  // Google Benchmark's own flags (--benchmark_repetitions=9, ...)
  app.footer(
      "Other arguments go to Google Benchmark, e.g. --benchmark_repetitions=9 "
      "--benchmark_min_time=0.2 (see --benchmark_help... of libbenchmark).");
  CLI11_PARSE(app, argc, argv);
  std::vector<std::string> extras = app.remaining();
  std::vector<char*> args{argv[0]};
  for (auto& e : extras) args.push_back(&e[0]);
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  Collector rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();

  const char* rows[][2] = {{"BM_DelayEstimator", "delay-based estimator (paper)"},
                           {"BM_CascadedPid", "cascaded PID + joint PID"},
                           {"BM_Indi", "INDI + joint PID"},
                           {"BM_MellingerAllocation", "Mellinger + quad-X allocation"},
                           {"BM_MotorStep", "first-order motors (4)"}};
  const auto get = [&](const char* base, const char* s) {
    const auto it = rep.ns.find(std::string(base) + "<" + s + ">");
    return it == rep.ns.end() ? -1.0 : it->second;
  };
  std::printf("\n%-34s %12s %12s   goal < 1000 ns\n", "ns per update (median)", "float", "double");
  for (const auto& r : rows)
    std::printf("%-34s %12.1f %12.1f\n", r[1], get(r[0], "float"), get(r[0], "double"));
  if (!json.empty()) {
    nlohmann::ordered_json cases = nlohmann::ordered_json::object();
    for (const auto& r : rows) {
      cases[std::string(r[0] + 3)] = {{"float", get(r[0], "float")},
                                      {"double", get(r[0], "double")}};
    }
    const nlohmann::ordered_json out = {{"unit", "ns_per_update"}, {"cases", cases}};
    std::ofstream f(json);
    f << out.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json.c_str());
      return 1;
    }
  }
  return 0;
}
