// Scenario parser of the figure-eight experiment (scenario.hpp; fields in docs/figure_eight.md).
#include "scenario.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>

namespace figure_eight {

std::string ScenarioError::message() const {
  std::string m = file.empty() ? std::string("<scenario>") : file;
  m += ": ";
  if (!field.empty()) m += field + ": ";
  m += "expected " + expected;
  return m;
}

namespace {

using nlohmann::json;

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

/// The JSON path of a member: prefix.key for a plain key, prefix["..."] (JSON-quoted) for an
/// empty key or one with other characters, so that every field has a non-empty, unambiguous name.
std::string member_path(const std::string& prefix, const std::string& key) {
  bool plain = !key.empty();
  for (const char c : key)
    plain = plain && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_' || c == '-');
  if (plain) return join_path(prefix, key);
  return (prefix.empty() ? std::string("(document)") : prefix) + "[" +
         json(key).dump(-1, ' ', false, json::error_handler_t::replace) + "]";
}

std::string format_number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

/// Checked field access: the first problem found is kept in `error` and every later call
/// returns false, so a caller can chain reads and test once.
class Reader {
 public:
  explicit Reader(std::string file) { error.file = std::move(file); }

  ScenarioError error;
  bool failed = false;

  bool fail(const std::string& field, const std::string& expected) {
    if (!failed) {
      failed = true;
      error.field = field;
      error.expected = expected;
    }
    return false;
  }

  /// `v` at `path` must be an object whose keys are all in `known`.
  bool object(const json& v, const std::string& path, std::initializer_list<const char*> known) {
    if (failed) return false;
    if (!v.is_object()) return fail(path.empty() ? std::string("(document)") : path, "an object");
    for (auto it = v.begin(); it != v.end(); ++it) {
      bool found = false;
      for (const char* k : known) found = found || it.key() == k;
      if (!found) {
        std::string list;
        for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
        return fail(member_path(path, it.key()),
                    "one of the fields known here (" + list + "), not an unknown one");
      }
    }
    return true;
  }

  /// The member `key` of object `o` (nullptr when absent: an error if required).
  const json* member(const json& o, const std::string& path, const char* key, bool required) {
    if (failed) return nullptr;
    const auto it = o.find(key);
    if (it == o.end()) {
      if (required) fail(join_path(path, key), "this field (it is required)");
      return nullptr;
    }
    return &*it;
  }

  bool number(const json& o, const std::string& path, const char* key, double lo, double hi,
              bool required, double& out, const char* what = "a number") {
    const json* v = member(o, path, key, required);
    if (v == nullptr) return !failed;
    return number_value(*v, join_path(path, key), lo, hi, out, what);
  }

  bool number_value(const json& v, const std::string& field, double lo, double hi, double& out,
                    const char* what = "a number") {
    if (failed) return false;
    const std::string range =
        std::string(what) + " in [" + format_number(lo) + ", " + format_number(hi) + "]";
    if (!v.is_number()) return fail(field, range);
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi) return fail(field, range);
    out = x;
    return true;
  }

