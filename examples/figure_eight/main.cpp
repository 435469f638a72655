// figure_eight: the paper's figure-eight experiment (its Table III, "baseline comparison") in
// simulation. For every payload x speed condition of a scenario file and every inner loop, N
// randomised trials fly the RL policy trained with that inner loop along a lemniscate, picking
// up a payload and dropping it off in flight; the table reports end-effector RMSE and success
// rate per cell. docs/figure_eight.md has the scenario format, the success definition, the
// commands and a results table. --help lists the options.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "../cli_checks.hpp"
#include "aeromanip/policy/mlp_format.hpp"
#include "aeromanip/sim/random.hpp"
#include "path.hpp"
#include "policy_file.hpp"
#include "scenario.hpp"
#include "trial.hpp"

namespace {

using namespace figure_eight;
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Options {
  std::string scenario_path;
  std::string plant;         ///< "" = the file's
  int trials = 0;            ///< 0 = the file's
  double preview_s = -1;     ///< < 0 = the file's
  double speed_ramp_s = -1;  ///< --speed-ramp S; < 0 = the file's
  int threads = 2;
  std::string json, out;
  bool no_plots = false;
  std::string rows = "conditions";  ///< table rows: "conditions" (the paper's) or "inner-loops"
  std::vector<std::string> policy_overrides;   ///< NAME=FILE
  bool goal_trim = false;                      ///< --goal-trim: on with the scenario's gains
  std::vector<std::string> heading_overrides;  ///< NAME=DEG
  std::vector<std::string> yaw_overrides;      ///< NAME=DEG (--yaw-range)
  std::vector<std::string> slew_overrides;     ///< NAME=RAD_S (--joint-slew)
  bool calibrated_arm = false;
  double goal_motion_gain = -1;       ///< --goal-motion K; < 0 = the file's
  double goal_motion_preview_s = -1;  ///< --goal-motion-preview S; < 0 = the file's
  bool apparent_gravity = false;      ///< --apparent-gravity
  std::string outer_loop;             ///< --outer-loop; "" = the file's
  double model_based_wn = -1;         ///< --model-based-wn; < 0 = the file's
};

/// The controller parameters of inner loop `name` (tde-literal: the paper's raw estimator) with
/// the scenario's controller settings for it (ControllerSpec).
template <class Inner>
typename aeromanip::FlightController<Inner, Actor>::Params loop_params(const Scenario& sc,
                                                                       const std::string& name) {
  auto p = controller_params<Inner>(name == "tde-literal");
  const ControllerSpec& c = sc.controller;
  aeromanip_apps::set_goal_trim(p.goal_trim, c.goal_trim, c.trim_gains, c.trim_active, c.trim_max);
  const auto it = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), name);
  if (it != sc.inner_loops.end()) {
    const std::size_t l = std::size_t(it - sc.inner_loops.begin());
    const double h = c.heading_frame_deg[l];
    p.heading_frame.enabled = std::isfinite(h);
    if (p.heading_frame.enabled) p.heading_frame.goal_heading_rad = float(h * kPi / 180.0);
    if (c.yaw_range_deg[l] < 180.0)
      aeromanip::set_yaw_action_range(p.action, float(c.yaw_range_deg[l] * kPi / 180.0));
    p.joint_slew_rate_rad_s = float(c.joint_slew_rad_s[l]);
  }
  p.goal_motion.relative_velocity = c.goal_relative_velocity;
  p.goal_motion.acceleration_gain = float(c.goal_acceleration_gain);
  p.goal_motion.apparent_gravity = c.goal_apparent_gravity;
  return p;
}

/// One (condition, inner loop) cell.
struct Cell {
  std::size_t condition = 0, loop = 0;
  std::vector<TrialResult> trials;
  double mean_rmse = kNaN, std_rmse = kNaN, success_rate = 0, grasp_rate = 0;
  /// Means over the flown trials of the along-track / cross-track RMSE and the mean lag.
  double mean_along = kNaN, mean_cross = kNaN, mean_lag = kNaN;
  int terminated = 0, flown = 0;
};

/// The column title of inner loop l; model_based: under the hand-written outer loop ("MB+").
const char* loop_title(const std::string& l, bool model_based = false) {
  if (l == "pid") return model_based ? "MB+PID" : "RL+PID";
  if (l == "indi") return model_based ? "MB+INDI+PID" : "RL+INDI+PID";
  if (l == "tde") return model_based ? "MB+tde (ours)" : "Ours (tde)";
  return model_based ? "MB+tde-literal" : "tde-literal";
}

/// The model-based outer loop for inner loop `name`: the nominal arm, and the action ranges its
/// controller decodes with (a yaw range of the scenario changes them).
ModelBasedOuter::Params model_based_params(const Scenario& sc, const std::string& name) {
  ModelBasedOuter::Params p;
  p.arm = aeromanip::default_platform<float>().arm;
  p.action = loop_params<aeromanip::DelayEstimatorController<float, 3>>(sc, name).action;
  p.dt_s = float(1.0 / kPolicyRateHz);
  p.wn_rad_s = float(sc.model_based_wn_rad_s);
  return p;
}

std::string condition_tag(const Condition& c) {
  char b[64];
  std::snprintf(b, sizeof b, "m%03dg_v%.2f", int(std::lround(c.payload_kg * 1000)), c.speed_m_s);
  return b;
}

std::string condition_title(const Condition& c) {
  char b[64];
  std::snprintf(b, sizeof b, "%d g, %.1f m/s", int(std::lround(c.payload_kg * 1000)), c.speed_m_s);
  return b;
}

