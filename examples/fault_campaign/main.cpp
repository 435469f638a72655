// fault_campaign: each inner loop, flying its own reach policy, through a list of faults (sensor
// dropout, latency, a weak rotor, a heavy payload, a gust, encoder noise, a stuck action, a NaN
// burst) injected after the approach, over the same seeds for every fault and inner loop.
// Reports survival, the end-effector error after the injection and the recovery time, and
// asserts that every command sent to the plant is finite and inside the actuator limits (exit
// status 3 and the first violation otherwise). docs/faults.md has the definitions, the command
// and a table; faults.hpp and flight.hpp the code of one flight. --help lists the options.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../cli_checks.hpp"
#include "aeromanip/control/delay_estimator_controller.hpp"
#include "aeromanip/control/indi.hpp"
#include "aeromanip/control/pid.hpp"
#include "aeromanip/pipeline/model_based_outer_loop.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_format.hpp"
#include "aeromanip/policy/mlp_load.hpp"
#include "aeromanip/sim/random.hpp"
#include "faults.hpp"
#include "flight.hpp"

namespace {

using namespace aeromanip;
using namespace fault_campaign;

struct Options {
  std::string policy, policy_tde = "examples/policies/reach_tde_turning.amlp",
                      policy_pid = "examples/policies/reach_pid_turning.amlp",
                      policy_indi = "examples/policies/reach_indi_turning.amlp";
  std::vector<std::string> inner_loops{"tde", "pid", "indi"};
  std::vector<std::string> faults;
  int seeds = 20;
  std::uint64_t seed = 20261217;
  int threads = 2;
  std::string json, csv;
  bool model_based = false;
  double thrust_limit_N = 0;
  FlightConfig flight;
  aeromanip_apps::ControllerOptions controller;  // beyond the paper's (off by default)
};

/// One worker's instance of a policy (the network is copied per worker: update() is not
/// re-entrant).
class PolicyInstance {
 public:
  virtual ~PolicyInstance() = default;
  virtual CampaignPolicy& policy() = 0;
};

template <class Actor>
class ActorInstance final : public PolicyInstance {
 public:
  explicit ActorInstance(const Actor& prototype) : actor_(new Actor(prototype)), cp_(*actor_) {}
  CampaignPolicy& policy() override { return cp_; }

 private:
  std::unique_ptr<Actor> actor_;
  CampaignPolicy cp_;
};

/// A loaded policy file: makes per-worker instances.
class PolicyFactory {
 public:
  virtual ~PolicyFactory() = default;
  virtual std::unique_ptr<PolicyInstance> make() const = 0;
  std::string file, description;
};

template <class Actor>
class ActorFactory final : public PolicyFactory {
 public:
  std::unique_ptr<PolicyInstance> make() const override {
    return std::unique_ptr<PolicyInstance>(new ActorInstance<Actor>(*actor));
  }
  std::unique_ptr<Actor> actor{new Actor()};  // the paper's actor is too large for the stack
};

template <class Actor>
std::unique_ptr<PolicyFactory> load_as(const MlpFileData& d, const std::string& file,
                                       std::string* err) {
  std::unique_ptr<ActorFactory<Actor>> f(new ActorFactory<Actor>());
  const MlpLoadResult lr = load_policy(d, *f->actor);
  if (!lr.ok()) {
    *err = file + ": " + lr.message;
    return nullptr;
  }
  f->file = file;
  std::ostringstream s;
  for (std::size_t i = 0; i < d.sizes.size(); ++i) s << (i ? "-" : "") << d.sizes[i];
  f->description = s.str() + " ELU " + to_string(d.dtype);
  return f;
}

/// The model-based outer loop (pipeline/model_based_outer_loop.hpp) as a policy.
class ModelBasedFactory final : public PolicyFactory {
 public:
  using Outer = ModelBasedOuterLoop<float, 3>;
  ModelBasedFactory() {
    p_.arm = reach_params().plant.platform.arm;
    p_.action = default_action_params(p_.arm);
    p_.dt_s = 1.0f / reach_params().policy_rate_Hz;
    file = "(none)";
    description = "model-based outer loop";
  }
  std::unique_ptr<PolicyInstance> make() const override {
    return std::unique_ptr<PolicyInstance>(new ActorInstance<Outer>(Outer(p_)));
  }

