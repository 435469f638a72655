#pragma once
// The golden check of a loaded MLP policy: the one place where a policy is compared with the
// reference outputs its producer (e.g. PyTorch) stored beside the weights, used by the file loader
// (policy/mlp_load.hpp) and by the headers that policy_tools export-header generates.
//
// Rule (docs/mlp.md, "Golden vectors"): for every golden observation o_g and every output i,
//   |mu_i(o_g) - mu_ref_gi| <= tolerance * max(1, |mu_ref_gi|),
// a non-finite mu counting as a mismatch. A policy whose goldens do not reproduce must not be
// flown: verify_goldens() then calls MlpPolicy::reject(), which zeroes the network, resets the
// normaliser and scaling to the identity and makes update() return the centre of the action range
// with `valid = false` until a later load succeeds. On success it calls MlpPolicy::accept().
//
// Heap-free and noexcept, so firmware that loads a generated header can run it at start-up.

#include <cmath>
#include <limits>

#include "aeromanip/policy/mlp.hpp"

namespace aeromanip {

/// Golden vectors in contiguous storage: `count` raw observations of Policy::kInputs doubles
/// (row-major [count][kInputs]) and the network outputs mu before the clamp (row-major
/// [count][kOutputs]).
struct MlpGoldens {
  /// count x kInputs raw observations, row-major (not owned).
  const double* inputs = nullptr;
  /// count x kOutputs expected network outputs mu, row-major (not owned).
  const double* outputs = nullptr;
  /// Number of golden pairs; 0 means nothing to check.
  int count = 0;
  /// Relative tolerance: |mu - mu_ref| <= tolerance * max(1, |mu_ref|).
  double tolerance = 0.0;
};

/// Result of a golden check: `ok`, and the largest relative error found (0 without goldens,
/// +inf when some output was not finite).
struct MlpGoldenCheck {
  /// Every golden reproduced within the tolerance.
  bool ok = true;
  /// Largest relative error |mu - mu_ref| / max(1, |mu_ref|) found.
  double worst_error = 0.0;
};

/// Largest |mu_policy - mu_golden| / max(1, |mu_golden|) over all goldens (see the header
/// comment); +inf when a component is not finite.
template <class Policy>
double mlp_golden_error(const Policy& policy, const MlpGoldens& g) noexcept {
  using S = typename Policy::InputVector::Scalar;
  using std::abs;
  constexpr int kIn = Policy::kInputs;
  constexpr int kOut = Policy::kOutputs;
  double worst = 0.0;
  for (int k = 0; k < g.count; ++k) {
    typename Policy::InputVector o;
    for (int i = 0; i < kIn; ++i) o(i) = static_cast<S>(g.inputs[k * kIn + i]);
    const typename Policy::ActionVector mu = policy.mu(o);
    for (int i = 0; i < kOut; ++i) {
      const double ref = g.outputs[k * kOut + i];
      const double scale = abs(ref) > 1.0 ? abs(ref) : 1.0;
      const double e = abs(static_cast<double>(mu(i)) - ref) / scale;
      if (!std::isfinite(e)) return std::numeric_limits<double>::infinity();
      if (e > worst) worst = e;
    }
  }
  return worst;
}

/// Evaluate the goldens on a filled policy; accept() it when they reproduce, reject() it when
/// not (header comment).
template <class Policy>
MlpGoldenCheck verify_goldens(Policy& policy, const MlpGoldens& g) noexcept {
  MlpGoldenCheck c;
  c.worst_error = mlp_golden_error(policy, g);
  c.ok = c.worst_error <= g.tolerance;
  if (c.ok) {
    policy.accept();
  } else {
    policy.reject();
  }
  return c;
}

}  // namespace aeromanip