/// x with `digits` decimals, "--" when not finite (a cell without a flown trial).
std::string fixed(double x, int digits) {
  if (!std::isfinite(x)) return "--";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

/// Fly the trials of one job list on one plant type, `threads` workers pulling jobs in order;
/// every trial's outcome depends only on its own setup, so the results do not depend on the
/// thread count.
template <class PlantT, class Outer>
bool run_all(const Scenario& sc, const Lemniscate& path, const std::vector<Outer>& actors,
             std::vector<Cell>& cells, int threads, bool trace, std::string& error) {
  std::vector<std::uint64_t> seeds(static_cast<std::size_t>(sc.trials));
  aeromanip::sim::Rng seeder(sc.seed);
  for (auto& s : seeds) s = seeder.next_u64();
  struct Job {
    std::size_t cell, trial;
  };
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    cells[c].trials.assign(seeds.size(), TrialResult{});
    for (std::size_t t = 0; t < seeds.size(); ++t) jobs.push_back({c, t});
  }
  const auto p_tde = loop_params<aeromanip::DelayEstimatorController<float, 3>>(sc, "tde");
  const auto p_lit = loop_params<aeromanip::DelayEstimatorController<float, 3>>(sc, "tde-literal");
  const auto p_pid = loop_params<aeromanip::CascadedPidController<float, 3>>(sc, "pid");
  const auto p_indi = loop_params<aeromanip::IndiController<float, 3>>(sc, "indi");
  for (const char* m : {p_tde.validate(), p_lit.validate(), p_pid.validate(), p_indi.validate()})
    if (m != nullptr) {
      error = m;
      return false;
    }
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex err_mutex;
  const bool tty = isatty(fileno(stderr)) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  const auto worker = [&]() {
    std::vector<std::unique_ptr<Outer>> mine;  // a policy copy per loop (update() has state)
    for (const Outer& a : actors) mine.emplace_back(new Outer(a));
    PlantT plant(path);
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      Cell& cell = cells[jobs[j].cell];
      TrialSetup setup;
      setup.scenario = &sc;
      setup.path = &path;
      setup.condition = sc.conditions[cell.condition];
      setup.seed = seeds[jobs[j].trial];
      setup.record_trace = trace;
      const std::string& loop = sc.inner_loops[cell.loop];
      Outer& actor = *mine[cell.loop];
      TrialResult r;
      if (loop == "pid")
        r = fly_trial<aeromanip::CascadedPidController<float, 3>, Outer>(setup, p_pid, actor,
                                                                         plant);
      else if (loop == "indi")
        r = fly_trial<aeromanip::IndiController<float, 3>, Outer>(setup, p_indi, actor, plant);
      else if (loop == "tde")
        r = fly_trial<aeromanip::DelayEstimatorController<float, 3>, Outer>(setup, p_tde, actor,
                                                                            plant);
      else
        r = fly_trial<aeromanip::DelayEstimatorController<float, 3>, Outer>(setup, p_lit, actor,
                                                                            plant);
      cell.trials[jobs[j].trial] = std::move(r);
      const std::size_t d = done.fetch_add(1) + 1;
      if (jobs.size() >= 8) {
        const std::lock_guard<std::mutex> lock(err_mutex);
        const double el =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const bool milestone = d * 10 / jobs.size() != (d - 1) * 10 / jobs.size();
        if (tty || milestone || d == jobs.size())
          std::fprintf(stderr, "%sfigure_eight: %zu/%zu trials, %.0f s elapsed, ~%.0f s left%s",
                       tty ? "\r" : "", d, jobs.size(), el,
                       el / double(d) * double(jobs.size() - d), tty ? "   " : "\n");
      }
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (tty && jobs.size() >= 8) std::fprintf(stderr, "\n");
  return true;
}

void summarise(Cell& c) {
  double sum = 0, sq = 0, along = 0, cross = 0, lag = 0;
  int n = 0, succ = 0, grasped = 0;
  for (const TrialResult& r : c.trials) {
    if (r.success) ++succ;
    if (r.grasped) ++grasped;
    if (r.terminated) {
      ++c.terminated;
      continue;
    }
    sum += r.rmse_m;
    along += r.along_track_rmse_m;
    cross += r.cross_track_rmse_m;
    lag += r.lag_mean_m;
    ++n;
  }
  c.flown = n;
  c.mean_rmse = n > 0 ? sum / n : kNaN;
  c.mean_along = n > 0 ? along / n : kNaN;
  c.mean_cross = n > 0 ? cross / n : kNaN;
  c.mean_lag = n > 0 ? lag / n : kNaN;
  for (const TrialResult& r : c.trials)
    if (!r.terminated) sq += (r.rmse_m - c.mean_rmse) * (r.rmse_m - c.mean_rmse);
  c.std_rmse = n > 1 ? std::sqrt(sq / (n - 1)) : kNaN;  // sample std: needs two
  c.success_rate = c.trials.empty() ? 0.0 : double(succ) / double(c.trials.size());
  c.grasp_rate = c.trials.empty() ? 0.0 : double(grasped) / double(c.trials.size());
}

bool write_trace(const fs::path& file, const TrialResult& r) {
  std::FILE* f = std::fopen(file.string().c_str(), "w");
  if (f == nullptr) return false;
  std::fprintf(f, "t_s,goal_x_m,goal_y_m,goal_z_m,ee_x_m,ee_y_m,ee_z_m,error_m,grasp_state\n");
  for (const TraceSample& s : r.trace)
    std::fprintf(f, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d\n", double(s.t_s),
                 double(s.goal.x()), double(s.goal.y()), double(s.goal.z()), double(s.ee.x()),
                 double(s.ee.y()), double(s.ee.z()), double(s.error_m), s.grasp);
  return std::fclose(f) == 0;
}

/// gnuplot scripts (PNG through pngcairo and SVG) for the path, the error over time and the
/// table; run when gnuplot is on the PATH.
void write_plots(const Scenario& sc, const Lemniscate& path, const std::vector<Cell>& cells,
                 std::size_t plot_condition, const fs::path& out, bool run_gnuplot) {
  const fs::path dir = out / "plots";
  fs::create_directories(dir);
  const bool vertical = sc.trajectory.plane == Plane::kVertical;
  {
    std::ofstream f(dir / "planned_path.csv");
    f << "x_m,y_m,z_m\n";
    const int n = 2000;
    for (int i = 0; i <= n; ++i) {
      const Eigen::Vector3d p = path.position(path.lap_length_m() * i / n);
      f << p.x() << ',' << p.y() << ',' << p.z() << '\n';
    }
    std::ofstream m(dir / "markers.csv");
    const Eigen::Vector3d pu = path.position(sc.payload.pick_up_fraction * path.total_length_m());
    const Eigen::Vector3d dr = path.position(sc.payload.drop_off_fraction * path.total_length_m());
    const Eigen::Vector3d st = path.position(0);
    m << "x_m,y_m,z_m,label\n"
      << pu.x() << ',' << pu.y() << ',' << pu.z() << ",pick-up\n"
      << dr.x() << ',' << dr.y() << ',' << dr.z() << ",drop-off\n"
      << st.x() << ',' << st.y() << ',' << st.z() << ",start\n";
  }
  {
    std::ofstream f(dir / "table.dat");
    // Tab-separated; a cell without a flown trial is written as NaN (no bar).
    f << "# condition";
    for (const std::string& l : sc.inner_loops) f << '\t' << l << '\t' << l << "_std";
    f << '\n';
    for (std::size_t c = 0; c < sc.conditions.size(); ++c) {
      f << condition_title(sc.conditions[c]);
      for (const Cell& cell : cells)
        if (cell.condition == c)
          f << '\t' << (std::isfinite(cell.mean_rmse) ? std::to_string(cell.mean_rmse) : "NaN")
            << '\t' << (std::isfinite(cell.std_rmse) ? std::to_string(cell.std_rmse) : "NaN");
      f << '\n';
    }
  }
  const Condition& pc = sc.conditions[plot_condition];
  const std::string tag = condition_tag(pc);
  const SpeedProfile speed{pc.speed_m_s, sc.trajectory.speed_ramp_s};
  const double t_pick =
      sc.settle_s + speed.passing_time(sc.payload.pick_up_fraction, path.total_length_m());
  const double t_drop =
      sc.settle_s + speed.passing_time(sc.payload.drop_off_fraction, path.total_length_m());
  const char* colours[] = {"#d62728", "#ff7f0e", "#1f77b4", "#2ca02c"};
  std::ofstream g(dir / "plots.gp");
  g << "# gnuplot " << (dir / "plots.gp").string()
    << " (run from the output folder); written by figure_eight\n"
    << "set datafile separator ','\nset key outside right top\nset grid\n";
  for (const char* term : {"png", "svg"}) {
    const std::string ext = term;
    if (ext == "png")
      g << "set terminal pngcairo size 1000,640 font ',11'\n";
    else
      g << "set terminal svg size 1000,640 font 'sans,11' background '#ffffff'\n";
    // Path plot.
    g << "set output 'plots/path." << ext << "'\n"
      << "set title 'Planned vs executed end-effector path, " << condition_title(pc)
      << ", trial 0 (" << sc.plant << " plant)'\n"
      << "set xlabel 'x [m]'\nset ylabel '" << (vertical ? "z" : "y") << " [m]'\n"
      << "set size ratio -1\n"
      << "plot 'plots/planned_path.csv' every ::1 using 1:" << (vertical ? 3 : 2)
      << " with lines lw 3 lc rgb '#000000' dt 2 title 'planned'";
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      g << ", \\\n  'trials/" << tag << "_" << sc.inner_loops[l]
        << "_trial00.csv' every ::1 using 5:" << (vertical ? 7 : 6) << " with lines lw 1.5 lc rgb '"
        << colours[l % 4] << "' title '"
        << loop_title(sc.inner_loops[l], sc.outer_loop == "model_based") << "'";
    g << ", \\\n  'plots/markers.csv' every ::1::1 using 1:" << (vertical ? 3 : 2)
      << " with points pt 7 ps 2.5 lc rgb '#9467bd' title 'pick-up'"
      << ", \\\n  'plots/markers.csv' every ::2::2 using 1:" << (vertical ? 3 : 2)
      << " with points pt 5 ps 2.5 lc rgb '#8c564b' title 'drop-off'"
      << ", \\\n  'plots/markers.csv' every ::3::3 using 1:" << (vertical ? 3 : 2)
      << " with points pt 9 ps 2.5 lc rgb '#000000' title 'start'\n"
      << "set size noratio\n";
    // Error over time.
    g << "set output 'plots/error." << ext << "'\n"
      << "set title 'End-effector error, " << condition_title(pc) << ", trial 0'\n"
      << "set xlabel 'time [s]'\nset ylabel 'error [m]'\n"
      << "set arrow 1 from " << sc.settle_s << ", graph 0 to " << sc.settle_s
      << ", graph 1 nohead dt 3 lc rgb '#7f7f7f'\n"
      << "set arrow 2 from " << t_pick << ", graph 0 to " << t_pick
      << ", graph 1 nohead dt 2 lc rgb '#9467bd'\n"
      << "set arrow 3 from " << t_drop << ", graph 0 to " << t_drop
      << ", graph 1 nohead dt 2 lc rgb '#8c564b'\n"
      << "set label 1 'moving' at " << sc.settle_s << ", graph 0.95 offset 0.5,0\n"
      << "set label 2 'pick-up' at " << t_pick << ", graph 0.9 offset 0.5,0\n"
      << "set label 3 'drop-off' at " << t_drop << ", graph 0.85 offset 0.5,0\n"
      << "plot ";
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      g << (l == 0 ? "" : ", \\\n  ") << "'trials/" << tag << "_" << sc.inner_loops[l]
        << "_trial00.csv' every ::1 using 1:8 with lines lw 1.5 lc rgb '" << colours[l % 4]
        << "' title '" << loop_title(sc.inner_loops[l], sc.outer_loop == "model_based") << "'";
    g << "\nunset arrow\nunset label\n";
    // Bar chart of the table.
    g << "set output 'plots/table." << ext << "'\n"
      << "set datafile separator tab\n"
      << "set title 'Mean end-effector RMSE per condition (error bars: std across trials)'\n"
      << "set xlabel ''\nset ylabel 'RMSE [m]'\nset yrange [0:*]\n"
      << "set style data histogram\nset style histogram errorbars gap 2 lw 1\n"
      << "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset xtics nomirror\n"
      << "plot ";
    // Only inner loops with at least one flown cell (gnuplot refuses an all-NaN column).
    bool first = true;
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l) {
      bool any = false;
      for (const Cell& cell : cells) any = any || (cell.loop == l && std::isfinite(cell.mean_rmse));
      if (!any) continue;
      g << (first ? "" : ", \\\n  ") << "'plots/table.dat' using " << 2 + 2 * l << ":" << 3 + 2 * l
        << (first ? ":xtic(1)" : "") << " title '"
        << loop_title(sc.inner_loops[l], sc.outer_loop == "model_based") << "' lc rgb '"
        << colours[l % 4] << "'";
      first = false;
    }
    if (first) g << "NaN notitle";
    g << "\nset datafile separator ','\nset yrange [*:*]\n";
  }
  g.close();
  if (!run_gnuplot) return;
  const std::string cmd = "cd '" + out.string() + "' && gnuplot plots/plots.gp";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    std::fprintf(stderr, "figure_eight: gnuplot not found, plots/plots.gp written but not run\n");
    return;
  }
  if (std::system(cmd.c_str()) != 0)
    std::fprintf(stderr, "figure_eight: gnuplot failed on %s\n", (dir / "plots.gp").c_str());
}