 private:
  Outer::Params p_;
};

std::unique_ptr<PolicyFactory> load(const std::string& file, std::string* err) {
  MlpFileData d;
  const MlpLoadResult rr = read_mlp_file(file, d);
  if (!rr.ok()) {
    *err = file + ": " + rr.message;
    return nullptr;
  }
  const std::vector<int> compact{33, 128, 128, 10}, paper{33, 512, 256, 128, 10};
  if (d.activation == Activation::kElu && d.sizes == compact) {
    if (d.dtype == MlpDtype::kBfloat16) return load_as<CompactActorBf16>(d, file, err);
    if (d.dtype == MlpDtype::kFloat32) return load_as<CompactActorf>(d, file, err);
  }
  if (d.activation == Activation::kElu && d.sizes == paper) {
    if (d.dtype == MlpDtype::kBfloat16) return load_as<PaperActorBf16>(d, file, err);
    if (d.dtype == MlpDtype::kFloat32) return load_as<PaperActorf>(d, file, err);
  }
  *err = file +
         ": not an actor this app is built for (33-128-128-10 or 33-512-256-128-10, ELU, float32 "
         "or bfloat16)";
  return nullptr;
}

FlightResult fly_with(const std::string& loop, const FlightConfig& cfg, FaultKind fault,
                      CampaignPolicy& policy, std::uint64_t seed) {
  if (loop == "pid") return fly<CascadedPidController<float, 3>>(cfg, fault, policy, seed);
  if (loop == "indi") return fly<IndiController<float, 3>>(cfg, fault, policy, seed);
  return fly<DelayEstimatorController<float, 3>>(cfg, fault, policy, seed);
}

/// The q-quantile, linear between order statistics (an infinite neighbour gives infinity).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * double(v.size() - 1);
  const std::size_t lo = std::size_t(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
  const double f = pos - double(lo);
  if (f == 0.0) return v[lo];
  if (std::isinf(v[lo]) || std::isinf(v[hi])) return std::max(v[lo], v[hi]);
  return v[lo] + f * (v[hi] - v[lo]);
}

double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

struct Cell {
  FaultKind fault;
  std::string loop;
  int flights = 0, survived = 0, recovered = 0, lost_before = 0;
  int too_far = 0, non_finite = 0, floor = 0;
  double rmse_m = 0, band_m = 0, recovery_s = 0, recovery_p90_s = 0;
  long violations = 0, bad_ticks = 0, failsafe_ticks = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Fault-injection campaign: each inner loop flying its reach policy through sensor, "
      "actuator, payload, wind and policy faults (docs/faults.md)"};
  Options o;
  std::vector<std::string> fault_names;
  for (FaultKind k : all_faults()) fault_names.push_back(fault_name(k));
  o.faults = fault_names;
  app.add_option("--policy", o.policy,
                 "one policy file (AEROMLP) for every inner loop (overrides the three below)")
      ->check(CLI::ExistingFile);
  app.add_option("--policy-tde", o.policy_tde, "policy flown over the delay-estimator inner loop")
      ->capture_default_str();
  app.add_option("--policy-pid", o.policy_pid, "policy flown over the cascaded-PID inner loop")
      ->capture_default_str();
  app.add_option("--policy-indi", o.policy_indi, "policy flown over the INDI inner loop")
      ->capture_default_str();
  app.add_option("--inner-loop", o.inner_loops, "inner loops: tde (ours), pid, indi")
      ->delimiter(',')
      ->check(CLI::IsMember({"tde", "pid", "indi"}))
      ->capture_default_str();
  app.add_option("--faults", o.faults, "faults to inject (comma-separated)")
      ->delimiter(',')
      ->check(CLI::IsMember(fault_names))
      ->capture_default_str();
  app.add_option("--seeds", o.seeds, "flights per fault and inner loop (the same seeds for all)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--seed", o.seed, "campaign seed (the flights' seeds are drawn from it)")
      ->capture_default_str();
  app.add_option("--threads", o.threads, "threads over the flights (results do not depend on it)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--duration", o.flight.duration_s, "flight duration [s]")
      ->check(CLI::Range(2.0, 60.0))
      ->check(aeromanip_apps::kFiniteNumber)
      ->capture_default_str();
  app.add_option("--inject-at", o.flight.inject_s, "fault injection time [s]")
      ->check(CLI::Range(1.5, 59.0))
      ->check(aeromanip_apps::kFiniteNumber)
      ->capture_default_str();
  app.add_flag("--model-based", o.model_based,
               "fly the hand-written model-based outer loop instead of the policies (a reference "
               "that needs no policy file)");
  app.add_option("--assert-thrust-max", o.thrust_limit_N,
                 "assert the rotor thrust commands against this maximum [N] instead of the "
                 "platform's (to see the assertion fire)")
      ->check(CLI::PositiveNumber)
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--json", o.json, "write the results as JSON to FILE");
  app.add_option("--csv", o.csv, "write one row per flight to FILE");
  aeromanip_apps::add_controller_options(app, o.controller, "flight");
  CLI11_PARSE(app, argc, argv);
  o.controller.apply(o.flight.task);
  if (o.thrust_limit_N > 0) {
    ActuatorLimits l = ActuatorLimits::of(o.flight.task.plant.platform);
    l.thrust_max_N = o.thrust_limit_N;
    o.flight.limits = l;
  }
  if (const char* why = o.flight.validate()) {
    std::fprintf(stderr, "fault_campaign: %s\n", why);
    return 2;
  }
  std::vector<FaultKind> faults;
  for (const std::string& n : o.faults) {
    FaultKind k;
    parse_fault(n, &k);
    faults.push_back(k);
  }

