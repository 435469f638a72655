// The figure-eight scenario parser and path (examples/figure_eight/scenario.hpp, path.hpp):
// the shipped scenarios parse to the values written in them; broken files are refused with the
// offending field named; the lemniscates move at the nominal speed when sampled at s = v t and
// close after each lap.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp.hpp"
#include "path.hpp"
#include "policy_file.hpp"
#include "scenario.hpp"

using namespace figure_eight;

namespace {

const std::string kDir = FIGURE_EIGHT_SCENARIOS;

/// A valid minimal scenario built from its required sections; `extra` is appended to the root
/// object's members.
std::string minimal(const std::string& trajectory = R"({"shape": "gerono", "centre_m": [0, 0, 1.5],
    "half_width_m": 1.0, "half_height_m": 0.5})",
                    const std::string& payload = R"({"pick_up_fraction": 0.25,
    "drop_off_fraction": 0.75})",
                    const std::string& conditions = R"([{"payload_kg": 0.2, "speed_m_s": 0.5}])",
                    const std::string& extra = "") {
  return R"({"trajectory": )" + trajectory + R"(, "payload": )" + payload +
         R"(, "inner_loops": ["tde", "pid"], "policies": {"tde": "a.amlp", "pid": "/abs/b.amlp"},
    "conditions": )" +
         conditions + extra + "}";
}

ScenarioError rejected(const std::string& text) {
  const ScenarioResult r = parse_scenario(text, "dir/broken.json");
  INFO(text);
  REQUIRE_FALSE(r.ok);
  CHECK(r.error.file == "dir/broken.json");
  CHECK_FALSE(r.error.expected.empty());
  return r.error;
}

}  // namespace

TEST_CASE("The paper scenario parses to the paper's four conditions", "[apps][figure_eight]") {
  const ScenarioResult r = load_scenario(kDir + "/paper.json");
  INFO(r.error.message());
  REQUIRE(r.ok);
  const Scenario& s = r.scenario;
  CHECK(s.plant == "ours");
  CHECK(s.trials == 20);
  REQUIRE(s.conditions.size() == 4);
  const double payload[4] = {0.2, 0.2, 0.4, 0.4}, speed[4] = {0.5, 1.0, 0.5, 1.0};
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(s.conditions[i].payload_kg == payload[i]);
    CHECK(s.conditions[i].speed_m_s == speed[i]);
  }
  REQUIRE(s.inner_loops.size() == 4);
  CHECK(s.inner_loops[3] == "tde-literal");
  REQUIRE(s.policy_paths.size() == 4);
  // tde-literal names no policy of its own: it flies the tde policy.
  CHECK(s.policy_paths[3] == s.policy_paths[2]);
  CHECK(s.policy_fields[3] == "policies.tde");
  CHECK(s.policy_fields[0] == "policies.pid");
  // Relative policy paths are resolved against the scenario's folder.
  CHECK(s.policy_paths[2].find("scenarios/../") == std::string::npos);
  CHECK(s.policy_paths[2].find("examples/policies/reach_tde_turning.amlp") != std::string::npos);
  CHECK(s.policy_paths[0].find("examples/policies/reach_pid_turning.amlp") != std::string::npos);
  CHECK(s.trajectory.shape == Shape::kGerono);
  CHECK(s.trajectory.half_width_m == 1.0);
  CHECK(s.payload.pick_up_fraction == 0.25);
  CHECK_FALSE(s.disturbances.gust.enabled);

  const ScenarioResult q = load_scenario(kDir + "/quick.json");
  INFO(q.error.message());
  REQUIRE(q.ok);
  CHECK(q.scenario.disturbances.gust.enabled);
  CHECK(q.scenario.disturbances.gust.force_W_N.x() == 3.0);
  CHECK_FALSE(s.controller.goal_trim);  // the paper's controller

  // The heading-frame variant: the same conditions, its policies and their controller.
  const ScenarioResult h = load_scenario(kDir + "/paper_heading.json");
  INFO(h.error.message());
  REQUIRE(h.ok);
  REQUIRE(h.scenario.conditions.size() == 4);
  CHECK(h.scenario.seed == s.seed);
  CHECK(h.scenario.policy_paths[2].find("examples/policies/reach_tde_heading.amlp") !=
        std::string::npos);
  const ControllerSpec& c = h.scenario.controller;
  CHECK(c.goal_trim);
  CHECK(c.trim_gains[0] == 0.5);
  CHECK(c.calibrated_arm);
  REQUIRE(c.heading_frame_deg.size() == 4);
  CHECK(c.heading_frame_deg[0] == -180.0);  // pid
  CHECK(c.heading_frame_deg[1] == -150.0);  // indi
  CHECK(c.heading_frame_deg[2] == 150.0);   // tde
  CHECK(c.heading_frame_deg[3] == 150.0);   // tde-literal follows tde
  CHECK_FALSE(c.goal_relative_velocity);

  // The goal-motion variant: paper_heading.json with the goal-motion frame, gain 1.
  const ScenarioResult g = load_scenario(kDir + "/paper_goal_motion.json");
  INFO(g.error.message());
  REQUIRE(g.ok);
  REQUIRE(g.scenario.conditions.size() == 4);
  CHECK(g.scenario.seed == s.seed);
  CHECK(g.scenario.policy_paths == h.scenario.policy_paths);
  CHECK(g.scenario.controller.heading_frame_deg == c.heading_frame_deg);
  CHECK(g.scenario.controller.calibrated_arm);
  CHECK(g.scenario.controller.goal_relative_velocity);
  CHECK(g.scenario.controller.goal_acceleration_gain == 1.0);

  // The from-scratch variants: paper_goal_motion.json's conditions, trials, seed and frame with
  // the _lambda1 policies (trim gain 0.5) and the _window128 policies (no trim), heading 150.
  const auto from_scratch = [&](const std::string& file, const std::string& set) {
    const ScenarioResult l = load_scenario(kDir + "/" + file);
    INFO(file << ": " << l.error.message());
    REQUIRE(l.ok);
    REQUIRE(l.scenario.conditions.size() == 4);
    CHECK(l.scenario.seed == s.seed);
    CHECK(l.scenario.trials == g.scenario.trials);
    REQUIRE(l.scenario.policy_paths.size() >= 3);
    const char* loops[3] = {"pid", "indi", "tde"};
    for (int i = 0; i < 3; ++i) {
      const std::string want =
          std::string("examples/policies/reach_") + loops[i] + "_" + set + ".amlp";
      CHECK(l.scenario.policy_paths[std::size_t(i)].find(want) != std::string::npos);
    }
    const ControllerSpec& lc = l.scenario.controller;
    CHECK(lc.calibrated_arm);
    CHECK(lc.heading_frame_deg == std::vector<double>{150.0, 150.0, 150.0, 150.0});
    CHECK(lc.goal_relative_velocity);
    CHECK(lc.goal_acceleration_gain == 1.0);
    return lc;
  };
  const ControllerSpec lc = from_scratch("paper_lambda1.json", "lambda1");
  CHECK(lc.goal_trim);
  CHECK(lc.trim_gains[0] == 0.5);
  // the trims were chosen on the tuning seed (docs/figure_eight.md)
  CHECK_FALSE(from_scratch("paper_window128.json", "window128").goal_trim);
  CHECK(from_scratch("paper_window128.json", "window128").goal_acceleration_preview_s == 0.0);
  // ... and so was the acceleration preview of the same set's variant
  const ControllerSpec pc = from_scratch("paper_window128_preview.json", "window128");
  CHECK_FALSE(pc.goal_trim);
  CHECK(pc.goal_acceleration_preview_s == 0.2);
  CHECK_FALSE(pc.goal_apparent_gravity);
  // ... and the apparent-gravity variant (the preview chosen again with it on)
  const ControllerSpec gc = from_scratch("paper_window128_gravity.json", "window128");
  CHECK_FALSE(gc.goal_trim);
  CHECK(gc.goal_acceleration_preview_s == 0.2);
  // ... and their variants with the speed ramp (1 s); the trim chosen again for each
  const ControllerSpec pr = from_scratch("paper_window128_preview_ramp.json", "window128");
  CHECK_FALSE(pr.goal_trim);
  CHECK(pr.goal_acceleration_preview_s == 0.2);
  CHECK_FALSE(pr.goal_apparent_gravity);
  const ControllerSpec gr = from_scratch("paper_window128_gravity_ramp.json", "window128");
  CHECK(gr.goal_trim);
  CHECK(gr.trim_gains[0] == 1.0);
  CHECK(gr.trim_gains[1] == 1.0);
  CHECK(gr.goal_acceleration_preview_s == 0.2);
  CHECK(gr.goal_apparent_gravity);
  for (const char* file :
       {"paper_window128_preview_ramp.json", "paper_window128_gravity_ramp.json"}) {
    const ScenarioResult ramped = load_scenario(kDir + "/" + file);
    REQUIRE(ramped.ok);
    CHECK(ramped.scenario.trajectory.speed_ramp_s == 1.0);
  }
  CHECK(load_scenario(kDir + "/paper_window128_gravity.json").scenario.trajectory.speed_ramp_s ==
        0.0);
  CHECK(gc.goal_apparent_gravity);
}