  bool integer(const json& o, const std::string& path, const char* key, long long lo, long long hi,
               bool required, long long& out) {
    const json* v = member(o, path, key, required);
    if (v == nullptr) return !failed;
    const std::string field = join_path(path, key);
    const std::string range =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v->is_number_integer()) return fail(field, range);
    if (v->is_number_unsigned()) {
      const auto u = v->get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(hi)) return fail(field, range);
      out = static_cast<long long>(u);
    } else {
      out = v->get<long long>();
    }
    if (out < lo || out > hi) return fail(field, range);
    return true;
  }

  bool string(const json& o, const std::string& path, const char* key, bool required,
              std::string& out) {
    const json* v = member(o, path, key, required);
    if (v == nullptr) return !failed;
    if (!v->is_string() || v->get_ref<const std::string&>().empty())
      return fail(join_path(path, key), "a non-empty string");
    out = v->get<std::string>();
    return true;
  }

  /// A string that must be one of `choices`; returns its index in `index`.
  bool choice(const json& o, const std::string& path, const char* key, bool required,
              std::initializer_list<const char*> choices, int& index) {
    const json* v = member(o, path, key, required);
    if (v == nullptr) return !failed;
    std::string list;
    for (const char* c : choices) list += std::string(list.empty() ? "" : ", ") + "\"" + c + "\"";
    if (!v->is_string()) return fail(join_path(path, key), "one of " + list);
    int i = 0;
    for (const char* c : choices) {
      if (v->get_ref<const std::string&>() == c) {
        index = i;
        return true;
      }
      ++i;
    }
    return fail(join_path(path, key), "one of " + list);
  }

  bool vector3(const json& o, const std::string& path, const char* key, double bound, bool required,
               Eigen::Vector3d& out) {
    const json* v = member(o, path, key, required);
    if (v == nullptr) return !failed;
    const std::string field = join_path(path, key);
    if (!v->is_array() || v->size() != 3)
      return fail(field, "an array of 3 numbers, each in [" + format_number(-bound) + ", " +
                             format_number(bound) + "]");
    for (int k = 0; k < 3; ++k)
      if (!number_value((*v)[static_cast<std::size_t>(k)], field + "[" + std::to_string(k) + "]",
                        -bound, bound, out(k)))
        return false;
    return true;
  }
};

bool read_trajectory(Reader& r, const json& root, TrajectorySpec& t) {
  const std::string p = "trajectory";
  const json* v = r.member(root, "", "trajectory", true);
  if (v == nullptr) return false;
  if (!r.object(*v, p,
                {"shape", "centre_m", "half_width_m", "half_height_m", "plane", "heading_deg",
                 "laps", "preview_s", "speed_ramp_s"}))
    return false;
  int shape = 0, plane = 0;
  long long laps = 1;
  r.choice(*v, p, "shape", true, {"gerono", "bernoulli"}, shape);
  r.vector3(*v, p, "centre_m", 100.0, true, t.centre_m);
  r.number(*v, p, "half_width_m", 0.05, 20.0, true, t.half_width_m);
  r.number(*v, p, "half_height_m", 0.05, 20.0, true, t.half_height_m);
  r.choice(*v, p, "plane", false, {"horizontal", "vertical"}, plane);
  r.number(*v, p, "heading_deg", -360.0, 360.0, false, t.heading_deg);
  r.integer(*v, p, "laps", 1, 100, false, laps);
  r.number(*v, p, "preview_s", 0.0, 5.0, false, t.preview_s);
  r.number(*v, p, "speed_ramp_s", 0.0, 10.0, false, t.speed_ramp_s);
  if (r.failed) return false;
  t.shape = shape == 0 ? Shape::kGerono : Shape::kBernoulli;
  t.plane = plane == 0 ? Plane::kHorizontal : Plane::kVertical;
  t.laps = static_cast<int>(laps);
  // The lowest point of the path must leave the arm (0.45 m below the base at most) clear of
  // the ground.
  const double lowest = t.centre_m.z() - (t.plane == Plane::kVertical ? t.half_height_m : 0.0);
  if (lowest < 0.5)
    return r.fail(p + ".centre_m[2]",
                  "a height that keeps the whole path at least 0.5 m above the ground (the "
                  "lowest point is at " +
                      format_number(lowest) + " m)");
  return true;
}

bool read_orientation(Reader& r, const json& root, const TrajectorySpec& t, OrientationSpec& o) {
  const std::string p = "orientation";
  const json* v = r.member(root, "", "orientation", false);
  if (v == nullptr) return !r.failed;
  if (!r.object(*v, p, {"mode", "roll_deg", "pitch_deg", "yaw_deg"})) return false;
  int mode = 0;
  r.choice(*v, p, "mode", true, {"fixed", "tangent"}, mode);
  r.number(*v, p, "roll_deg", -90.0, 90.0, false, o.roll_deg);
  r.number(*v, p, "pitch_deg", -90.0, 90.0, false, o.pitch_deg);
  r.number(*v, p, "yaw_deg", -360.0, 360.0, false, o.yaw_deg);
  if (r.failed) return false;
  o.mode = mode == 0 ? OrientationMode::kFixed : OrientationMode::kTangent;
  if (o.mode == OrientationMode::kTangent && t.plane != Plane::kHorizontal)
    return r.fail(p + ".mode",
                  "\"fixed\" for a vertical path (\"tangent\" needs the horizontal "
                  "plane: the yaw follows the path's heading)");
  return true;
}

