#pragma once
// Command-line checks shared by the example apps (CLI11). CLI11's numeric range validators let
// NaN through (every comparison with NaN is false), so a number option that must be a number
// also carries kFiniteNumber: `--lr nan` is then refused at parse time with a message.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>
#include <vector>

namespace aeromanip_apps {

/// Accepts a finite floating-point number (also each element of a vector option).
inline const CLI::Validator kFiniteNumber(
    [](std::string& s) -> std::string {
      double v = 0.0;
      if (!CLI::detail::lexical_cast(s, v) || !std::isfinite(v))
        return "expected a finite number, not '" + s + "'";
      return std::string();
    },
    "FINITE");

/// The moving-goal options of the reach task (ReachTaskParams::goal_speed_max_m_s and
/// goal_turn_rate_max_rad_s), the same ranges and checks in every app that has them;
/// `speed_note` is appended to the speed option's help.
inline void add_moving_goal_options(CLI::App& app, double& speed_max, double& turn_rate_max,
                                    const std::string& speed_note = std::string()) {
  CLI::Option* speed =
      app.add_option("--goal-speed-max", speed_max,
                     "goals move horizontally at up to V m/s (0: static goals, the paper's task" +
                         speed_note + ")")
          ->check(CLI::Range(0.0, 5.0))
          ->check(kFiniteNumber);
  app.add_option("--goal-turn-rate-max", turn_rate_max,
                 "moving goals turn at a constant rate from U[-W, W] rad/s per episode (0: "
                 "straight paths; needs --goal-speed-max)")
      ->check(CLI::Range(0.0, 20.0))
      ->check(kFiniteNumber)
      ->needs(speed);
}

/// The goal-trim options (pipeline/goal_trim.hpp), the same in every app that has them.
/// Degrees on the command line, radians in GoalTrimParams.
struct GoalTrimOptions {
  bool enabled = false;                   ///< --goal-trim
  std::vector<double> gains{1.0, 1.0};    ///< k_p, k_R [1/s]
  std::vector<double> active{0.2, 30.0};  ///< distance [m], angle [deg]
  std::vector<double> max{0.15, 20.0};    ///< offset [m], rotation [deg]

  /// Copies the options into a GoalTrimParams<Scalar>.
  template <class Params>
  void apply(Params& p) const {
    using S = decltype(p.position_gain_per_s);
    constexpr double kRad = 3.14159265358979323846 / 180.0;
    p.enabled = enabled;
    p.position_gain_per_s = S(gains[0]);
    p.attitude_gain_per_s = S(gains[1]);
    p.active_distance_m = S(active[0]);
    p.active_angle_rad = S(active[1] * kRad);
    p.max_offset_m = S(max[0]);
    p.max_rotation_rad = S(max[1] * kRad);
  }
};

/// --heading-frame DEG (pipeline/heading_frame.hpp): sets `enabled` and the heading [deg].
inline void add_heading_frame_option(CLI::App& app, bool& enabled, double& heading_deg) {
  app.add_option_function<double>(
         "--heading-frame",
         [&enabled, &heading_deg](const double& d) {
           enabled = true;
           heading_deg = d;
         },
         "the policy sees the world turned about the vertical so that every goal has the "
         "heading DEG degrees (not the paper's frame)")
      ->check(CLI::Range(-180.0, 180.0))
      ->check(kFiniteNumber);
}

/// --goal-trim and its settings (each needs --goal-trim).
inline void add_goal_trim_options(CLI::App& app, GoalTrimOptions& t) {
  CLI::Option* on = app.add_flag("--goal-trim", t.enabled,
                                 "integral action around the policy: hand it the goal shifted by "
                                 "its integrated error (not the paper's controller)");
  app.add_option("--goal-trim-gains", t.gains, "goal trim: position and attitude gains KP,KR [1/s]")
      ->expected(2)
      ->delimiter(',')
      ->check(CLI::Range(0.0, 50.0))
      ->check(kFiniteNumber)
      ->capture_default_str()
      ->needs(on);
  app.add_option("--goal-trim-active", t.active,
                 "goal trim: integrate only within D m and DEG degrees of the goal: D,DEG")
      ->expected(2)
      ->delimiter(',')
      ->check(CLI::Range(0.0, 179.0))
      ->check(kFiniteNumber)
      ->capture_default_str()
      ->needs(on);
  app.add_option("--goal-trim-max", t.max,
                 "goal trim: bounds of the shift, M m and DEG degrees: M,DEG")
      ->expected(2)
      ->delimiter(',')
      ->check(CLI::Range(0.0, 179.0))
      ->check(kFiniteNumber)
      ->capture_default_str()
      ->needs(on);
}

}  // namespace aeromanip_apps