TEST_CASE("The path's goal motion: tangent velocity, curvature acceleration ahead by the preview",
          "[apps][figure_eight]") {
  TrajectorySpec t;
  t.half_width_m = 1.0;
  t.half_height_m = 0.5;
  const Lemniscate path(t);
  const double v = 1.0, L = path.total_length_m();
  const SpeedProfile at_v{v, 0.0}, at_half{0.5, 0.0};  // no ramp: s = v tau
  for (const double s : {0.4, 1.7, 3.1, 5.5}) {
    INFO("s " << s);
    const PathGoalMotion m0 = path_goal_motion(path, at_v, s / v, 0.0);
    CHECK((m0.velocity - v * path.tangent(s)).norm() == 0.0);
    CHECK((m0.acceleration - v * v * path.curvature_vector(s)).norm() == 0.0);
    // the velocity stays the goal's own; the acceleration is the path's 0.2 s (0.2 m) ahead
    const PathGoalMotion m = path_goal_motion(path, at_v, s / v, 0.2);
    CHECK((m.velocity - m0.velocity).norm() == 0.0);
    CHECK((m.acceleration - path_goal_motion(path, at_v, (s + 0.2) / v, 0.0).acceleration).norm() ==
          0.0);
    CHECK((m.acceleration - m0.acceleration).norm() > 0.01);  // the curvature changes that fast
    // at half the speed the same time ahead is half the arc length, and a quarter of v^2
    const PathGoalMotion h = path_goal_motion(path, at_half, s / 0.5, 0.2);
    CHECK((h.acceleration - 0.25 * path.curvature_vector(s + 0.1)).norm() < 1e-15);
  }
  // At rest before the start and after the end; ahead of the start the acceleration comes
  // first, the velocity only once the goal moves.
  for (const double s : {-1.0, 0.0, L, L + 0.5}) {
    const PathGoalMotion m = path_goal_motion(path, at_v, s / v, 0.0);
    CHECK(m.velocity.norm() == 0.0);
    CHECK(m.acceleration.norm() == 0.0);
  }
  const PathGoalMotion early = path_goal_motion(path, at_v, -0.1, 0.2);
  CHECK(early.velocity.norm() == 0.0);
  CHECK((early.acceleration - path.curvature_vector(0.1)).norm() == 0.0);
  CHECK(path_goal_motion(path, at_v, L - 0.1, 0.2).acceleration.norm() == 0.0);
  CHECK(path_goal_motion(path, at_v, L - 0.1, 0.2).velocity.norm() > 0.99);
}