bool read_payload(Reader& r, const json& root, PayloadSpec& s) {
  const std::string p = "payload";
  const json* v = r.member(root, "", "payload", true);
  if (v == nullptr) return false;
  if (!r.object(*v, p, {"pick_up_fraction", "drop_off_fraction", "tolerance_m", "window_s"}))
    return false;
  r.number(*v, p, "pick_up_fraction", 0.0, 1.0, true, s.pick_up_fraction, "a path fraction");
  r.number(*v, p, "drop_off_fraction", 0.0, 1.0, true, s.drop_off_fraction, "a path fraction");
  r.number(*v, p, "tolerance_m", 0.001, 5.0, false, s.tolerance_m);
  r.number(*v, p, "window_s", 0.01, 60.0, false, s.window_s);
  if (r.failed) return false;
  if (!(s.drop_off_fraction > s.pick_up_fraction))
    return r.fail(p + ".drop_off_fraction", "a fraction greater than pick_up_fraction (" +
                                                format_number(s.pick_up_fraction) +
                                                "): the payload is dropped after it "
                                                "is picked up");
  return true;
}

bool read_disturbances(Reader& r, const json& root, DisturbanceSpec& d) {
  const std::string p = "disturbances";
  const json* v = r.member(root, "", "disturbances", false);
  if (v == nullptr) return !r.failed;
  if (!r.object(*v, p, {"gust", "latency_ms"})) return false;
  r.number(*v, p, "latency_ms", 0.0, 1000.0, false, d.latency_ms);
  const json* g = r.member(*v, p, "gust", false);
  if (r.failed) return false;
  if (g != nullptr && !g->is_null()) {
    const std::string pg = p + ".gust";
    if (!r.object(*g, pg, {"force_N", "start_s", "duration_s"})) return false;
    r.vector3(*g, pg, "force_N", 100.0, true, d.gust.force_W_N);
    r.number(*g, pg, "start_s", 0.0, 3600.0, true, d.gust.start_s);
    r.number(*g, pg, "duration_s", 0.001, 3600.0, true, d.gust.duration_s);
    d.gust.enabled = !r.failed;
  }
  return !r.failed;
}

bool known_inner_loop(const std::string& s) {
  for (const char* n : inner_loop_names())
    if (s == n) return true;
  return false;
}

std::string inner_loop_list() {
  std::string list;
  for (const char* n : inner_loop_names())
    list += std::string(list.empty() ? "" : ", ") + "\"" + n + "\"";
  return list;
}

std::string resolve(const std::string& source, const std::string& p) {
  const std::filesystem::path path(p);
  if (path.is_absolute() || source.empty()) return p;
  return (std::filesystem::path(source).parent_path() / path).lexically_normal().string();
}