  // Policies, one per inner loop.
  std::vector<std::unique_ptr<PolicyFactory>> policies;
  for (const std::string& l : o.inner_loops) {
    std::string file = o.policy;
    if (file.empty())
      file = l == "pid" ? o.policy_pid : (l == "indi" ? o.policy_indi : o.policy_tde);
    std::string err;
    if (o.model_based) {
      policies.emplace_back(new ModelBasedFactory());
      continue;
    }
    policies.push_back(load(file, &err));
    if (!policies.back()) {
      std::fprintf(stderr, "fault_campaign: %s\n", err.c_str());
      return 2;
    }
  }

  // The flights' seeds: the first `seeds` draws of sim::Rng(seed), the same for every cell.
  std::vector<std::uint64_t> seeds;
  sim::Rng seeder(o.seed);
  for (int s = 0; s < o.seeds; ++s) seeds.push_back(seeder.next_u64());

  const std::size_t F = faults.size(), L = o.inner_loops.size(), S = seeds.size();
  std::vector<FlightResult> results(F * L * S);
  std::atomic<std::size_t> next{0};
  const auto t0 = std::chrono::steady_clock::now();
  std::printf(
      "fault_campaign: %zu faults x %zu inner loops x %zu seeds = %zu flights of %.1f s "
      "(injection at %.2f s), %d threads ...\n",
      F, L, S, results.size(), o.flight.duration_s, o.flight.inject_s, o.threads);
  std::fflush(stdout);
  const auto worker = [&]() {
    std::vector<std::unique_ptr<PolicyInstance>> mine(L);
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= results.size()) return;
      const std::size_t f = j / (L * S), l = (j / S) % L, s = j % S;
      if (!mine[l]) mine[l] = policies[l]->make();
      results[j] = fly_with(o.inner_loops[l], o.flight, faults[f], mine[l]->policy(), seeds[s]);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < o.threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Aggregate per fault x inner loop.
  std::vector<Cell> cells;
  const FlightResult* first_violation = nullptr;
  std::string first_violation_where;
  for (std::size_t f = 0; f < F; ++f)
    for (std::size_t l = 0; l < L; ++l) {
      Cell c;
      c.fault = faults[f];
      c.loop = o.inner_loops[l];
      std::vector<double> rmse, rec, band;
      for (std::size_t s = 0; s < S; ++s) {
        const FlightResult& r = results[(f * L + l) * S + s];
        ++c.flights;
        if (r.survived) {
          ++c.survived;
          rmse.push_back(r.rmse_m);
        }
        if (r.termination == "too_far") ++c.too_far;
        if (r.termination == "non_finite") ++c.non_finite;
        if (r.termination == "floor") ++c.floor;
        c.violations += r.violations;
        c.bad_ticks += r.bad_measurement_ticks;
        c.failsafe_ticks += r.failsafe_ticks;
        if (r.violations > 0 && first_violation == nullptr) {
          first_violation = &r;
          first_violation_where = std::string(fault_name(c.fault)) + ", " + c.loop +
                                  ", seed index " + std::to_string(s);
        }
        if (r.terminated_before_injection) {
          ++c.lost_before;  // no band, no recovery: the fault never acted
          continue;
        }
        if (std::isfinite(r.recovery_s)) ++c.recovered;
        rec.push_back(r.recovery_s);
        band.push_back(r.band_m);
      }
      c.rmse_m = median(rmse);
      c.recovery_s = median(rec);
      c.recovery_p90_s = quantile(rec, 0.9);
      c.band_m = median(band);
      cells.push_back(c);
    }