TEST_CASE("The speed ramp: a smooth start to the nominal speed, and the goal motion along it",
          "[apps][figure_eight]") {
  const double v = 1.0, T = 1.0;
  const SpeedProfile ramp{v, T}, step{v, 0.0};
  // Closed-form values: s(T) = v T / 2, the speed v from T on, the acceleration's peak
  // 1.5 v / T at T / 2 and zero at both ends; at rest before the start.
  CHECK(ramp.arc_length(T) == Approx(0.5 * v * T).margin(1e-15));
  CHECK(ramp.arc_length(3.0) == 0.5 * v * T + v * 2.0);
  CHECK(ramp.speed(T) == v);
  CHECK(ramp.speed(0.5 * T) == Approx(0.5 * v).margin(1e-15));
  CHECK(ramp.acceleration(0.5 * T) == Approx(1.5 * v / T).margin(1e-15));
  CHECK(ramp.acceleration(1e-9) < 1e-8);
  CHECK(ramp.acceleration(T - 1e-9) < 1e-8);
  for (const double tau : {-0.5, 0.0}) {
    CHECK(ramp.speed(tau) == 0.0);
    CHECK(ramp.acceleration(tau) == 0.0);
  }
  // speed() and acceleration() are the derivatives of arc_length() and speed() (central
  // differences, h = 1e-5 s: truncation h^2 |d3s/dt3| / 6 < 1e-9 with |d3s/dt3| <= 6 v / T^2,
  // round-off about 1e-11), also across the ramp's end, where the speed is C^1 (before the
  // start arc_length() is the path's extension v tau, which callers treat as the start).
  const double h = 1e-5;
  for (double tau = 0.03125; tau <= 1.3; tau += 0.0625) {
    INFO("tau " << tau);
    CHECK((ramp.arc_length(tau + h) - ramp.arc_length(tau - h)) / (2 * h) ==
          Approx(ramp.speed(tau)).margin(1e-8));
    if (std::abs(tau) > h && std::abs(tau - T) > h)  // the third derivative jumps there
      CHECK((ramp.speed(tau + h) - ramp.speed(tau - h)) / (2 * h) ==
            Approx(ramp.acceleration(tau)).margin(1e-8));
  }
  // The passing times invert arc_length(), inside the ramp and after it; without a ramp they
  // are the fraction of the duration, exactly as the experiment has always timed them.
  const double L = 6.0;
  CHECK(ramp.duration(L) == L / v + 0.5 * T);
  CHECK(step.duration(L) == L / v);
  for (const double f : {0.0, 0.01, 0.05, 0.0833, 0.25, 0.75, 1.0}) {
    INFO("fraction " << f);
    CHECK(ramp.arc_length(ramp.passing_time(f, L)) == Approx(f * L).margin(1e-11));
    CHECK(step.passing_time(f, L) == f * (L / v));
  }
  CHECK(ramp.passing_time(0.25, L) == 0.25 * L / v + 0.5 * T);  // after the ramp: s / v + T / 2

  // The goal motion along the ramp: the velocity is the derivative of the goal's position and
  // the acceleration that of its velocity (central differences, h = 1e-4 s; the path's
  // arc-length inverse is good to about 1e-8 m, which the differences amplify to about 1e-4),
  // the tangential part being acceleration() during the ramp.
  TrajectorySpec t;
  t.half_width_m = 1.0;
  t.half_height_m = 0.5;
  const Lemniscate path(t);
  const double dh = 1e-4;
  for (const double tau : {0.1, 0.35, 0.6, 0.9, 1.5, 3.0}) {
    INFO("tau " << tau);
    const PathGoalMotion m = path_goal_motion(path, ramp, tau, 0.0);
    const Eigen::Vector3d dp =
        (path.position(ramp.arc_length(tau + dh)) - path.position(ramp.arc_length(tau - dh))) /
        (2 * dh);
    CHECK((m.velocity - dp).norm() < 1e-3);
    const Eigen::Vector3d dv = (path_goal_motion(path, ramp, tau + dh, 0.0).velocity -
                                path_goal_motion(path, ramp, tau - dh, 0.0).velocity) /
                               (2 * dh);
    CHECK((m.acceleration - dv).norm() < 1e-3);
    const double s = ramp.arc_length(tau);
    CHECK(m.acceleration.dot(path.tangent(s)) == Approx(ramp.acceleration(tau)).margin(1e-9));
    // the preview: the same acceleration, taken that far ahead in time
    const PathGoalMotion p = path_goal_motion(path, ramp, tau, 0.2);
    CHECK((p.velocity - m.velocity).norm() == 0.0);
    CHECK((p.acceleration - path_goal_motion(path, ramp, tau + 0.2, 0.0).acceleration).norm() ==
          0.0);
  }
  // the ramp starts at rest: no velocity step, and before the start only a preview sees motion
  CHECK(path_goal_motion(path, ramp, 1e-3, 0.0).velocity.norm() < 1e-5);
  CHECK(path_goal_motion(path, ramp, -0.1, 0.0).acceleration.norm() == 0.0);
  CHECK(path_goal_motion(path, ramp, -0.1, 0.2).acceleration.norm() > 0.0);
}

