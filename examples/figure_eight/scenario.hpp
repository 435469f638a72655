#pragma once
// The figure-eight experiment's scenario: what is flown (the path, the goal orientation along it,
// the payload's pick-up and drop-off), under which disturbances, with which inner loops and
// policies, over which payload x speed conditions, and how success is judged. One JSON file
// (docs/figure_eight.md lists every field); parse_scenario() checks all of it before anything
// runs and names the file, the field (its JSON path, e.g. "conditions[1].speed_m_s") and what was
// expected when something is wrong. Unknown fields are errors too (a misspelt key never falls
// back to a default silently).
//
// App side (nlohmann-json; init time): allocates and uses exceptions internally, but every
// function here returns its errors as values and lets nothing escape.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace figure_eight {

/// The two lemniscates (docs/figure_eight.md, "Path").
enum class Shape { kGerono, kBernoulli };
/// The plane the path lies in: horizontal (x-y at the centre's height) or vertical (x-z).
enum class Plane { kHorizontal, kVertical };
/// How the goal orientation follows the path.
enum class OrientationMode { kFixed, kTangent };

/// Where and how big the figure eight is.
struct TrajectorySpec {
  Shape shape = Shape::kGerono;
  Eigen::Vector3d centre_m = Eigen::Vector3d(0, 0, 1.5);  ///< crossing point, {W}
  double half_width_m = 1.0;   ///< extent along the long axis, either side of the centre
  double half_height_m = 0.5;  ///< extent across it (the lobes' half height)
  Plane plane = Plane::kHorizontal;
  double heading_deg = 0;  ///< rotation of the long axis about world z
  int laps = 1;
  /// The controller is handed the goal preview_s ahead on the path (the pose at arc length
  /// s(t + preview_s), a lead taken from the planned path); errors, grasp and success are
  /// measured against the true goal at s(t). 0: the goal itself, the paper's experiment. [s]
  double preview_s = 0;
  /// The goal's speed rises smoothly from rest to the condition's speed over this long after the
  /// hover (SpeedProfile in path.hpp); 0: it moves at that speed from the first tick, the speed
  /// stepping from 0 (the shipped paper scenarios). [s]
  double speed_ramp_s = 0;
};

/// The goal orientation along the path.
struct OrientationSpec {
  OrientationMode mode = OrientationMode::kFixed;
  double roll_deg = 0, pitch_deg = 0;
  double yaw_deg = 0;  ///< fixed: the yaw; tangent: an offset added to the tangent's heading
};

/// Pick-up and drop-off (fractions of the path's whole length, all laps).
struct PayloadSpec {
  double pick_up_fraction = 0.25;
  double drop_off_fraction = 0.75;
  double tolerance_m = 0.15;  ///< grasp radius around the pick-up point
  double window_s = 1.0;      ///< the grasp may happen this long before/after the goal passes
};

/// A constant wind force switched on for a while (start from the beginning of the moving part).
struct GustSpec {
  bool enabled = false;
  Eigen::Vector3d force_W_N = Eigen::Vector3d::Zero();
  double start_s = 0;
  double duration_s = 0;
};

struct DisturbanceSpec {
  GustSpec gust;
  double latency_ms = 0;  ///< extra delay of the whole measurement, on top of the sensor model
};

