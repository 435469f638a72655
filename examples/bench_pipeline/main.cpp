// bench_pipeline: the composed flight controller of pipeline/flight_controller.hpp,
// FlightController<DelayEstimatorController<S, 3>, PaperActor<S>> with default_params() of the
// default platform (policy 100 Hz over inner 300 Hz: every third tick evaluates the actor), armed,
// flying a hover measurement towards a fixed goal; float and double. Side by side in the same
// run, the parts it is made of: the inner loop's update, Mellinger's decomposition, the quad-X
// allocation, and the actor alone.
//
// Method for the composed ticks: one benchmark iteration is one 3-tick cycle (policy tick, then
// two hold ticks; the alignment is checked with policy_due()). Inside the cycle the policy tick
// and the pair of hold ticks are timed with std::chrono::steady_clock (one clock pair around the
// policy tick, one around both hold ticks, so the clock read costs at most one pair per two hold
// ticks) and reported as counters: policy_tick_ns = policy time / cycles, hold_tick_ns = hold
// time / (2 cycles), leaving out cycles that were descheduled (time_cycles()). PauseTiming() is
// avoided (its own cost is far above a hold tick), and so is deriving the hold tick from
// cycle - policy tick (a small difference of large numbers). The parts and the clock-read pair
// (included in each manual figure, not subtracted) are timed the same way, in batches of calls
// with the same rule for descheduled batches (time_batches()); the whole cycle is also reported
// as Google Benchmark's CPU time per iteration, as a check.
//
// Inputs: rings of pre-generated measurements at p_WB = (0, 0, 1.5) m, identity attitude, joints
// (0.6, -0.6, 0) rad, with small varying rates and velocities, so nothing is constant-folded. The
// actor's weights come from a fixed-seed generator, N(0, 1/sqrt(fan_in)) so ELU stays in range,
// with a small output layer biased to the hover action (see Fixture), so nothing saturates. The
// parts are fed what the composed controller produced at the same ticks.
// Prints a table of medians over repetitions and, with --json FILE, every figure and ratio.
// Usage: bench_pipeline [--json FILE] [google-benchmark flags, e.g. --benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "aeromanip/control/allocation.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/mellinger.hpp"
#include "aeromanip/pipeline/flight_controller.hpp"
#include "aeromanip/policy/mlp.hpp"

namespace {

using namespace aeromanip;
using Clock = std::chrono::steady_clock;

template <typename S>
using Pipeline = FlightController<DelayEstimatorController<S, 3>, PaperActor<S>>;

constexpr int kRing = 96;  // a multiple of 3: cycle k always starts at a multiple of 3

/// Shared inputs and the actor (filled once per scalar type; ~0.75 MB in float, on the heap).
template <typename S>
struct Fixture {
  typename Pipeline<S>::Params params = Pipeline<S>::default_params(default_platform<S>());
  std::unique_ptr<PaperActor<S>> actor = std::make_unique<PaperActor<S>>();
  SE3<S> goal =
      goal_from_position_rpy(Vector3<S>(S(0.3), S(-0.2), S(1.7)), Vector3<S>(S(0), S(0), S(0.4)));
  std::array<FlightMeasurement<S, 3>, kRing> meas;
  std::array<InnerLoopMeasurement<S, 3>, kRing> inner_meas;
  std::array<Eigen::Matrix<S, 33, 1>, kRing> obs;
  // The parts' inputs are what the composed controller itself produced at each tick (so the
  // parts see the same attitudes, angles and branches): the inner-loop reference, the decoded
  // acceleration and yaw that Mellinger decomposes, the wrench sent to the mixer.
  std::array<InnerLoopReference<S, 3>, kRing> ref;
  std::array<Vector3<S>, kRing> a_W_d;
  std::array<S, kRing> yaw_d;
  std::array<Eigen::Matrix<S, 4, 1>, kRing> wrench;