TEST_CASE("Every shipped scenario names policies that load as the app loads them",
          "[apps][figure_eight]") {
  for (const char* name :
       {"quick.json", "paper.json", "paper_heading.json", "paper_goal_motion.json",
        "paper_lambda1.json", "paper_window128.json", "paper_window128_preview.json",
        "paper_window128_gravity.json", "paper_window128_preview_ramp.json",
        "paper_window128_gravity_ramp.json", "model_based.json"}) {
    const ScenarioResult r = load_scenario(kDir + "/" + name);
    INFO(name << ": " << r.error.message());
    REQUIRE(r.ok);
    if (r.scenario.outer_loop == "model_based") {  // no policies: one empty entry per loop
      CHECK(r.scenario.policy_paths.size() == r.scenario.inner_loops.size());
      for (const std::string& path : r.scenario.policy_paths) CHECK(path.empty());
      continue;
    }
    for (const std::string& path : r.scenario.policy_paths) {
      INFO(path);
      aeromanip::CompactActorf actor;
      const aeromanip::MlpLoadResult lr = load_actor_file(path, actor);
      INFO(lr.message);
      CHECK(lr.ok());  // read, shaped 33-128-128-10, goldens reproduced by the evaluator
    }
  }
}

TEST_CASE("The outer loop: each inner loop's policy, or the model-based one without policies",
          "[apps][figure_eight]") {
  const ScenarioResult def = parse_scenario(minimal(), "x/s.json");
  REQUIRE(def.ok);
  CHECK(def.scenario.outer_loop == "policy");  // the paper's experiment
  const std::string mb = R"({"trajectory": {"shape": "gerono", "centre_m": [0, 0, 1.5],
      "half_width_m": 1.0, "half_height_m": 0.5}, "payload": {"pick_up_fraction": 0.25,
      "drop_off_fraction": 0.75}, "inner_loops": ["pid", "indi", "tde", "tde-literal"],
      "outer_loop": "model_based", "conditions": [{"payload_kg": 0.2, "speed_m_s": 0.5}]})";
  const ScenarioResult r = parse_scenario(mb, "x/s.json");
  INFO(r.error.message());
  REQUIRE(r.ok);
  CHECK(r.scenario.outer_loop == "model_based");
  REQUIRE(r.scenario.policy_paths.size() == 4);  // one (empty) entry per inner loop
  for (const std::string& p : r.scenario.policy_paths) CHECK(p.empty());
  CHECK(r.scenario.model_based_wn_rad_s == 2.0);  // ModelBasedOuterLoop's default
  const std::string stiff = mb.substr(0, mb.size() - 1) + R"(, "model_based_wn_rad_s": 3.5})";
  const ScenarioResult rs = parse_scenario(stiff, "x/s.json");
  REQUIRE(rs.ok);
  CHECK(rs.scenario.model_based_wn_rad_s == 3.5);
  for (const char* bad : {"0.1", "20", "\"3\""})
    CHECK(
        rejected(mb.substr(0, mb.size() - 1) + ", \"model_based_wn_rad_s\": " + bad + "}").field ==
        "model_based_wn_rad_s");
  // The gain of an outer loop that does not fly is refused rather than ignored.
  CHECK(rejected(minimal().substr(0, minimal().size() - 1) + R"(, "model_based_wn_rad_s": 3})")
            .field == "model_based_wn_rad_s");
  // Policies named with the model-based outer loop would not be flown: refused.
  const std::string with_policies =
      mb.substr(0, mb.size() - 1) + R"(, "policies": {"tde": "a.amlp"}})";
  CHECK(rejected(with_policies).field == "policies");
  // Policies are required with the RL outer loop, and the name must be known.
  std::string no_policies = mb;
  no_policies.replace(no_policies.find("model_based"), 11, "policy");
  CHECK(rejected(no_policies).field == "policies");
  std::string unknown = mb;
  unknown.replace(unknown.find("model_based"), 11, "mpc");
  const ScenarioError e = rejected(unknown);
  CHECK(e.field == "outer_loop");
  CHECK(e.expected.find("\"model_based\"") != std::string::npos);
}

