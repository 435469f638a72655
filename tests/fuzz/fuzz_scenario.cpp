// libFuzzer target: the figure-eight scenario parser (examples/figure_eight/scenario.hpp) and the
// path it builds. Properties checked (any violation aborts, which libFuzzer reports as a crash):
//  - nothing escapes parse_scenario (it is noexcept; an exception would terminate);
//  - a rejected input carries a specific error: the file it was given, a non-empty expectation,
//    and the offending field's JSON path, except for text that is not JSON at all (whose
//    expectation then says "valid JSON"); never the parser's internal catch-all;
//  - an accepted scenario is consistent (one policy per inner loop, conditions present, ranges
//    respected) and its lemniscate has a finite positive length and finite points; for every
//    condition the goal's speed profile (the speed ramp) takes a finite positive time over the
//    path and passes the pick-up before the drop-off, both inside it.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "path.hpp"
#include "scenario.hpp"

namespace {

[[noreturn]] void fail(const char* what, const figure_eight::ScenarioError& e) {
  std::fprintf(stderr, "fuzz_scenario: %s (%s)\n", what, e.message().c_str());
  std::abort();
}

void check(const std::string& text) {
  const figure_eight::ScenarioResult r = figure_eight::parse_scenario(text, "fuzz/scenario.json");
  const figure_eight::ScenarioError& e = r.error;
  if (!r.ok) {
    if (e.file != "fuzz/scenario.json") fail("error without the file name", e);
    if (e.expected.empty()) fail("error without an expectation", e);
    const bool not_json = e.expected.rfind("valid JSON", 0) == 0;
    if (e.field.empty() && !not_json) fail("error without the field", e);
    if (e.expected.rfind("a readable scenario", 0) == 0) fail("internal catch-all reached", e);
    if (e.message().find(e.field) == std::string::npos) fail("message omits the field", e);
    return;
  }
  const figure_eight::Scenario& s = r.scenario;
  if (s.inner_loops.empty() || s.policy_paths.size() != s.inner_loops.size() ||
      s.conditions.empty())
    fail("accepted scenario is inconsistent", e);
  // The outer loop: each inner loop's policy file, or the model-based loop and no file at all.
  const bool model_based = s.outer_loop == "model_based";
  if (!model_based && s.outer_loop != "policy") fail("accepted an unknown outer loop", e);
  for (const std::string& p : s.policy_paths)
    if (p.empty() != model_based) fail("policy files inconsistent with the outer loop", e);
  if (!(s.model_based_wn_rad_s >= 0.5 && s.model_based_wn_rad_s <= 10.0))
    fail("accepted a model-based gain out of range", e);
  if (s.trials < 1 || !(s.payload.drop_off_fraction > s.payload.pick_up_fraction))
    fail("accepted scenario breaks a range", e);
  for (const auto& c : s.conditions)
    if (!(c.speed_m_s > 0) || !(c.payload_kg >= 0)) fail("accepted condition out of range", e);
  const figure_eight::Lemniscate path(s.trajectory, 64);
  const double L = path.total_length_m();
  if (!std::isfinite(L) || !(L > 0)) fail("path length not finite and positive", e);
  for (double f : {0.0, 0.3, 0.999})
    if (!path.position(f * L).allFinite()) fail("path point not finite", e);
  for (const auto& c : s.conditions) {
    const figure_eight::SpeedProfile speed{c.speed_m_s, s.trajectory.speed_ramp_s};
    const double T = speed.duration(L);
    const double t_pick = speed.passing_time(s.payload.pick_up_fraction, L);
    const double t_drop = speed.passing_time(s.payload.drop_off_fraction, L);
    if (!std::isfinite(T) || !(T > 0)) fail("moving duration not finite and positive", e);
    if (!(t_pick >= 0 && t_pick < t_drop && t_drop <= T))
      fail("pick-up and drop-off times out of order", e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(std::string(reinterpret_cast<const char*>(data), size));
  return 0;
}