  Fixture() {
    std::mt19937_64 g(20261215);
    const auto& sizes = PaperActor<S>::Network::kSizes;
    // Hidden layers: N(0, 1/sqrt(fan_in)) weights, N(0, 0.01) biases. Output layer: weights
    // 100x smaller and the bias of the hover action (zero acceleration and rates, zero yaw, the
    // measured joint angles), so the actor commands a hover-like action with a small variation:
    // with full-size output weights the random actor commands ~1.5 rad/s rates and the inner
    // loop and the mixer saturate on every tick, a branch mix hover never sees.
    using L = ActionLayout<3>;
    typename Pipeline<S>::RawAction hover_phys = Pipeline<S>::RawAction::Zero();
    hover_phys.template segment<3>(L::kJoints) = Eigen::Matrix<S, 3, 1>(S(0.6), S(-0.6), S(0));
    const typename Pipeline<S>::RawAction hover_raw = encode_action(params.action, hover_phys);
    const int layers = int(sizes.size()) - 1;
    for (int l = 0; l < layers; ++l) {
      const int in = sizes[std::size_t(l)], out = sizes[std::size_t(l) + 1];
      const bool last = l + 1 == layers;
      std::normal_distribution<double> w(0.0, (last ? 0.01 : 1.0) / std::sqrt(double(in)));
      std::normal_distribution<double> b(0.0, 0.01);
      const std::size_t n_in = std::size_t(in), n_out = std::size_t(out);
      std::vector<S> W(n_in * n_out);
      std::vector<S> B(n_out);
      for (auto& x : W) x = static_cast<S>(w(g));
      for (std::size_t o = 0; o < n_out; ++o)
        B[o] = last ? hover_raw(int(o)) : static_cast<S>(b(g));
      actor->network().set_layer(l, W.data(), B.data());
    }
    auto probe = std::make_unique<Pipeline<S>>(params, *actor);
    for (int i = 0; i < kRing; ++i) {
      const auto k = std::size_t(i);
      const double ph = 2.0 * 3.141592653589793 * double(i) / double(kRing);
      auto& m = meas[k];
      m.p_WB = Vector3<S>(S(0), S(0), S(1.5));
      m.q_WB = Quaternion<S>::Identity();
      m.v_WB =
          Vector3<S>(S(0.02 * std::sin(ph)), S(0.02 * std::cos(ph)), S(0.01 * std::sin(2 * ph)));
      m.omega_B =
          Vector3<S>(S(0.05 * std::sin(ph)), S(0.05 * std::cos(ph)), S(0.02 * std::sin(3 * ph)));
      m.theta_rad = Eigen::Matrix<S, 3, 1>(S(0.6), S(-0.6), S(0));
      m.theta_dot_rad_s =
          Eigen::Matrix<S, 3, 1>(S(0.01 * std::cos(ph)), S(-0.01 * std::sin(ph)), S(0));
      inner_meas[k] = m.inner_loop_measurement();
      obs[k] = probe->observe(m, goal).o;  // the observation the actor sees
    }
    probe->arm();
    for (int i = 0; i < 4 * kRing; ++i) {
      const auto k = std::size_t(i % kRing);
      probe->step(meas[k], goal);
      const auto& t = probe->telemetry();
      ref[k] = t.reference;
      a_W_d[k] = t.action.a_d_W_m_s2;
      yaw_d[k] = t.action.psi_d_rad;
      wrench[k] << t.collective_N, t.inner.torque_B_Nm;
    }
  }
  static Fixture& get() {
    static Fixture f;
    return f;
  }
};

/// Times the policy tick and the pair of hold ticks of every 3-tick cycle (see the header
/// comment); step(k) runs one tick on measurement k. The machine may be shared: a cycle whose
/// wall time exceeds 3x the median of a 63-cycle warm-up was descheduled (a time slice is
/// milliseconds, a cycle tens of microseconds) and is left out of both figures, like the parts'
/// descheduled batches (time_batches()).
template <typename Ctrl, typename Step>
void time_cycles(benchmark::State& state, const Ctrl& ctrl, Step step) {
  using Ns = std::chrono::duration<double, std::nano>;
  std::size_t k = 0;
  double tp = 0, th = 0;
  const auto cycle = [&]() {
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(&step(k));
    benchmark::ClobberMemory();
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(&step(k + 1));
    benchmark::DoNotOptimize(&step(k + 2));
    benchmark::ClobberMemory();
    const auto t2 = Clock::now();
    tp = Ns(t1 - t0).count();
    th = Ns(t2 - t1).count();
    k = (k + 3) % std::size_t(kRing);
  };
  if (!ctrl.policy_due()) {
    state.SkipWithError("policy tick not at the start of the cycle");
    return;
  }
  std::array<double, 63> warm{};
  for (auto& w : warm) {
    cycle();
    w = tp + th;
  }
  std::nth_element(warm.begin(), warm.begin() + 31, warm.end());
  const double limit = 3 * warm[31];
  double policy_ns = 0, hold_ns = 0, all_policy_ns = 0, all_hold_ns = 0;
  std::int64_t kept = 0;
  for (auto _ : state) {
    cycle();
    all_policy_ns += tp;
    all_hold_ns += th;
    if (tp + th <= limit) {
      policy_ns += tp;
      hold_ns += th;
      ++kept;
    }
  }
  if (!ctrl.policy_due()) state.SkipWithError("cycle alignment lost");
  if (kept == 0) {  // only in Google Benchmark's short first trial runs: keep every cycle
    policy_ns = all_policy_ns;
    hold_ns = all_hold_ns;
    kept = state.iterations();
  }
  state.counters["policy_tick_ns"] = policy_ns / double(kept);
  state.counters["hold_tick_ns"] = hold_ns / (2 * double(kept));
  state.counters["dropped"] = 1 - double(kept) / double(state.iterations());
}

template <typename S>
void BM_Pipeline(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  auto ctrl = std::make_unique<Pipeline<S>>(f.params, *f.actor);
  ctrl->arm();
  for (int i = 0; i < 3 * kRing; ++i) ctrl->step(f.meas[std::size_t(i % kRing)], f.goal);
  const auto& last = ctrl->step(f.meas[0], f.goal);  // a policy tick, leaving the cycle aligned
  if (!last.status.has(FlightFlag::kPolicyEvaluated) || last.status.has(FlightFlag::kFailsafe)) {
    state.SkipWithError("the composed controller did not evaluate the policy");
    return;
  }
  ctrl->step(f.meas[1], f.goal);
  ctrl->step(f.meas[2], f.goal);
  time_cycles(
      state, *ctrl, [&](std::size_t k) -> const auto& { return ctrl->step(f.meas[k], f.goal); });
}

/// The same cycle with the actions supplied from outside (step_with_action, the actor's action
/// for the first observation): the hold ticks without the actor's weight stream in between.
template <typename S>
void BM_PipelineExternal(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  using External = FlightController<DelayEstimatorController<S, 3>, ExternalPolicy<S, 3>>;
  auto ctrl = std::make_unique<External>(f.params);
  f.actor->reset();
  const typename External::RawAction raw = f.actor->update(f.obs[0]).clipped;
  ctrl->arm();
  for (int i = 0; i < 3 * kRing; ++i) ctrl->step_with_action(f.meas[std::size_t(i % kRing)], raw);
  time_cycles(
      state,
      *ctrl, [&](std::size_t k) -> const auto& { return ctrl->step_with_action(f.meas[k], raw); });
}

/// The parts, timed like the composed ticks: `batch` calls of f(k) (k the ring index) per
/// benchmark iteration between two clock reads, batches of a few to tens of microseconds (so the
/// clock read is amortised and a descheduled batch stands out); batches slower than 3x the
/// median of a 63-batch warm-up are left out. Reports ns per call as the counter "ns".
template <typename F>
void time_batches(benchmark::State& state, int batch, F f) {
  using Ns = std::chrono::duration<double, std::nano>;
  std::size_t k = 0;
  const auto run = [&]() {
    const auto t0 = Clock::now();
    for (int b = 0; b < batch; ++b) {
      f(k);
      k = (k + 1) % std::size_t(kRing);
    }
    benchmark::ClobberMemory();
    return Ns(Clock::now() - t0).count();
  };
  std::array<double, 63> warm{};
  for (auto& w : warm) w = run();
  std::nth_element(warm.begin(), warm.begin() + 31, warm.end());
  const double limit = 3 * warm[31];
  double sum = 0, all = 0;
  std::int64_t kept = 0;
  for (auto _ : state) {
    const double t = run();
    all += t;
    if (t <= limit) {
      sum += t;
      ++kept;
    }
  }
  if (kept == 0) {  // only in Google Benchmark's short first trial runs: keep every batch
    sum = all;
    kept = state.iterations();
  }
  state.counters["ns"] = sum / (double(kept) * batch);
  state.counters["dropped"] = 1 - double(kept) / double(state.iterations());
}

template <typename S>
void BM_InnerLoop(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  DelayEstimatorController<S, 3> c(f.params.inner);
  const S dt = f.params.dt_s();
  time_batches(state, 64, [&](std::size_t k) {
    auto cmd = c.update(f.ref[k], f.inner_meas[k], dt);
    benchmark::DoNotOptimize(cmd);
  });
}

template <typename S>
void BM_Mellinger(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  time_batches(state, 256, [&](std::size_t k) {
    auto d = mellinger_decompose(f.a_W_d[k], f.yaw_d[k], f.params.mellinger);
    benchmark::DoNotOptimize(d);
  });
}

template <typename S>
void BM_Allocation(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  QuadXAllocator<S> alloc(f.params.allocation);
  time_batches(state, 1024, [&](std::size_t k) {
    const auto& r = alloc.allocate(f.wrench[k]);
    benchmark::DoNotOptimize(&r);
    benchmark::ClobberMemory();
  });
}

template <typename S>
void BM_Actor(benchmark::State& state) {
  auto& f = Fixture<S>::get();
  f.actor->reset();
  time_batches(state, 1, [&](std::size_t k) {
    auto out = f.actor->update(f.obs[k]);
    benchmark::DoNotOptimize(out);
  });
}

/// One steady_clock read pair, the overhead inside each manually timed figure.
void BM_ClockPair(benchmark::State& state) {
  time_batches(state, 256, [](std::size_t) {
    const auto t0 = Clock::now();
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(t1 - t0);
  });
}

BENCHMARK_TEMPLATE(BM_Pipeline, float);
BENCHMARK_TEMPLATE(BM_Pipeline, double);
BENCHMARK_TEMPLATE(BM_PipelineExternal, float);
BENCHMARK_TEMPLATE(BM_PipelineExternal, double);
BENCHMARK_TEMPLATE(BM_InnerLoop, float);
BENCHMARK_TEMPLATE(BM_InnerLoop, double);
BENCHMARK_TEMPLATE(BM_Mellinger, float);
BENCHMARK_TEMPLATE(BM_Mellinger, double);
BENCHMARK_TEMPLATE(BM_Allocation, float);
BENCHMARK_TEMPLATE(BM_Allocation, double);
BENCHMARK_TEMPLATE(BM_Actor, float);
BENCHMARK_TEMPLATE(BM_Actor, double);
BENCHMARK(BM_ClockPair);

/// Collects ns per iteration and the counters: the median aggregate when repetitions are used,
/// else the run.
class Collector : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ns;  // CPU time per iteration
  std::map<std::string, std::map<std::string, double>> counters;
  std::map<std::string, bool> from_median;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const std::string name = r.run_name.function_name;
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      if (r.run_type != Run::RT_Aggregate && from_median[name]) continue;
      if (r.run_type == Run::RT_Aggregate) from_median[name] = true;
      ns[name] = r.GetAdjustedCPUTime();  // in the benchmark's unit (ns by default)
      for (const auto& c : r.counters) counters[name][c.first] = c.second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "bench_pipeline: ns per tick of the composed flight controller (delay-based estimator + "
      "paper actor), policy and hold ticks, beside the inner loop, Mellinger, allocation and the "
      "actor alone, float and double (Google Benchmark)"};
  std::string json;
  app.add_option("--json", json, "also write every median and ratio to this JSON file");
  app.allow_extras();  // Google Benchmark's own flags (--benchmark_repetitions=5, ...)
  app.footer(
      "Other arguments go to Google Benchmark, e.g. --benchmark_repetitions=5 "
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

  const auto time = [&](const std::string& name) {
    const auto it = rep.ns.find(name);
    return it == rep.ns.end() ? -1.0 : it->second;
  };
  const auto counter = [&](const std::string& name, const char* c) {
    const auto it = rep.counters.find(name);
    if (it == rep.counters.end()) return -1.0;
    const auto jt = it->second.find(c);
    return jt == it->second.end() ? -1.0 : jt->second;
  };
  const double clock_pair = counter("BM_ClockPair", "ns");
  constexpr double kGoal = 1.10;
  const char* types[] = {"float", "double"};
  std::map<std::string, nlohmann::ordered_json> fig;
  for (const char* s : types) {
    const std::string t = std::string("<") + s + ">";
    auto& j = fig[s];
    j["policy_tick_ns"] = counter("BM_Pipeline" + t, "policy_tick_ns");
    j["hold_tick_ns"] = counter("BM_Pipeline" + t, "hold_tick_ns");
    j["cycle_ns"] = time("BM_Pipeline" + t);
    j["hold_tick_external_ns"] = counter("BM_PipelineExternal" + t, "hold_tick_ns");
    j["dropped_cycles"] = counter("BM_Pipeline" + t, "dropped");
    j["inner_ns"] = counter("BM_InnerLoop" + t, "ns");
    j["mellinger_ns"] = counter("BM_Mellinger" + t, "ns");
    j["allocation_ns"] = counter("BM_Allocation" + t, "ns");
    const double parts_hold = j["inner_ns"].get<double>() + j["mellinger_ns"].get<double>() +
                              j["allocation_ns"].get<double>();
    j["parts_hold_ns"] = parts_hold;
    j["actor_ns"] = counter("BM_Actor" + t, "ns");
    const double parts_policy = parts_hold + j["actor_ns"].get<double>();
    j["parts_policy_ns"] = parts_policy;
    j["hold_ratio"] = j["hold_tick_ns"].get<double>() / parts_hold;
    j["policy_ratio"] = j["policy_tick_ns"].get<double>() / parts_policy;
  }
  const char* rows[][2] = {
      {"policy_tick_ns", "policy tick (composed, manual)"},
      {"hold_tick_ns", "hold tick (composed, manual)"},
      {"cycle_ns", "3-tick cycle (CPU, incl. clock reads)"},
      {"hold_tick_external_ns", "hold tick, external actions (manual)"},
      {"inner_ns", "inner loop update (delay est.)"},
      {"mellinger_ns", "mellinger_decompose"},
      {"allocation_ns", "QuadXAllocator::allocate"},
      {"parts_hold_ns", "parts_hold = inner + Mell. + alloc"},
      {"actor_ns", "actor alone (PaperActor::update)"},
      {"parts_policy_ns", "parts_hold + actor"},
  };
  std::printf("\n%-38s %12s %12s\n", "ns (median over repetitions)", "float", "double");
  for (const auto& r : rows)
    std::printf("%-38s %12.1f %12.1f\n", r[1], fig["float"][r[0]].get<double>(),
                fig["double"][r[0]].get<double>());
  std::printf("%-38s %12.1f %12s\n", "clock-read pair (in manual figures)", clock_pair, "");
  std::printf("%-38s %12.3f %12.3f   goal <= %.2f\n", "hold tick / parts_hold",
              fig["float"]["hold_ratio"].get<double>(), fig["double"]["hold_ratio"].get<double>(),
              kGoal);
  std::printf("%-38s %12.3f %12.3f   goal <= %.2f\n", "policy tick / (parts_hold + actor)",
              fig["float"]["policy_ratio"].get<double>(),
              fig["double"]["policy_ratio"].get<double>(), kGoal);
  if (!json.empty()) {
    const nlohmann::ordered_json out = {{"unit", "ns"},
                                        {"ratio_goal", kGoal},
                                        {"clock_pair_ns", clock_pair},
                                        {"float", fig["float"]},
                                        {"double", fig["double"]}};
    std::ofstream f(json);
    f << out.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", json.c_str());
      return 1;
    }
  }
  return 0;
}