TEST_CASE("Optional fields take their documented defaults", "[apps][figure_eight]") {
  const ScenarioResult r = parse_scenario(minimal(), "x/s.json");
  INFO(r.error.message());
  REQUIRE(r.ok);
  const Scenario& s = r.scenario;
  CHECK(s.plant == "ours");
  CHECK(s.trials == 20);
  CHECK(s.settle_s == 3.0);
  CHECK(s.trajectory.plane == Plane::kHorizontal);
  CHECK(s.trajectory.laps == 1);
  CHECK(s.trajectory.preview_s == 0.0);     // the paper's experiment: the goal itself
  CHECK(s.trajectory.speed_ramp_s == 0.0);  // the speed steps to the condition's
  CHECK(s.orientation.mode == OrientationMode::kFixed);
  CHECK(s.payload.tolerance_m == 0.15);
  CHECK(s.max_error_m == 0.5);
  CHECK(s.policy_paths[0] == "x/a.amlp");
  CHECK(s.policy_paths[1] == "/abs/b.amlp");
  // No controller section: the paper's controller (no trim, world frame, nominal arm).
  CHECK_FALSE(s.controller.goal_trim);
  CHECK_FALSE(s.controller.calibrated_arm);
  REQUIRE(s.controller.heading_frame_deg.size() == 2);
  CHECK(std::isnan(s.controller.heading_frame_deg[0]));
  CHECK(std::isnan(s.controller.heading_frame_deg[1]));
  REQUIRE(s.controller.yaw_range_deg.size() == 2);
  CHECK(s.controller.yaw_range_deg[0] == 180.0);  // the paper's full turn
  CHECK(s.controller.yaw_range_deg[1] == 180.0);
  REQUIRE(s.controller.joint_slew_rad_s.size() == 2);
  CHECK(s.controller.joint_slew_rad_s[0] == 0.0);  // off: the paper's controller
  CHECK(s.controller.joint_slew_rad_s[1] == 0.0);
  CHECK_FALSE(s.controller.goal_relative_velocity);  // the goal-motion frame off
  CHECK(s.controller.goal_acceleration_gain == 0.0);
  CHECK(s.controller.goal_acceleration_preview_s == 0.0);
  CHECK_FALSE(s.controller.goal_apparent_gravity);
}

TEST_CASE(
    "The controller section: goal trim, heading frame, yaw range and joint slew per inner loop, "
    "calibrated arm, goal motion",
    "[apps][figure_eight]") {
  const std::string base = R"({"trajectory": {"shape": "gerono", "centre_m": [0, 0, 1.5],
    "half_width_m": 1.0, "half_height_m": 0.5}, "payload": {"pick_up_fraction": 0.25,
    "drop_off_fraction": 0.75}, "inner_loops": ["tde", "pid", "tde-literal"],
    "policies": {"tde": "a.amlp", "pid": "b.amlp"},
    "conditions": [{"payload_kg": 0.2, "speed_m_s": 0.5}], "controller": )";
  SECTION("all of it") {
    const ScenarioResult r = parse_scenario(base + R"({"goal_trim": {"gains": [0.5, 0.7],
        "active": [0.3, 25], "max": [0.1, 15]}, "heading_frame_deg": {"tde": 150, "pid": -180},
        "yaw_range_deg": {"tde": 90}, "joint_slew_rad_s": {"pid": 4, "tde": 8},
        "calibrated_arm": true, "goal_motion": {"relative_velocity": true,
        "acceleration_gain": 1.5, "acceleration_preview_s": 0.25, "apparent_gravity": true}}})",
                                            "x/s.json");
    INFO(r.error.message());
    REQUIRE(r.ok);
    const ControllerSpec& c = r.scenario.controller;
    CHECK(c.goal_trim);
    CHECK(c.trim_gains[0] == 0.5);
    CHECK(c.trim_gains[1] == 0.7);
    CHECK(c.trim_active[0] == 0.3);
    CHECK(c.trim_max[1] == 15.0);
    CHECK(c.calibrated_arm);
    REQUIRE(c.heading_frame_deg.size() == 3);
    CHECK(c.heading_frame_deg[0] == 150.0);
    CHECK(c.heading_frame_deg[1] == -180.0);
    CHECK(c.heading_frame_deg[2] == 150.0);  // tde-literal follows tde, like its policy
    REQUIRE(c.yaw_range_deg.size() == 3);
    CHECK(c.yaw_range_deg[0] == 90.0);
    CHECK(c.yaw_range_deg[1] == 180.0);  // not named: the full turn
    CHECK(c.yaw_range_deg[2] == 90.0);   // tde-literal follows tde
    REQUIRE(c.joint_slew_rad_s.size() == 3);
    CHECK(c.joint_slew_rad_s[0] == 8.0);
    CHECK(c.joint_slew_rad_s[1] == 4.0);
    CHECK(c.joint_slew_rad_s[2] == 8.0);  // tde-literal follows tde
    CHECK(c.goal_relative_velocity);
    CHECK(c.goal_acceleration_gain == 1.5);
    CHECK(c.goal_acceleration_preview_s == 0.25);
    CHECK(c.goal_apparent_gravity);
  }
  SECTION("goal motion: the gain is optional, null keeps it off") {
    const ScenarioResult v =
        parse_scenario(base + R"({"goal_motion": {"relative_velocity": true}}})", "x/s.json");
    REQUIRE(v.ok);
    CHECK(v.scenario.controller.goal_relative_velocity);
    CHECK(v.scenario.controller.goal_acceleration_gain == 0.0);
    CHECK(v.scenario.controller.goal_acceleration_preview_s == 0.0);  // the goal's own
    CHECK_FALSE(v.scenario.controller.goal_apparent_gravity);
    const ScenarioResult n = parse_scenario(base + R"({"goal_motion": null}})", "x/s.json");
    REQUIRE(n.ok);
    CHECK_FALSE(n.scenario.controller.goal_relative_velocity);
  }
  SECTION("true switches the trim on with its defaults, null and false keep it off") {
    const ScenarioResult on = parse_scenario(base + R"({"goal_trim": true}})", "x/s.json");
    REQUIRE(on.ok);
    CHECK(on.scenario.controller.goal_trim);
    CHECK(on.scenario.controller.trim_gains[0] == 1.0);
    CHECK(std::isnan(on.scenario.controller.heading_frame_deg[0]));
    for (const char* off : {R"({"goal_trim": false}})", R"({"goal_trim": null}})", "null}"}) {
      const ScenarioResult r = parse_scenario(base + off, "x/s.json");
      REQUIRE(r.ok);
      CHECK_FALSE(r.scenario.controller.goal_trim);
    }
  }
  SECTION("refused with the field named") {
    CHECK(rejected(base + R"({"heading_frame_deg": {"tde": 200}}})").field ==
          "controller.heading_frame_deg.tde");
    CHECK(rejected(base + R"({"heading_frame_deg": {"tdx": 10}}})").field ==
          "controller.heading_frame_deg.tdx");
    CHECK(rejected(base + R"({"goal_trim": {"gains": [1]}}})").field ==
          "controller.goal_trim.gains");
    CHECK(rejected(base + R"({"goal_trim": {"gains": [1, -1]}}})").field ==
          "controller.goal_trim.gains[1]");
    CHECK(rejected(base + R"({"goal_trim": 1}})").field == "controller.goal_trim");
    CHECK(rejected(base + R"({"calibrated_arm": "yes"}})").field == "controller.calibrated_arm");
    CHECK(rejected(base + R"({"trim": true}})").field == "controller.trim");
    CHECK(rejected(base + R"({"heading_frame_deg": {"tde": 0}, "yaw_range_deg": {"tde": 0}}})")
              .field == "controller.yaw_range_deg.tde");
    CHECK(rejected(base + R"({"joint_slew_rad_s": {"tde": -1}}})").field ==
          "controller.joint_slew_rad_s.tde");
    CHECK(rejected(base + R"({"joint_slew_rad_s": {"pid": "fast"}}})").field ==
          "controller.joint_slew_rad_s.pid");
    CHECK(rejected(base + R"({"goal_motion": {"acceleration_gain": 1}}})").field ==
          "controller.goal_motion.relative_velocity");
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": 1}}})").field ==
          "controller.goal_motion.relative_velocity");
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true,
        "acceleration_gain": 2.5}}})")
              .field == "controller.goal_motion.acceleration_gain");
    for (const char* preview : {"-0.1", "0.6", "\"0.2\"", "null"}) {
      INFO(preview);
      CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true,
          "acceleration_gain": 1, "acceleration_preview_s": )" +
                     preview + "}}}")
                .field == "controller.goal_motion.acceleration_preview_s");
    }
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true,
        "acceleration_gain": 1, "apparent_gravity": 1}}})")
              .field == "controller.goal_motion.apparent_gravity");
    // the apparent-gravity view or a preview of an acceleration that is not fed forward
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true,
        "apparent_gravity": true}}})")
              .field == "controller.goal_motion.apparent_gravity");
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true,
        "acceleration_preview_s": 0.2}}})")
              .field == "controller.goal_motion.acceleration_preview_s");
    CHECK(rejected(base + R"({"goal_motion": {"relative_velocity": true, "gain": 1}}})").field ==
          "controller.goal_motion.gain");
    CHECK(rejected(base + R"({"goal_motion": true}})").field == "controller.goal_motion");
    // Narrower than the full turn needs the loop's heading frame (pid has none here).
    CHECK(rejected(base + R"({"heading_frame_deg": {"tde": 0}, "yaw_range_deg": {"pid": 90}}})")
              .field == "controller.yaw_range_deg.pid");
  }
}