int run(const Options& o) {
  ScenarioResult sr = load_scenario(o.scenario_path);
  if (!sr.ok) {
    std::fprintf(stderr, "figure_eight: %s\n", sr.error.message().c_str());
    return 2;
  }
  Scenario sc = sr.scenario;
  if (!o.plant.empty()) sc.plant = o.plant;
  if (o.trials > 0) sc.trials = o.trials;
  if (o.preview_s >= 0) sc.trajectory.preview_s = o.preview_s;
  if (o.speed_ramp_s >= 0) sc.trajectory.speed_ramp_s = o.speed_ramp_s;
  if (o.goal_trim) sc.controller.goal_trim = true;
  if (o.calibrated_arm) sc.controller.calibrated_arm = true;
  if (o.goal_motion_gain >= 0) {
    sc.controller.goal_relative_velocity = true;
    sc.controller.goal_acceleration_gain = o.goal_motion_gain;
  }
  if (o.goal_motion_preview_s >= 0)
    sc.controller.goal_acceleration_preview_s = o.goal_motion_preview_s;
  if (o.apparent_gravity) sc.controller.goal_apparent_gravity = true;
  // Both act on the fed-forward acceleration: without a gain they would silently do nothing.
  const char* needs_gain = sc.controller.goal_apparent_gravity ? "--apparent-gravity"
                           : sc.controller.goal_acceleration_preview_s > 0.0
                               ? "--goal-motion-preview"
                               : nullptr;
  if (needs_gain && !(sc.controller.goal_acceleration_gain > 0.0)) {
    std::fprintf(stderr,
                 "figure_eight: %s needs the goal acceleration fed forward (--goal-motion K with "
                 "K > 0, or the scenario's controller.goal_motion.acceleration_gain)\n",
                 needs_gain);
    return 2;
  }
  // NAME=VALUE overrides of a per-loop setting: NAME one of the scenario's inner loops, VALUE
  // in [lo, hi].
  const auto override_values = [&sc](const std::vector<std::string>& ovs, const char* option,
                                     const char* unit, double lo, double hi,
                                     std::vector<double>& out) {
    for (const std::string& ov : ovs) {
      const std::size_t eq = ov.find('=');
      const std::string name = eq == std::string::npos ? std::string() : ov.substr(0, eq);
      const auto it = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), name);
      double value = kNaN;
      bool ok = it != sc.inner_loops.end() && eq + 1 < ov.size();
      if (ok) {
        char* end = nullptr;
        const std::string v = ov.substr(eq + 1);
        value = std::strtod(v.c_str(), &end);
        ok = end != nullptr && *end == '\0' && std::isfinite(value) && value >= lo && value <= hi;
      }
      if (!ok) {
        std::fprintf(stderr,
                     "figure_eight: %s %s: expected NAME=%s with NAME one of the scenario's "
                     "inner loops and %s a number in [%g, %g]\n",
                     option, ov.c_str(), unit, unit, lo, hi);
        return false;
      }
      out[std::size_t(it - sc.inner_loops.begin())] = value;
    }
    // tde-literal flies tde's policy: it follows a tde override unless it is named itself
    // (as in the scenario file).
    const auto lit = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), "tde-literal");
    const auto tde = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), "tde");
    const auto named = [&ovs](const std::string& n) {
      return std::any_of(ovs.begin(), ovs.end(),
                         [&n](const std::string& ov) { return ov.rfind(n + "=", 0) == 0; });
    };
    if (lit != sc.inner_loops.end() && tde != sc.inner_loops.end() && named("tde") &&
        !named("tde-literal"))
      out[std::size_t(lit - sc.inner_loops.begin())] =
          out[std::size_t(tde - sc.inner_loops.begin())];
    return true;
  };
  if (!override_values(o.heading_overrides, "--heading-frame", "DEG", -180.0, 180.0,
                       sc.controller.heading_frame_deg) ||
      !override_values(o.yaw_overrides, "--yaw-range", "DEG", 1.0, 180.0,
                       sc.controller.yaw_range_deg) ||
      !override_values(o.slew_overrides, "--joint-slew", "RAD_S", 0.0, 100.0,
                       sc.controller.joint_slew_rad_s))
    return 2;
  for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
    if (sc.controller.yaw_range_deg[l] < 180.0 &&
        !std::isfinite(sc.controller.heading_frame_deg[l])) {
      std::fprintf(stderr,
                   "figure_eight: inner loop %s: a yaw range narrower than 180 deg needs its "
                   "heading frame (controller.heading_frame_deg or --heading-frame)\n",
                   sc.inner_loops[l].c_str());
      return 2;
    }
  {
    std::string frames;
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      if (std::isfinite(sc.controller.heading_frame_deg[l]))
        frames += " " + sc.inner_loops[l] + " " + fixed(sc.controller.heading_frame_deg[l], 0) +
                  (sc.controller.yaw_range_deg[l] < 180.0
                       ? " (yaw +-" + fixed(sc.controller.yaw_range_deg[l], 0) + ")"
                       : std::string());
    std::string slews;
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      if (sc.controller.joint_slew_rad_s[l] > 0.0)
        slews += " " + sc.inner_loops[l] + " " + fixed(sc.controller.joint_slew_rad_s[l], 1);
    std::string motion;
    if (sc.controller.goal_relative_velocity || sc.controller.goal_acceleration_gain > 0.0)
      motion = std::string("; goal motion (") +
               (sc.controller.goal_relative_velocity ? "relative velocity, " : "") +
               "acceleration gain " + fixed(sc.controller.goal_acceleration_gain, 2) +
               (sc.controller.goal_acceleration_preview_s > 0.0
                    ? ", " + fixed(sc.controller.goal_acceleration_preview_s, 3) + " s ahead"
                    : std::string()) +
               (sc.controller.goal_apparent_gravity ? ", apparent gravity" : "") + ")";
    if (sc.controller.goal_trim || sc.controller.calibrated_arm || !frames.empty() ||
        !slews.empty() || !motion.empty())
      std::printf("figure_eight: controllers beyond the paper's:%s%s%s%s%s%s%s\n",
                  sc.controller.goal_trim ? " goal trim;" : "",
                  frames.empty() ? "" : " heading frame [deg]", frames.c_str(),
                  slews.empty() ? "" : "; joint slew [rad/s]", slews.c_str(),
                  sc.controller.calibrated_arm ? "; calibrated arm" : "", motion.c_str());
  }
  if (sc.trajectory.preview_s > 0)
    std::printf(
        "figure_eight: the controller is given the goal %.2f s ahead on the path (a "
        "preview, not the paper's experiment); errors are against the true goal\n",
        sc.trajectory.preview_s);
  if (sc.trajectory.speed_ramp_s > 0)
    std::printf(
        "figure_eight: the goal's speed ramps up from rest over %.2f s (the error during the "
        "ramp counts)\n",
        sc.trajectory.speed_ramp_s);
  if (!o.outer_loop.empty() && o.outer_loop != sc.outer_loop) {
    if (o.outer_loop == "policy") {
      std::fprintf(stderr,
                   "figure_eight: --outer-loop policy: %s names no policies (its outer_loop is "
                   "\"model_based\"); use a scenario with policies\n",
                   o.scenario_path.c_str());
      return 2;
    }
    sc.outer_loop = o.outer_loop;
    sc.policy_paths.assign(sc.inner_loops.size(), std::string());
    sc.policy_fields.assign(sc.inner_loops.size(), std::string());
  }
  const bool model_based = sc.outer_loop == "model_based";
  if (o.model_based_wn > 0) {
    if (!model_based) {
      std::fprintf(stderr,
                   "figure_eight: --model-based-wn needs the model-based outer loop (outer_loop "
                   "\"model_based\" or --outer-loop model_based)\n");
      return 2;
    }
    sc.model_based_wn_rad_s = o.model_based_wn;
  }
  if (model_based && !o.policy_overrides.empty()) {
    std::fprintf(stderr,
                 "figure_eight: --policy: the outer loop is the model-based one (outer_loop "
                 "\"model_based\"), which flies no policy\n");
    return 2;
  }
  for (const std::string& ov : o.policy_overrides) {
    const std::size_t eq = ov.find('=');
    const std::string name = eq == std::string::npos ? std::string() : ov.substr(0, eq);
    const auto it = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), name);
    if (it == sc.inner_loops.end() || eq + 1 >= ov.size()) {
      std::fprintf(stderr,
                   "figure_eight: --policy %s: expected NAME=FILE with NAME one of the "
                   "scenario's inner loops\n",
                   ov.c_str());
      return 2;
    }
    sc.policy_paths[std::size_t(it - sc.inner_loops.begin())] = ov.substr(eq + 1);
    sc.policy_fields[std::size_t(it - sc.inner_loops.begin())] = "--policy " + name;
    // tde-literal flies the tde policy unless it names its own: it follows a tde override too.
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      if (name == "tde" && sc.inner_loops[l] == "tde-literal" &&
          sc.policy_fields[l] == "policies.tde") {
        sc.policy_paths[l] = ov.substr(eq + 1);
        sc.policy_fields[l] = "--policy tde";
      }
  }