bool read_loops_and_policies(Reader& r, const json& root, Scenario& s) {
  const json* loops = r.member(root, "", "inner_loops", true);
  if (loops == nullptr) return false;
  if (!loops->is_array() || loops->empty())
    return r.fail("inner_loops",
                  "a non-empty array of inner-loop names (" + inner_loop_list() + ")");
  for (std::size_t i = 0; i < loops->size(); ++i) {
    const std::string field = "inner_loops[" + std::to_string(i) + "]";
    const json& e = (*loops)[i];
    if (!e.is_string() || !known_inner_loop(e.get_ref<const std::string&>()))
      return r.fail(field, "one of " + inner_loop_list());
    const std::string name = e.get<std::string>();
    if (std::find(s.inner_loops.begin(), s.inner_loops.end(), name) != s.inner_loops.end())
      return r.fail(field, "an inner loop not listed before (\"" + name + "\" is repeated)");
    s.inner_loops.push_back(name);
  }
  if (s.outer_loop == "model_based") {
    if (r.member(root, "", "policies", false) != nullptr)
      return r.fail("policies",
                    "no policies with outer_loop \"model_based\" (the hand-written outer loop "
                    "commands every inner loop)");
    s.policy_paths.assign(s.inner_loops.size(), std::string());
    s.policy_fields.assign(s.inner_loops.size(), std::string());
    return !r.failed;
  }
  const json* pol = r.member(root, "", "policies", true);
  if (pol == nullptr) return false;
  if (!r.object(*pol, "policies", {"pid", "indi", "tde", "tde-literal"})) return false;
  for (const std::string& name : s.inner_loops) {
    const char* key = name.c_str();
    if (name == "tde-literal" && pol->find("tde-literal") == pol->end())
      key = "tde";  // the literal estimator flies the tde policy unless it names its own
    std::string file;
    if (!r.string(*pol, "policies", key, true, file)) return false;
    s.policy_paths.push_back(resolve(s.source, file));
    s.policy_fields.push_back(std::string("policies.") + key);
  }
  return true;
}