  std::printf(
      "\nsurvival: no termination (end effector > 5.5 m from the goal, non-finite state, base or "
      "end effector below z = 0) over all flights; lost pre: terminated before the injection\n"
      "the columns right of 'lost pre' are over the flights still flying at the injection:\n"
      "after inj.: survived to the end; band: largest end-effector error in the second before the "
      "injection\nrmse: end-effector position error from the injection to the end (surviving "
      "flights)\nrecovery: from the fault's end until the error stays within max(1.5 x band, 5 "
      "cm) for 0.5 s (never: infinite)\n\n");
  std::printf("%-14s %-5s %7s %9s %9s %10s %9s %9s %9s %10s %8s\n", "fault", "loop", "flights",
              "survival", "lost pre", "after inj.", "band p50", "rmse p50", "recovery", "recovered",
              "violat.");
  std::printf("%-14s %-5s %7s %9s %9s %10s %9s %9s %9s %10s %8s\n", "", "", "", "[%]", "", "[%]",
              "[cm]", "[cm]", "p50 [s]", "[%]", "[ticks]");
  for (const Cell& c : cells) {
    char rec[16], rmse[16], band[16], after[16], recd[16];
    const int flying = c.flights - c.lost_before;
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    const auto fmt = [](char* b, double x, const char* f, const char* none) {
      if (std::isfinite(x))
        std::snprintf(b, 16, f, x);
      else
        std::snprintf(b, 16, "%s", none);
    };
    fmt(rec, c.recovery_s, "%.2f", flying > 0 ? "never" : "-");
    fmt(rmse, 100 * c.rmse_m, "%.1f", "-");
    fmt(band, 100 * c.band_m, "%.1f", "-");
    fmt(after, flying > 0 ? 100.0 * c.survived / flying : kNaN, "%.0f", "-");
    fmt(recd, flying > 0 ? 100.0 * c.recovered / flying : kNaN, "%.0f", "-");
    std::printf("%-14s %-5s %7d %9.0f %9d %10s %9s %9s %9s %10s %8ld\n", fault_name(c.fault),
                c.loop.c_str(), c.flights, 100.0 * c.survived / c.flights, c.lost_before, after,
                band, rmse, rec, recd, c.violations);
  }
  std::printf("\n%zu flights in %.1f s wall\n", results.size(), wall_s);