/// What the controllers are given beyond the paper's (docs/figure_eight.md, "controller"): all
/// off by default, the paper's controller.
struct ControllerSpec {
  bool goal_trim = false;                          ///< pipeline/goal_trim.hpp
  std::array<double, 2> trim_gains{{1.0, 1.0}};    ///< k_p, k_R [1/s]
  std::array<double, 2> trim_active{{0.2, 30.0}};  ///< [m], [deg]
  std::array<double, 2> trim_max{{0.15, 20.0}};    ///< [m], [deg]
  /// The heading frame's goal heading per inner loop (pipeline/heading_frame.hpp), in
  /// inner_loops order [deg]; NaN: off (the world frame). tde-literal takes tde's unless it
  /// names its own.
  std::vector<double> heading_frame_deg;
  /// Half-width of each inner loop's yaw action [deg], inner_loops order: 180 (the full turn,
  /// the paper's) unless named; below 180 the loop needs its heading frame. tde-literal takes
  /// tde's unless it names its own.
  std::vector<double> yaw_range_deg;
  /// Joint reference slew rate of each inner loop's controller [rad/s], inner_loops order
  /// (FlightControllerParams::joint_slew_rate_rad_s): 0 (off, the paper's) unless named.
  /// tde-literal takes tde's unless it names its own.
  std::vector<double> joint_slew_rad_s;
  bool calibrated_arm = false;  ///< the kinematics know each trial's randomised arm
  /// The goal-motion frame (pipeline/goal_motion.hpp), the same for every inner loop: the
  /// policies see the base velocity relative to the path's goal velocity...
  bool goal_relative_velocity = false;
  /// ... and goal_acceleration_gain x the path's goal acceleration is added to their
  /// acceleration (0: none)...
  double goal_acceleration_gain = 0.0;
  /// ... taken goal_acceleration_preview_s ahead on the path [s] (0: the goal's own), so that
  /// the feed-forward arrives through the attitude loop's lag when the goal needs it.
  double goal_acceleration_preview_s = 0.0;
  /// The policies' view also turned so that the fed-forward acceleration's apparent gravity
  /// looks vertical (GoalMotionParams::apparent_gravity; needs goal_acceleration_gain > 0).
  bool goal_apparent_gravity = false;
};

/// One payload x speed cell of the table.
struct Condition {
  double payload_kg = 0.2;
  double speed_m_s = 0.5;
};

/// The inner loops the app knows (tde-literal: the estimator as the paper writes it).
inline const std::array<const char*, 4>& inner_loop_names() {
  static const std::array<const char*, 4> names{{"pid", "indi", "tde", "tde-literal"}};
  return names;
}

struct Scenario {
  std::string name;
  std::string source;          ///< the file it was read from (for messages)
  std::string plant = "ours";  ///< "ours" or "mujoco"
  std::uint64_t seed = 1;
  int trials = 20;
  double settle_s = 3.0;  ///< hover at the path start before the goal moves
  TrajectorySpec trajectory;
  OrientationSpec orientation;
  PayloadSpec payload;
  DisturbanceSpec disturbances;
  double max_error_m = 0.5;  ///< success: end-effector error bound over the whole moving part
  std::vector<std::string> inner_loops;
  /// What commands every inner loop: "policy" (each inner loop's RL policy, the paper's
  /// experiment) or "model_based" (the one hand-written outer loop of
  /// pipeline/model_based_outer_loop.hpp over every inner loop: a controlled comparison of the
  /// inner loops, not the paper's; no policies are named then).
  std::string outer_loop = "policy";
  /// The model-based outer loop's translational natural frequency [rad/s] (its
  /// Params::wn_rad_s, damping 1; only with outer_loop "model_based").
  double model_based_wn_rad_s = 2.0;
  /// Policy file per inner loop, in inner_loops order, resolved against the scenario file's
  /// folder when relative ("" with outer_loop "model_based"). tde-literal flies the tde policy
  /// unless it names its own.
  std::vector<std::string> policy_paths;
  /// The field each policy path came from ("policies.tde", ...), for messages.
  std::vector<std::string> policy_fields;
  ControllerSpec controller;
  std::vector<Condition> conditions;
};

/// Why a scenario was refused: the file, the field (JSON path; "" for the document) and what
/// was expected there.
struct ScenarioError {
  std::string file;
  std::string field;
  std::string expected;
  /// "FILE: FIELD: expected ..." on one line.
  std::string message() const;
};

struct ScenarioResult {
  bool ok = false;
  Scenario scenario;
  ScenarioError error;  ///< filled when !ok
};

/// Parse and check a scenario from JSON text; `source` names it in messages and relative
/// policy paths are resolved against its folder. Never throws.
ScenarioResult parse_scenario(const std::string& text, const std::string& source) noexcept;

/// Read a file and parse_scenario() it (an unreadable file is an error naming it).
ScenarioResult load_scenario(const std::string& path) noexcept;

}  // namespace figure_eight