// "controller" (optional; after the inner loops, whose names heading_frame_deg uses).
bool read_controller(Reader& r, const json& root, Scenario& s) {
  ControllerSpec& c = s.controller;
  c.heading_frame_deg.assign(s.inner_loops.size(), std::nan(""));
  c.yaw_range_deg.assign(s.inner_loops.size(), 180.0);
  c.joint_slew_rad_s.assign(s.inner_loops.size(), 0.0);
  const json* v = r.member(root, "", "controller", false);
  if (v == nullptr || v->is_null()) return !r.failed;
  const std::string p = "controller";
  if (!r.object(*v, p,
                {"goal_trim", "heading_frame_deg", "yaw_range_deg", "joint_slew_rad_s",
                 "calibrated_arm", "goal_motion"}))
    return false;
  // {loop: number} (or null: none named) into out, in inner_loops order.
  const auto per_loop = [&r, &s, &v, &p](const char* field, double lo, double hi,
                                         std::vector<double>& out, const char* what) {
    const json* h = r.member(*v, p, field, false);
    if (h == nullptr || h->is_null()) return !r.failed;
    const std::string ph = p + "." + field;
    if (!r.object(*h, ph, {"pid", "indi", "tde", "tde-literal"})) return false;
    for (std::size_t l = 0; l < s.inner_loops.size(); ++l) {
      const char* key = s.inner_loops[l].c_str();
      if (s.inner_loops[l] == "tde-literal" && h->find("tde-literal") == h->end()) key = "tde";
      if (h->find(key) == h->end()) continue;
      if (!r.number(*h, ph, key, lo, hi, true, out[l], what)) return false;
    }
    return true;
  };
  const auto pair = [&r](const json& o, const std::string& path, const char* key, double hi,
                         std::array<double, 2>& out) {
    const json* e = r.member(o, path, key, false);
    if (e == nullptr) return !r.failed;
    const std::string field = join_path(path, key);
    if (!e->is_array() || e->size() != 2)
      return r.fail(field, "an array of 2 numbers, each in [0, " + format_number(hi) + "]");
    for (std::size_t k = 0; k < 2; ++k)
      if (!r.number_value((*e)[k], field + "[" + std::to_string(k) + "]", 0.0, hi, out[k]))
        return false;
    return true;
  };
  if (const json* t = r.member(*v, p, "goal_trim", false)) {
    const std::string pt = p + ".goal_trim";
    if (t->is_boolean()) {
      c.goal_trim = t->get<bool>();
    } else if (t->is_object()) {
      if (!r.object(*t, pt, {"gains", "active", "max"})) return false;
      c.goal_trim = pair(*t, pt, "gains", 50.0, c.trim_gains) &&
                    pair(*t, pt, "active", 179.0, c.trim_active) &&
                    pair(*t, pt, "max", 179.0, c.trim_max);
    } else if (!t->is_null()) {
      return r.fail(pt,
                    "true, false, null or an object {\"gains\": [kp, kr], \"active\": [m, deg], "
                    "\"max\": [m, deg]}");
    }
  }
  if (r.failed) return false;
  if (!per_loop("heading_frame_deg", -180.0, 180.0, c.heading_frame_deg, "an angle [deg]"))
    return false;
  if (!per_loop("yaw_range_deg", 1.0, 180.0, c.yaw_range_deg, "an angle [deg]")) return false;
  for (std::size_t l = 0; l < s.inner_loops.size(); ++l)
    if (c.yaw_range_deg[l] < 180.0 && !std::isfinite(c.heading_frame_deg[l]))
      return r.fail(p + ".yaw_range_deg." + s.inner_loops[l],
                    "180 unless controller.heading_frame_deg names this inner loop (a narrower "
                    "yaw range needs the heading frame)");
  if (!per_loop("joint_slew_rad_s", 0.0, 100.0, c.joint_slew_rad_s, "a rate [rad/s] (0: off)"))
    return false;
  if (const json* a = r.member(*v, p, "calibrated_arm", false)) {
    if (!a->is_boolean()) return r.fail(p + ".calibrated_arm", "true or false");
    c.calibrated_arm = a->get<bool>();
  }
  if (const json* g = r.member(*v, p, "goal_motion", false)) {
    const std::string pg = p + ".goal_motion";
    if (g->is_object()) {
      if (!r.object(*g, pg,
                    {"relative_velocity", "acceleration_gain", "acceleration_preview_s",
                     "apparent_gravity"}))
        return false;
      if (const json* rv = r.member(*g, pg, "relative_velocity", true)) {
        if (!rv->is_boolean()) return r.fail(pg + ".relative_velocity", "true or false");
        c.goal_relative_velocity = rv->get<bool>();
      } else {
        return false;
      }
      if (!r.number(*g, pg, "acceleration_gain", 0.0, 2.0, false, c.goal_acceleration_gain,
                    "a gain (0: none)"))
        return false;
      if (!r.number(*g, pg, "acceleration_preview_s", 0.0, 0.5, false,
                    c.goal_acceleration_preview_s,
                    "a time [s] ahead on the path for the acceleration (0: the goal's own)"))
        return false;
      if (c.goal_acceleration_preview_s > 0.0 && !(c.goal_acceleration_gain > 0.0))
        return r.fail(pg + ".acceleration_preview_s",
                      "0 while acceleration_gain is 0 (it times the acceleration feed-forward)");
      if (const json* ag = r.member(*g, pg, "apparent_gravity", false)) {
        if (!ag->is_boolean()) return r.fail(pg + ".apparent_gravity", "true or false");
        c.goal_apparent_gravity = ag->get<bool>();
        if (c.goal_apparent_gravity && !(c.goal_acceleration_gain > 0.0))
          return r.fail(pg + ".apparent_gravity",
                        "false while acceleration_gain is 0 (the frame follows the fed-forward "
                        "acceleration)");
      }
    } else if (!g->is_null()) {
      return r.fail(pg,
                    "null or an object {\"relative_velocity\": true or false, "
                    "\"acceleration_gain\": k in [0, 2], \"acceleration_preview_s\": s in "
                    "[0, 0.5] (optional)}");
    }
  }
  return !r.failed;
}