  const auto num = [](double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
  };
  if (!o.csv.empty()) {
    std::ofstream f(o.csv);
    f << "fault,inner_loop,seed_index,survived,termination,terminated_at_s,band_m,rmse_m,"
         "recovery_s,violations,bad_measurement_ticks,failsafe_ticks,held_policy_ticks\n";
    for (std::size_t j = 0; j < results.size(); ++j) {
      const FlightResult& r = results[j];
      const std::size_t fi = j / (L * S), l = (j / S) % L, s = j % S;
      f << fault_name(faults[fi]) << ',' << o.inner_loops[l] << ',' << s << ',' << int(r.survived)
        << ',' << r.termination << ',' << r.terminated_at_s << ',' << r.band_m << ',' << r.rmse_m
        << ',' << r.recovery_s << ',' << r.violations << ',' << r.bad_measurement_ticks << ','
        << r.failsafe_ticks << ',' << r.held_policy_ticks << '\n';
    }
    if (!f) {
      std::fprintf(stderr, "fault_campaign: cannot write %s\n", o.csv.c_str());
      return 1;
    }
  }
  if (!o.json.empty()) {
    nlohmann::json jr = nlohmann::json::array();
    for (const Cell& c : cells)
      jr.push_back({{"fault", fault_name(c.fault)},
                    {"inner_loop", c.loop},
                    {"flights", c.flights},
                    {"survival_rate", double(c.survived) / c.flights},
                    {"rmse_m", num(c.rmse_m)},
                    {"recovery_s", num(c.recovery_s)},
                    {"recovery_p90_s", num(c.recovery_p90_s)},
                    {"flying_at_injection", c.flights - c.lost_before},
                    {"survival_after_injection",
                     c.flights > c.lost_before
                         ? nlohmann::json(double(c.survived) / (c.flights - c.lost_before))
                         : nlohmann::json(nullptr)},
                    {"recovered_rate",
                     c.flights > c.lost_before
                         ? nlohmann::json(double(c.recovered) / (c.flights - c.lost_before))
                         : nlohmann::json(nullptr)},
                    {"pre_fault_band_m", num(c.band_m)},
                    {"violations", c.violations},
                    {"terminations",
                     {{"too_far", c.too_far},
                      {"non_finite", c.non_finite},
                      {"floor", c.floor},
                      {"before_injection", c.lost_before}}},
                    {"bad_measurement_ticks", c.bad_ticks},
                    {"failsafe_ticks", c.failsafe_ticks}});
    nlohmann::json jp = nlohmann::json::object();
    for (std::size_t l = 0; l < L; ++l)
      jp[o.inner_loops[l]] = {{"file", policies[l]->file}, {"actor", policies[l]->description}};
    nlohmann::json jf = nlohmann::json::object();
    for (FaultKind k : faults) jf[fault_name(k)] = fault_description(k, o.flight.faults);
    nlohmann::json j{{"policies", jp},
                     {"seeds", o.seeds},
                     {"seed", o.seed},
                     {"duration_s", o.flight.duration_s},
                     {"inject_s", o.flight.inject_s},
                     {"recovery_band_factor", o.flight.band_factor},
                     {"recovery_band_floor_m", o.flight.band_floor_m},
                     {"recovery_hold_s", o.flight.recovery_hold_s},
                     {"faults", jf},
                     {"results", jr},
                     {"wall_s", wall_s}};
    o.controller.report(j);
    std::ofstream f(o.json);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "fault_campaign: cannot write %s\n", o.json.c_str());
      return 1;
    }
  }
  if (first_violation != nullptr) {
    std::fprintf(stderr,
                 "fault_campaign: ACTUATOR COMMAND VIOLATION (%s): %s\n(%ld violating ticks in "
                 "all)\n",
                 first_violation_where.c_str(), first_violation->first_violation.c_str(), [&] {
                   long n = 0;
                   for (const Cell& c : cells) n += c.violations;
                   return n;
                 }());
    return 3;
  }
  return 0;
}