TEST_CASE("Broken scenarios are refused with the field named", "[apps][figure_eight]") {
  SECTION("not JSON") {
    const ScenarioError e = rejected("{\"trajectory\": ");
    CHECK(e.expected.find("valid JSON") == 0);
  }
  SECTION("document is not an object") { CHECK(rejected("[1, 2]").field == "(document)"); }
  SECTION("missing required section") {
    const ScenarioError e = rejected(R"({"payload": {}, "inner_loops": ["tde"]})");
    CHECK(e.field == "trajectory");
    CHECK(e.expected.find("required") != std::string::npos);
  }
  SECTION("missing required field inside a section") {
    const ScenarioError e =
        rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 0, 1.5], "half_width_m": 1})"));
    CHECK(e.field == "trajectory.half_height_m");
  }
  SECTION("unknown field (a misspelt key)") {
    const ScenarioError e = rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 0, 1.5],
        "half_width_m": 1, "half_height_m": 0.5, "lap": 2})"));
    CHECK(e.field == "trajectory.lap");
    CHECK(e.expected.find("laps") != std::string::npos);
    // An empty key still gets a name.
    CHECK(rejected(R"({"": 1})").field == "(document)[\"\"]");
  }
  SECTION("wrong type") {
    const ScenarioError e = rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 0, 1.5],
        "half_width_m": "1", "half_height_m": 0.5})"));
    CHECK(e.field == "trajectory.half_width_m");
    CHECK(e.expected.find("a number in [") == 0);
  }
  // The minimal trajectory with one more field, `field`: `value` (JSON text).
  const auto trajectory_with = [](const std::string& field, const std::string& value) {
    return minimal(R"({"shape": "gerono", "centre_m": [0, 0, 1.5], "half_width_m": 1,
        "half_height_m": 0.5, ")" +
                   field + "\": " + value + "}");
  };
  SECTION("a path preview outside [0, 5] s, or not a number") {
    for (const char* bad : {"-0.1", "5.5", "\"0.4\""})
      CHECK(rejected(trajectory_with("preview_s", bad)).field == "trajectory.preview_s");
    const ScenarioResult ok = parse_scenario(trajectory_with("preview_s", "0.4"), "x/s.json");
    REQUIRE(ok.ok);
    CHECK(ok.scenario.trajectory.preview_s == 0.4);
  }
  SECTION("a speed ramp outside [0, 10] s, or not a number") {
    for (const char* bad : {"-0.5", "10.5", "\"1\"", "null"})
      CHECK(rejected(trajectory_with("speed_ramp_s", bad)).field == "trajectory.speed_ramp_s");
    const ScenarioResult ok = parse_scenario(trajectory_with("speed_ramp_s", "1.5"), "x/s.json");
    REQUIRE(ok.ok);
    CHECK(ok.scenario.trajectory.speed_ramp_s == 1.5);
  }
  SECTION("vector of the wrong length, and a bad element") {
    CHECK(rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 1.5],
        "half_width_m": 1, "half_height_m": 0.5})"))
              .field == "trajectory.centre_m");
    CHECK(rejected(minimal(R"({"shape": "gerono", "centre_m": [0, null, 1.5],
        "half_width_m": 1, "half_height_m": 0.5})"))
              .field == "trajectory.centre_m[1]");
  }
  SECTION("path too low") {
    CHECK(rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 0, 0.2],
        "half_width_m": 1, "half_height_m": 0.5})"))
              .field == "trajectory.centre_m[2]");
  }
  SECTION("bad enumeration") {
    const ScenarioError e = rejected(minimal(R"({"shape": "circle", "centre_m": [0, 0, 1.5],
        "half_width_m": 1, "half_height_m": 0.5})"));
    CHECK(e.field == "trajectory.shape");
    CHECK(e.expected.find("\"gerono\"") != std::string::npos);
  }
  SECTION("drop-off before pick-up") {
    CHECK(rejected(minimal(R"({"shape": "gerono", "centre_m": [0, 0, 1.5],
        "half_width_m": 1, "half_height_m": 0.5})",
                           R"({"pick_up_fraction": 0.6, "drop_off_fraction": 0.5})"))
              .field == "payload.drop_off_fraction");
  }
  SECTION("condition out of range, by index") {
    const ScenarioError e = rejected(minimal(
        R"({"shape": "gerono", "centre_m": [0, 0, 1.5], "half_width_m": 1, "half_height_m": 0.5})",
        R"({"pick_up_fraction": 0.25, "drop_off_fraction": 0.75})",
        R"([{"payload_kg": 0.2, "speed_m_s": 0.5}, {"payload_kg": 0.4, "speed_m_s": -1}])"));
    CHECK(e.field == "conditions[1].speed_m_s");
  }
  SECTION("unknown or repeated inner loop, missing policy") {
    const std::string traj =
        R"({"shape": "gerono", "centre_m": [0, 0, 1.5], "half_width_m": 1, "half_height_m": 0.5})";
    const std::string pay = R"({"pick_up_fraction": 0.25, "drop_off_fraction": 0.75})";
    const std::string cond = R"([{"payload_kg": 0.2, "speed_m_s": 0.5}])";
    const auto doc = [&](const std::string& loops, const std::string& policies) {
      return R"({"trajectory": )" + traj + R"(, "payload": )" + pay + R"(, "inner_loops": )" +
             loops + R"(, "policies": )" + policies + R"(, "conditions": )" + cond + "}";
    };
    CHECK(rejected(doc(R"(["tde", "lqr"])", R"({"tde": "a"})")).field == "inner_loops[1]");
    CHECK(rejected(doc(R"(["tde", "tde"])", R"({"tde": "a"})")).field == "inner_loops[1]");
    CHECK(rejected(doc(R"(["tde", "indi"])", R"({"tde": "a"})")).field == "policies.indi");
    // tde-literal without its own policy needs the tde one.
    CHECK(rejected(doc(R"(["tde-literal"])", R"({"pid": "a"})")).field == "policies.tde");
    CHECK(rejected(doc(R"([])", R"({"tde": "a"})")).field == "inner_loops");
  }
  SECTION("integer fields refuse fractions and out-of-range values") {
    CHECK(rejected(minimal().substr(0, minimal().size() - 1) + R"(, "trials": 2.5})").field ==
          "trials");
    CHECK(rejected(minimal().substr(0, minimal().size() - 1) + R"(, "trials": 0})").field ==
          "trials");
    CHECK(rejected(minimal().substr(0, minimal().size() - 1) + R"(, "seed": -3})").field == "seed");
  }
  SECTION("tangent yaw needs the horizontal plane") {
    const std::string doc = minimal(R"({"shape": "bernoulli", "centre_m": [0, 0, 1.5],
        "half_width_m": 1, "half_height_m": 0.5, "plane": "vertical"})");
    CHECK(rejected(doc.substr(0, doc.size() - 1) + R"(, "orientation": {"mode": "tangent"}})")
              .field == "orientation.mode");
  }
  SECTION("gust without a duration") {
    const std::string doc = minimal();
    CHECK(rejected(doc.substr(0, doc.size() - 1) +
                   R"(, "disturbances": {"gust": {"force_N": [1, 0, 0], "start_s": 1}}})")
              .field == "disturbances.gust.duration_s");
  }
  SECTION("the message names file, field and expectation") {
    const ScenarioError e = rejected(minimal(
        R"({"shape": "gerono", "centre_m": [0, 0, 1.5], "half_width_m": 1, "half_height_m": 0.5})",
        R"({"pick_up_fraction": 0.25, "drop_off_fraction": 0.75})",
        R"([{"payload_kg": 3, "speed_m_s": 0.5}])"));
    CHECK(e.message() == "dir/broken.json: conditions[0].payload_kg: expected a number in [0, 2]");
  }
}

