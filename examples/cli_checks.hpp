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

/// Fills a GoalTrimParams<Scalar> from settings in command-line / scenario units: gains k_p, k_R
/// [1/s], active region [m, deg], bounds [m, deg] (each an indexable pair).
template <class TrimParams, class Pair>
void set_goal_trim(TrimParams& p, bool enabled, const Pair& gains, const Pair& active,
                   const Pair& max) {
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

/// The controller settings beyond the paper's (docs/pipeline.md): goal trim
/// (pipeline/goal_trim.hpp), heading frame (pipeline/heading_frame.hpp), yaw range, joint slew,
/// goal motion (pipeline/goal_motion.hpp) and calibrated arm, the same options in every app that
/// has them. Degrees on the command line, radians in the parameters.
struct ControllerOptions {
  bool goal_trim = false;                      ///< --goal-trim
  std::vector<double> trim_gains{1.0, 1.0};    ///< k_p, k_R [1/s]
  std::vector<double> trim_active{0.2, 30.0};  ///< distance [m], angle [deg]
  std::vector<double> trim_max{0.15, 20.0};    ///< offset [m], rotation [deg]
  bool heading_frame = false;                  ///< --heading-frame given
  double heading_deg = 0;                      ///< its goal heading [deg]
  bool calibrated_arm = false;                 ///< --calibrated-arm
  double yaw_range_deg = 180;                  ///< --yaw-range: half-width of the yaw action
  double joint_slew = 0;                       ///< --joint-slew [rad/s] (0: off)
  double goal_motion = -1;                     ///< --goal-motion K (< 0: off)
  bool apparent_gravity = false;               ///< --apparent-gravity (needs --goal-motion)

  /// Copies the options into a learning::ReachTaskParams<Scalar> (goal_trim, heading_frame,
  /// controller_knows_arm, yaw_action_range_rad, joint_slew_rate_rad_s, goal_motion).
  template <class TaskParams>
  void apply(TaskParams& tp) const {
    using S = decltype(tp.goal_trim.position_gain_per_s);
    constexpr double kRad = 3.14159265358979323846 / 180.0;
    set_goal_trim(tp.goal_trim, goal_trim, trim_gains, trim_active, trim_max);
    tp.heading_frame.enabled = heading_frame;
    tp.heading_frame.goal_heading_rad = S(heading_deg * kRad);
    tp.controller_knows_arm = calibrated_arm;
    if (yaw_range_deg < 180) tp.yaw_action_range_rad = S(yaw_range_deg * kRad);  // else: pi
    tp.joint_slew_rate_rad_s = S(joint_slew);
    tp.goal_motion.relative_velocity = goal_motion >= 0;
    tp.goal_motion.acceleration_gain = S(goal_motion >= 0 ? goal_motion : 0.0);
    tp.goal_motion.apparent_gravity = apparent_gravity;
  }
  /// The settings for a JSON report: name, value pairs (nullptr for a heading that is off).
  template <class Json>
  void report(Json& j) const {
    j["goal_trim"] = goal_trim;
    j["goal_trim_gains"] = trim_gains;
    j["heading_frame_deg"] = heading_frame ? Json(heading_deg) : Json(nullptr);
    j["calibrated_arm"] = calibrated_arm;
    j["yaw_range_deg"] = yaw_range_deg;
    j["joint_slew_rad_s"] = joint_slew;
    j["goal_motion_gain"] = goal_motion >= 0 ? Json(goal_motion) : Json(nullptr);
    j["apparent_gravity"] = apparent_gravity;
  }
};

/// --goal-trim [--goal-trim-gains, --goal-trim-active, --goal-trim-max], --heading-frame DEG
/// [--yaw-range DEG], --joint-slew RAD_S, --goal-motion K [--apparent-gravity] and
/// --calibrated-arm; `each` names
/// what the settings apply to in the help ("episode", "flight").
inline void add_controller_options(CLI::App& app, ControllerOptions& c,
                                   const std::string& each = "episode") {
  CLI::Option* on = app.add_flag("--goal-trim", c.goal_trim,
                                 "integral action around the policy: hand it the goal shifted by "
                                 "its integrated error (not the paper's controller)");
  const auto pair = [&app, on](const char* name, std::vector<double>& v, double hi,
                               const std::string& help) {
    app.add_option(name, v, help)
        ->expected(2)
        ->delimiter(',')
        ->check(CLI::Range(0.0, hi))
        ->check(kFiniteNumber)
        ->capture_default_str()
        ->needs(on);
  };
  pair("--goal-trim-gains", c.trim_gains, 50.0,
       "goal trim: position and attitude gains KP,KR [1/s]");
  pair("--goal-trim-active", c.trim_active, 179.0,
       "goal trim: integrate only within D m and DEG degrees of the goal: D,DEG");
  pair("--goal-trim-max", c.trim_max, 179.0,
       "goal trim: bounds of the shift, M m and DEG degrees: M,DEG");
  CLI::Option* heading =
      app.add_option_function<double>(
             "--heading-frame",
             [&c](const double& d) {
               c.heading_frame = true;
               c.heading_deg = d;
             },
             "the policy sees the world turned about the vertical so that every goal has the "
             "heading DEG degrees (not the paper's frame)")
          ->check(CLI::Range(-180.0, 180.0))
          ->check(kFiniteNumber);
  app.add_option("--yaw-range", c.yaw_range_deg,
                 "the policy's yaw action covers [-DEG, DEG] of the heading frame instead of the "
                 "full turn (whose two ends are the same heading); needs --heading-frame")
      ->check(CLI::Range(1.0, 180.0))
      ->check(kFiniteNumber)
      ->needs(heading);
  app.add_option("--joint-slew", c.joint_slew,
                 "the joint reference follows the policy's joint angles at most RAD_S rad/s, "
                 "like a servo's profile velocity (default 0: off, the paper's controller)")
      ->check(CLI::Range(0.0, 100.0))
      ->check(kFiniteNumber);
  CLI::Option* motion =
      app.add_option("--goal-motion", c.goal_motion,
                     "the policy sees the flight from a frame moving with the goal (its base "
                     "velocity relative to a moving goal's) and K times the goal's acceleration "
                     "is added to its own (K in [0, 2]; default: off, the paper's controller)")
          ->check(CLI::Range(0.0, 2.0))
          ->check(kFiniteNumber);
  app.add_flag("--apparent-gravity", c.apparent_gravity,
               "with --goal-motion: the policy's view is also turned so that the frame's "
               "apparent gravity (K times the goal's acceleration, and gravity) looks vertical, "
               "its acceleration and yaw turned back")
      ->needs(motion);
  app.add_flag("--calibrated-arm", c.calibrated_arm,
               "the controllers' kinematics know each " + each +
                   "'s randomised link lengths (default: the nominal arm, so up to 6 cm of the "
                   "gripper's error is invisible to them)");
}

}  // namespace aeromanip_apps