#ifndef AEROMANIP_WITH_MUJOCO
  if (sc.plant == "mujoco") {
    std::fprintf(stderr,
                 "figure_eight: %s: plant: \"mujoco\" needs a build with MuJoCo "
                 "(libmujoco-dev); this one has only \"ours\"\n",
                 o.scenario_path.c_str());
    return 2;
  }
#endif
  // Every policy is loaded (and its goldens checked) before anything flies.
  std::vector<Actor> actors(model_based ? 0 : sc.inner_loops.size());
  std::vector<ModelBasedOuter> outers;
  if (model_based)
    for (const std::string& l : sc.inner_loops) {
      const ModelBasedOuter::Params p = model_based_params(sc, l);
      if (const char* m = p.validate()) {
        std::fprintf(stderr, "figure_eight: %s: inner loop %s: %s\n", o.scenario_path.c_str(),
                     l.c_str(), m);
        return 2;
      }
      outers.emplace_back(p);
    }
  for (std::size_t l = 0; l < actors.size(); ++l) {
    const aeromanip::MlpLoadResult r = load_actor_file(sc.policy_paths[l], actors[l]);
    if (!r.ok()) {
      std::fprintf(stderr,
                   "figure_eight: %s: %s: expected a 33-128-128-10 ELU float32 or bfloat16 "
                   "AEROMLP policy: %s\n",
                   o.scenario_path.c_str(), sc.policy_fields[l].c_str(), r.message.c_str());
      return 2;
    }
  }
  const Lemniscate path(sc.trajectory);
  std::vector<Cell> cells;
  for (std::size_t c = 0; c < sc.conditions.size(); ++c)
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l) cells.push_back({c, l, {}});

  std::printf(
      "figure_eight: %s (%s), %s plant, %d trials per cell, %zu conditions x %zu inner loops\n"
      "path: %s lemniscate, %.2f x %.2f m half-extents, %d lap(s) of %.2f m, centre (%.2f, "
      "%.2f, %.2f) m, %s\n",
      sc.name.c_str(), o.scenario_path.c_str(), sc.plant.c_str(), sc.trials, sc.conditions.size(),
      sc.inner_loops.size(), sc.trajectory.shape == Shape::kGerono ? "Gerono" : "Bernoulli",
      sc.trajectory.half_width_m, sc.trajectory.half_height_m, sc.trajectory.laps,
      path.lap_length_m(), sc.trajectory.centre_m.x(), sc.trajectory.centre_m.y(),
      sc.trajectory.centre_m.z(),
      sc.trajectory.plane == Plane::kHorizontal ? "horizontal" : "vertical");
  if (model_based)
    std::printf(
        "outer loop: the hand-written model-based one (pipeline/model_based_outer_loop.hpp, wn "
        "%.2f rad/s) over every inner loop, not the RL policies\n",
        sc.model_based_wn_rad_s);
  else
    for (std::size_t l = 0; l < sc.inner_loops.size(); ++l)
      std::printf("policy %-11s %s\n", sc.inner_loops[l].c_str(), sc.policy_paths[l].c_str());
  std::fflush(stdout);

  const bool trace = !o.out.empty();
  std::string error;
  const auto t0 = std::chrono::steady_clock::now();
  bool ok = false;
  if (sc.plant == "ours") {
    ok = model_based ? run_all<OursPlant>(sc, path, outers, cells, o.threads, trace, error)
                     : run_all<OursPlant>(sc, path, actors, cells, o.threads, trace, error);
  } else {
#ifdef AEROMANIP_WITH_MUJOCO
    ok = model_based
             ? run_all<MujocoPlantAdapter>(sc, path, outers, cells, o.threads, trace, error)
             : run_all<MujocoPlantAdapter>(sc, path, actors, cells, o.threads, trace, error);
#endif
  }
  if (!ok) {
    std::fprintf(stderr, "figure_eight: %s\n", error.c_str());
    return 1;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (Cell& c : cells) summarise(c);

  // Per inner loop: condition-averaged mean RMSE, mean of the per-condition std, reduction of
  // the averaged mean RMSE against RL+PID.
  const std::size_t L = sc.inner_loops.size();
  std::vector<double> loop_mean(L, 0), loop_std(L, 0);
  std::vector<int> loop_n(L, 0), loop_n_std(L, 0);
  for (const Cell& c : cells) {
    if (std::isfinite(c.mean_rmse)) {
      loop_mean[c.loop] += c.mean_rmse;
      ++loop_n[c.loop];
    }
    if (std::isfinite(c.std_rmse)) {
      loop_std[c.loop] += c.std_rmse;
      ++loop_n_std[c.loop];
    }
  }
  for (std::size_t l = 0; l < L; ++l) {
    loop_mean[l] = loop_n[l] == int(sc.conditions.size()) ? loop_mean[l] / loop_n[l] : kNaN;
    loop_std[l] = loop_n_std[l] > 0 ? loop_std[l] / loop_n_std[l] : kNaN;
  }
  const auto pid = std::find(sc.inner_loops.begin(), sc.inner_loops.end(), "pid");
  const double pid_mean =
      pid == sc.inner_loops.end() ? kNaN : loop_mean[std::size_t(pid - sc.inner_loops.begin())];
  std::vector<double> reduction(L, kNaN);
  for (std::size_t l = 0; l < L; ++l) reduction[l] = 1.0 - loop_mean[l] / pid_mean;

  // The table as the paper's Table III (rows payload x speed, then the RMSE std. and RMSE red.
  // rows; columns the inner loops), or transposed (--rows inner-loops).
  const auto entry = [&](std::size_t c, std::size_t l) {
    for (const Cell& cell : cells)
      if (cell.condition == c && cell.loop == l) {
        char b[40];
        std::snprintf(b, sizeof b, "%s / %.0f%s", fixed(cell.mean_rmse, 3).c_str(),
                      100 * cell.success_rate, cell.terminated > 0 ? "*" : "");
        return std::string(b);
      }
    return std::string("?");
  };
  std::printf("\nBaseline comparison on the figure-eight path: RMSE [m] / success rate [%%]\n");
  if (o.rows == "conditions") {
    std::printf("%-8s %-9s", "Payload", "Speed");
    for (const std::string& l : sc.inner_loops) std::printf(" %15s", loop_title(l, model_based));
    std::printf("\n");
    for (std::size_t c = 0; c < sc.conditions.size(); ++c) {
      std::printf(
          "%-8s %-9s",
          (std::to_string(int(std::lround(sc.conditions[c].payload_kg * 1000))) + " g").c_str(),
          (std::to_string(sc.conditions[c].speed_m_s).substr(0, 4) + " m/s").c_str());
      for (std::size_t l = 0; l < L; ++l) std::printf(" %15s", entry(c, l).c_str());
      std::printf("\n");
    }
    std::printf("%-18s", "RMSE std. [m]");
    for (std::size_t l = 0; l < L; ++l) std::printf(" %15s", fixed(loop_std[l], 3).c_str());
    std::printf("\n%-18s", "RMSE red. [%]");
    for (std::size_t l = 0; l < L; ++l) std::printf(" %15s", fixed(100 * reduction[l], 1).c_str());
  } else {
    std::printf("%-14s", "Inner loop");
    for (const Condition& c : sc.conditions) std::printf(" %16s", condition_title(c).c_str());
    std::printf(" %14s %14s\n", "RMSE std. [m]", "RMSE red. [%]");
    for (std::size_t l = 0; l < L; ++l) {
      std::printf("%-14s", loop_title(sc.inner_loops[l], model_based));
      for (std::size_t c = 0; c < sc.conditions.size(); ++c)
        std::printf(" %16s", entry(c, l).c_str());
      std::printf(" %14s %14s\n", fixed(loop_std[l], 3).c_str(),
                  fixed(100 * reduction[l], 1).c_str());
    }
  }
  std::printf(
      "\nRMSE over the moving part, mean over the trials that flew the whole path (* = some "
      "trials terminated;\nthey count as failures; -- = none flew the whole path); RMSE std: mean "
      "over the conditions of the "
      "std across trials;\nRMSE red.: reduction of the condition-averaged mean RMSE against "
      "%s. Success: flew the\nwhole path, grasped the payload within %.2f m of the pick-up "
      "point (+-%.1f s), end-effector\nerror <= %.2f m throughout the moving part. %.1f s wall "
      "time on %d thread(s).\n",
      loop_title("pid", model_based), sc.payload.tolerance_m, sc.payload.window_s, sc.max_error_m,
      wall_s, o.threads);

  if (!o.out.empty()) {
    const fs::path out(o.out);
    fs::create_directories(out / "trials");
    for (const Cell& c : cells)
      for (std::size_t t = 0; t < c.trials.size(); ++t) {
        char name[160];
        std::snprintf(name, sizeof name, "%s_%s_trial%02zu.csv",
                      condition_tag(sc.conditions[c.condition]).c_str(),
                      sc.inner_loops[c.loop].c_str(), t);
        if (!write_trace(out / "trials" / name, c.trials[t])) {
          std::fprintf(stderr, "figure_eight: cannot write %s\n", (out / "trials" / name).c_str());
          return 1;
        }
      }
    std::ofstream f(out / "trials.csv");
    f << "payload_kg,speed_m_s,inner_loop,trial,seed,success,terminated,rmse_m,max_error_m,"
         "grasped,grasp_time_s,grasp_error_m,drop_error_m,along_track_rmse_m,cross_track_rmse_m,"
         "lag_mean_m,termination\n";
    std::vector<std::uint64_t> seeds(static_cast<std::size_t>(sc.trials));
    aeromanip::sim::Rng seeder(sc.seed);
    for (auto& s : seeds) s = seeder.next_u64();
    for (const Cell& c : cells)
      for (std::size_t t = 0; t < c.trials.size(); ++t) {
        const TrialResult& r = c.trials[t];
        f << sc.conditions[c.condition].payload_kg << ',' << sc.conditions[c.condition].speed_m_s
          << ',' << sc.inner_loops[c.loop] << ',' << t << ',' << seeds[t] << ',' << r.success << ','
          << r.terminated << ',' << r.rmse_m << ',' << r.max_error_m << ',' << r.grasped << ','
          << r.grasp_time_s << ',' << r.grasp_error_m << ',' << r.drop_error_m << ','
          << r.along_track_rmse_m << ',' << r.cross_track_rmse_m << ',' << r.lag_mean_m << ",\""
          << r.termination << "\"\n";
      }
    write_plots(sc, path, cells, sc.conditions.size() - 1, out, !o.no_plots);
  }

  if (!o.json.empty()) {
    nlohmann::json results = nlohmann::json::array();
    for (const Cell& c : cells)
      results.push_back({{"payload_kg", sc.conditions[c.condition].payload_kg},
                         {"speed_m_s", sc.conditions[c.condition].speed_m_s},
                         {"inner_loop", sc.inner_loops[c.loop]},
                         {"rmse_m", num(c.mean_rmse)},
                         {"rmse_std_m", num(c.std_rmse)},
                         {"success_rate", c.success_rate},
                         {"grasp_rate", c.grasp_rate},
                         {"along_track_rmse_m", num(c.mean_along)},
                         {"cross_track_rmse_m", num(c.mean_cross)},
                         {"lag_mean_m", num(c.mean_lag)},
                         {"trials", c.trials.size()},
                         {"terminated", c.terminated},
                         {"plant", sc.plant}});
    nlohmann::json summary = nlohmann::json::array();
    for (std::size_t l = 0; l < L; ++l)
      summary.push_back(
          {{"inner_loop", sc.inner_loops[l]},
           {"policy", model_based ? nlohmann::json() : nlohmann::json(sc.policy_paths[l])},
           {"heading_frame_deg", num(sc.controller.heading_frame_deg[l])},
           {"yaw_range_deg", sc.controller.yaw_range_deg[l]},
           {"joint_slew_rad_s", sc.controller.joint_slew_rad_s[l]},
           {"mean_rmse_m", num(loop_mean[l])},
           {"rmse_std_m", num(loop_std[l])},
           {"rmse_reduction_vs_pid", num(reduction[l])}});
    nlohmann::json j{{"scenario", sc.name},
                     {"scenario_file", o.scenario_path},
                     {"plant", sc.plant},
                     {"outer_loop", sc.outer_loop},
                     {"model_based_wn_rad_s",
                      model_based ? nlohmann::json(sc.model_based_wn_rad_s) : nlohmann::json()},
                     {"trials", sc.trials},
                     {"seed", sc.seed},
                     {"lap_length_m", path.lap_length_m()},
                     {"preview_s", sc.trajectory.preview_s},
                     {"speed_ramp_s", sc.trajectory.speed_ramp_s},
                     {"controller",
                      {{"goal_trim", sc.controller.goal_trim},
                       {"goal_trim_gains", sc.controller.trim_gains},
                       {"goal_trim_active", sc.controller.trim_active},
                       {"goal_trim_max", sc.controller.trim_max},
                       {"calibrated_arm", sc.controller.calibrated_arm},
                       {"goal_relative_velocity", sc.controller.goal_relative_velocity},
                       {"goal_acceleration_gain", sc.controller.goal_acceleration_gain},
                       {"goal_acceleration_preview_s", sc.controller.goal_acceleration_preview_s},
                       {"goal_apparent_gravity", sc.controller.goal_apparent_gravity}}},
                     {"success",
                      {{"max_error_m", sc.max_error_m},
                       {"grasp_tolerance_m", sc.payload.tolerance_m},
                       {"grasp_window_s", sc.payload.window_s}}},
                     {"wall_s", wall_s},
                     {"threads", o.threads},
                     {"results", results},
                     {"summary", summary}};
    std::ofstream f(o.json);
    f << j.dump(2) << "\n";
    if (!f) {
      std::fprintf(stderr, "figure_eight: cannot write %s\n", o.json.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The paper's figure-eight experiment (Table III) in simulation: RL policy + inner loop "
      "tracking a lemniscate with in-flight pick-up and drop-off"};
  Options o;
  app.add_option("--scenario", o.scenario_path, "scenario file (JSON; docs/figure_eight.md)")
      ->required();
  app.add_option("--plant", o.plant, "override the scenario's plant: ours or mujoco")
      ->check(CLI::IsMember({"ours", "mujoco"}));
  app.add_option("--trials", o.trials, "override the scenario's trials per condition")
      ->check(CLI::Range(1, 10000));
  app.add_option("--preview", o.preview_s,
                 "override the scenario's trajectory.preview_s: hand the controller the goal S "
                 "seconds ahead on the path (errors stay against the true goal)")
      ->check(CLI::Range(0.0, 5.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--speed-ramp", o.speed_ramp_s,
                 "override the scenario's trajectory.speed_ramp_s: the goal's speed rises "
                 "smoothly from rest to the condition's over S seconds (0: it steps)")
      ->check(CLI::Range(0.0, 10.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--threads", o.threads, "worker threads (results do not depend on it)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--policy", o.policy_overrides,
                 "override a policy file: NAME=FILE (NAME an inner loop of the scenario); "
                 "repeatable");
  app.add_flag("--goal-trim", o.goal_trim,
               "override the scenario's controller.goal_trim: on (integral action around the "
               "policy; not the paper's controller)");
  app.add_option("--heading-frame", o.heading_overrides,
                 "override controller.heading_frame_deg: NAME=DEG (the policy of inner loop NAME "
                 "sees every goal at heading DEG; not the paper's frame); repeatable");
  app.add_option("--yaw-range", o.yaw_overrides,
                 "override controller.yaw_range_deg: NAME=DEG (the yaw action of inner loop NAME "
                 "covers [-DEG, DEG] of its heading frame); repeatable");
  app.add_option("--joint-slew", o.slew_overrides,
                 "override controller.joint_slew_rad_s: NAME=RAD_S (the joint reference of inner "
                 "loop NAME follows its policy at most RAD_S rad/s; 0: off); repeatable");
  app.add_flag("--calibrated-arm", o.calibrated_arm,
               "override controller.calibrated_arm: on (the controllers' kinematics know each "
               "trial's randomised arm)");
  app.add_option("--goal-motion", o.goal_motion_gain,
                 "override controller.goal_motion: the policies see the flight from a frame "
                 "moving with the path's goal (relative velocity) and K times the goal's "
                 "acceleration is added to theirs (K in [0, 2]; not the paper's controller)")
      ->check(CLI::Range(0.0, 2.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--goal-motion-preview", o.goal_motion_preview_s,
                 "override controller.goal_motion.acceleration_preview_s: the goal acceleration "
                 "added to the policies' is the path's S seconds ahead (S in [0, 0.5]; needs "
                 "the goal-motion frame)")
      ->check(CLI::Range(0.0, 0.5))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_flag("--apparent-gravity", o.apparent_gravity,
               "override controller.goal_motion.apparent_gravity: on (the policies' view is "
               "turned so that the fed-forward acceleration's apparent gravity looks vertical; "
               "needs the acceleration gain)");
  app.add_option("--outer-loop", o.outer_loop,
                 "override the scenario's outer_loop: policy (each inner loop's RL policy, the "
                 "paper's) or model_based (one hand-written outer loop over every inner loop, "
                 "no policies: a controlled comparison of the inner loops)")
      ->check(CLI::IsMember({"policy", "model_based"}));
  app.add_option("--model-based-wn", o.model_based_wn,
                 "override model_based_wn_rad_s: the model-based outer loop's translational "
                 "natural frequency [rad/s] (needs outer_loop model_based)")
      ->check(CLI::Range(0.5, 10.0))
      ->check(aeromanip_apps::kFiniteNumber);
  app.add_option("--json", o.json, "write the table as JSON to FILE");
  app.add_option("--out", o.out,
                 "write per-trial CSV time series (DIR/trials/), trials.csv and gnuplot plots "
                 "(DIR/plots/, PNG and SVG) into DIR");
  app.add_option("--rows", o.rows,
                 "table rows: conditions (payload x speed, the paper's Table III layout) or "
                 "inner-loops (transposed)")
      ->check(CLI::IsMember({"conditions", "inner-loops"}))
      ->capture_default_str();
  app.add_flag("--no-plots", o.no_plots, "with --out: write the gnuplot script but do not run it");
  CLI11_PARSE(app, argc, argv);
  return run(o);
}