TEST_CASE("A lemniscate sampled at s = v t moves at the nominal speed and closes",
          "[apps][figure_eight]") {
  for (const Shape shape : {Shape::kGerono, Shape::kBernoulli})
    for (const Plane plane : {Plane::kHorizontal, Plane::kVertical}) {
      TrajectorySpec t;
      t.shape = shape;
      t.plane = plane;
      t.centre_m = Eigen::Vector3d(0.3, -0.2, 1.6);
      t.half_width_m = 1.2;
      t.half_height_m = 0.45;
      t.heading_deg = 30;
      t.laps = 2;
      const Lemniscate path(t);
      const double v = 0.8, dt = 1e-4;
      INFO("shape " << int(shape) << " plane " << int(plane));
      // Length against an independent fine polyline over u (1e6 chords; error O(1/n^2)).
      double polyline = 0;
      const int n = 1000000;
      for (int i = 0; i < n; ++i)
        polyline += (path.point(2 * M_PI * (i + 1) / n) - path.point(2 * M_PI * i / n)).norm();
      CHECK(path.lap_length_m() == Approx(polyline).epsilon(1e-9));
      // Central differences of s = v t over both laps: the speed is v to 1e-6 relative (a chord
      // of arc 2 v dt is shorter than the arc by (kappa 2 v dt)^2 / 24, below 1e-7 for the
      // tightest turn here, kappa = 1.2 / 0.45^2 = 5.9 /m).
      double worst = 0;
      const double T = path.total_length_m() / v;
      for (double time = dt; time < T - dt; time += 0.0137) {
        const double speed =
            (path.position(v * (time + dt)) - path.position(v * (time - dt))).norm() / (2 * dt);
        worst = std::max(worst, std::abs(speed / v - 1));
      }
      CHECK(worst < 1e-6);
      // Closes: the start, the end of each lap, and a whole lap later are the same point.
      const Eigen::Vector3d start = path.position(0);
      CHECK((path.position(path.lap_length_m()) - start).norm() < 1e-9);
      CHECK((path.position(path.total_length_m()) - start).norm() < 1e-9);
      CHECK((path.position(0.37 + path.lap_length_m()) - path.position(0.37)).norm() < 1e-9);
      // The start is the crossing point, the centre.
      CHECK((start - t.centre_m).norm() < 1e-12);
      // Extents: half_width along the heading, half_height across it.
      double max_a = 0, max_b = 0;
      const Eigen::Vector3d ax(std::cos(M_PI / 6), std::sin(M_PI / 6), 0);
      const Eigen::Vector3d bx = plane == Plane::kHorizontal
                                     ? Eigen::Vector3d(-std::sin(M_PI / 6), std::cos(M_PI / 6), 0)
                                     : Eigen::Vector3d(0, 0, 1);
      for (int i = 0; i < 20000; ++i) {
        const Eigen::Vector3d d = path.point(2 * M_PI * i / 20000) - t.centre_m;
        max_a = std::max(max_a, std::abs(d.dot(ax)));
        max_b = std::max(max_b, std::abs(d.dot(bx)));
      }
      CHECK(max_a == Approx(1.2).epsilon(1e-6));
      CHECK(max_b == Approx(0.45).epsilon(1e-6));
      // The curvature vector against second central differences of position(s) (step 1e-3 m:
      // truncation h^2 / 12 |d^4 r / ds^4|, below 1e-4 /m for these curvatures; the positions'
      // 1e-9 m interpolation error adds 1e-9 / h^2 = 1e-3 /m at most), and normal to the path.
      double worst_fd = 0, worst_dot = 0;
      const double h = 1e-3;
      for (double s = h; s < path.total_length_m() - h; s += 0.0173) {
        const Eigen::Vector3d k = path.curvature_vector(s);
        const Eigen::Vector3d fd =
            (path.position(s + h) - 2.0 * path.position(s) + path.position(s - h)) / (h * h);
        worst_fd = std::max(worst_fd, (k - fd).norm());
        worst_dot = std::max(worst_dot, std::abs(k.dot(path.tangent(s))));
      }
      CHECK(worst_fd < 2e-3);
      CHECK(worst_dot < 1e-6);
    }
  // The paper scenario's Gerono curve r(u) = (a sin u, b sin 2u), a = 1 m, b = 0.5 m: its
  // curvature from the closed-form derivatives, |x' y'' - y' x''| / |r'|^3, is a / (4 b^2) = 1 /m
  // at the lobe tips (u = pi / 2) and peaks at 4.79 /m near u = 0.90 rad; the path's curvature
  // vectors sampled along s have the same largest norm (both grids are fine enough for 1e-4).
  TrajectorySpec t;
  t.half_width_m = 1.0;
  t.half_height_m = 0.5;
  const Lemniscate path(t);
  const double a = t.half_width_m, b = t.half_height_m;
  const auto kappa = [a, b](double u) {
    const double x1 = a * std::cos(u), y1 = 2 * b * std::cos(2 * u);
    const double x2 = -a * std::sin(u), y2 = -4 * b * std::sin(2 * u);
    return std::abs(x1 * y2 - y1 * x2) / std::pow(x1 * x1 + y1 * y1, 1.5);
  };
  CHECK(kappa(M_PI / 2) == Approx(a / (4 * b * b)).epsilon(1e-12));
  double kmax_u = 0, kmax_s = 0;
  for (int i = 0; i < 200000; ++i) {
    kmax_u = std::max(kmax_u, kappa(2 * M_PI * i / 200000));
    kmax_s = std::max(kmax_s, path.curvature_vector(path.lap_length_m() * i / 200000).norm());
  }
  CHECK(kmax_u == Approx(4.7903).epsilon(1e-4));
  CHECK(kmax_s == Approx(kmax_u).epsilon(1e-4));
}
