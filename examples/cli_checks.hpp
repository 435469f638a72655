#pragma once
// Command-line checks shared by the example apps (CLI11). CLI11's numeric range validators let
// NaN through (every comparison with NaN is false), so a number option that must be a number
// also carries kFiniteNumber: `--lr nan` is then refused at parse time with a message.
#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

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

}  // namespace aeromanip_apps