bool read_conditions(Reader& r, const json& root, std::vector<Condition>& out) {
  const json* c = r.member(root, "", "conditions", true);
  if (c == nullptr) return false;
  if (!c->is_array() || c->empty() || c->size() > 64)
    return r.fail("conditions",
                  "a non-empty array (at most 64) of {\"payload_kg\", "
                  "\"speed_m_s\"} objects");
  for (std::size_t i = 0; i < c->size(); ++i) {
    const std::string p = "conditions[" + std::to_string(i) + "]";
    const json& e = (*c)[i];
    if (!r.object(e, p, {"payload_kg", "speed_m_s"})) return false;
    Condition k;
    r.number(e, p, "payload_kg", 0.0, 2.0, true, k.payload_kg);
    r.number(e, p, "speed_m_s", 0.01, 5.0, true, k.speed_m_s);
    if (r.failed) return false;
    out.push_back(k);
  }
  return true;
}

}  // namespace

ScenarioResult parse_scenario(const std::string& text, const std::string& source) noexcept {
  ScenarioResult res;
  try {
    Reader r(source);
    json root;
    try {
      root = json::parse(text);
    } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
      r.fail("", "valid JSON (" + std::string(e.what()) + ")");
      res.error = r.error;
      return res;
    }
    Scenario& s = res.scenario;
    s.source = source;
    if (!r.object(root, "",
                  {"name", "plant", "seed", "trials", "settle_s", "trajectory", "orientation",
                   "payload", "disturbances", "success", "inner_loops", "outer_loop",
                   "model_based_wn_rad_s", "policies", "controller", "conditions"})) {
      res.error = r.error;
      return res;
    }
    long long trials = s.trials, seed = 1;
    int plant = 0, outer = 0;
    r.string(root, "", "name", false, s.name);
    r.choice(root, "", "plant", false, {"ours", "mujoco"}, plant);
    r.choice(root, "", "outer_loop", false, {"policy", "model_based"}, outer);
    r.number(root, "", "model_based_wn_rad_s", 0.5, 10.0, false, s.model_based_wn_rad_s);
    r.integer(root, "", "seed", 0, 9007199254740991LL, false, seed);
    r.integer(root, "", "trials", 1, 10000, false, trials);
    r.number(root, "", "settle_s", 0.5, 60.0, false, s.settle_s);
    if (!r.failed) {
      s.plant = plant == 0 ? "ours" : "mujoco";
      s.outer_loop = outer == 0 ? "policy" : "model_based";
      if (outer == 0 && root.find("model_based_wn_rad_s") != root.end())
        r.fail("model_based_wn_rad_s",
               "no such field with outer_loop \"policy\" (it sets the "
               "model-based outer loop's gain)");
      s.seed = static_cast<std::uint64_t>(seed);
      s.trials = static_cast<int>(trials);
    }
    if (!r.failed) read_trajectory(r, root, s.trajectory);
    if (!r.failed) read_orientation(r, root, s.trajectory, s.orientation);
    if (!r.failed) read_payload(r, root, s.payload);
    if (!r.failed) read_disturbances(r, root, s.disturbances);
    if (!r.failed) {
      const json* su = r.member(root, "", "success", false);
      if (su != nullptr && r.object(*su, "success", {"max_error_m"}))
        r.number(*su, "success", "max_error_m", 0.001, 100.0, true, s.max_error_m);
    }
    if (!r.failed) read_loops_and_policies(r, root, s);
    if (!r.failed) read_controller(r, root, s);
    if (!r.failed) read_conditions(r, root, s.conditions);
    if (r.failed) {
      res.error = r.error;
      return res;
    }
    res.ok = true;
  } catch (const std::exception& e) {
    // Not expected (every access above is type-checked); kept so that nothing escapes.
    res.ok = false;
    res.error.file = source;
    res.error.field = "";
    res.error.expected = std::string("a readable scenario (") + e.what() + ")";
  }
  return res;
}

ScenarioResult load_scenario(const std::string& path) noexcept {
  try {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
      ScenarioResult r;
      r.error.file = path;
      r.error.expected = "a readable file";
      return r;
    }
    std::ostringstream s;
    s << f.rdbuf();
    return parse_scenario(s.str(), path);
  } catch (const std::exception& e) {
    ScenarioResult r;
    r.error.file = path;
    r.error.expected = std::string("a readable file (") + e.what() + ")";
    return r;
  }
}

}  // namespace figure_eight
