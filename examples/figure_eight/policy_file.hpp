#pragma once
// Loading a policy file as the figure-eight app flies it (load time only: std::string and file
// I/O). A bfloat16 file is flown as its bfloat16 network: the float32 evaluator holds exact float
// copies of the rounded weights (what the bfloat16 evaluator converts each weight to).
#include <string>

#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_format.hpp"

namespace figure_eight {

/// Reads `path` and loads it into `actor` (the goldens in the file are re-checked); the result
/// says what was wrong with a missing, truncated, corrupt or wrongly shaped file.
inline aeromanip::MlpLoadResult load_actor_file(const std::string& path,
                                                aeromanip::CompactActorf& actor) {
  aeromanip::MlpFileData d;
  aeromanip::MlpLoadResult r = aeromanip::read_mlp_file(path, d);
  if (r.ok() && d.dtype == aeromanip::MlpDtype::kBfloat16) d.dtype = aeromanip::MlpDtype::kFloat32;
  if (r.ok()) r = aeromanip::load_policy(d, actor);
  return r;
}

}  // namespace figure_eight
