#pragma once
// In-memory contents of an AEROMLP weight file (MlpFileData) and its validation: the structural
// and numerical consistency the writer requires and the parser guarantees. INIT TIME ONLY
// (std::vector, std::string).

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/policy/mlp_load_error.hpp"

namespace aeromanip {

/// Storage type of the weights in a file.
enum class MlpDtype : std::uint32_t { kFloat32 = 1, kFloat64 = 2, kBfloat16 = 3 };

/// The dtype's name: "float32", "float64" or "bfloat16".
inline const char* to_string(MlpDtype t) noexcept {
  return t == MlpDtype::kFloat32 ? "float32" : (t == MlpDtype::kFloat64 ? "float64" : "bfloat16");
}

/// Everything a file holds, in double (exact for float32 weights).
struct MlpFileData {
  /// How the file stores the weights and biases (the values here are always double).
  MlpDtype dtype = MlpDtype::kFloat32;
  /// Activation of every hidden layer.
  Activation activation = Activation::kElu;
  std::vector<int> sizes;                    ///< input, hidden..., output
  std::vector<std::vector<double>> weights;  ///< per layer, row-major [out][in]
  std::vector<std::vector<double>> biases;   ///< per layer, [out]
  /// The file carries observation statistics (obs_mean, obs_var).
  bool has_normalization = false;
  /// eps of the normaliser's sqrt(var + eps); > 0 when has_normalization.
  double norm_eps = 1e-5;
  /// Symmetric clamp of the normalised observation; > 0 when has_normalization.
  double norm_clip = 5.0;
  /// Observation mean and variance (trainer statistics, float64); variances >= 0.
  std::vector<double> obs_mean, obs_var;  ///< [in] each, iff has_normalization
  /// The file carries action ranges (action_low, action_high).
  bool has_action_scaling = false;
  /// Physical value of raw -1 and +1 per output, low <= high.
  std::vector<double> action_low, action_high;  ///< [out] each, iff has_action_scaling
  /// Relative tolerance of the golden check (policy/mlp_golden.hpp), >= 0.
  double golden_tolerance = 0.0;
  std::vector<std::vector<double>> golden_inputs;   ///< raw observations [in]
  std::vector<std::vector<double>> golden_outputs;  ///< mu [out]
};

namespace detail {

inline bool all_finite_values(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace detail

/// Structural and numerical consistency of in-memory data (what the writer requires and the
/// parser guarantees).
inline MlpLoadResult validate_mlp_data(const MlpFileData& d) {
  using detail::mlp_fail;
  if (d.dtype != MlpDtype::kFloat32 && d.dtype != MlpDtype::kFloat64 &&
      d.dtype != MlpDtype::kBfloat16) {
    return mlp_fail(MlpLoadError::kBadHeader,
                    "dtype must be 1 (float32), 2 (float64) or 3 (bfloat16)");
  }
  if (std::uint32_t(d.activation) > 3u) {
    return mlp_fail(MlpLoadError::kBadHeader, "activation must be 0..3");
  }
  if (d.sizes.size() < 2 || d.sizes.size() > 16) {
    return mlp_fail(MlpLoadError::kBadHeader, "need 2..16 layer sizes");
  }
  for (int s : d.sizes) {
    if (s < 1 || s > 65536) return mlp_fail(MlpLoadError::kBadHeader, "layer size out of range");
  }
  const std::size_t layers = d.sizes.size() - 1;
  const std::size_t in = std::size_t(d.sizes.front());
  const std::size_t out = std::size_t(d.sizes.back());
  if (d.weights.size() != layers || d.biases.size() != layers) {
    return mlp_fail(MlpLoadError::kShapeMismatch, "weights/biases per layer missing");
  }
  for (std::size_t l = 0; l < layers; ++l) {
    const std::size_t r = std::size_t(d.sizes[l + 1]), c = std::size_t(d.sizes[l]);
    if (d.weights[l].size() != r * c || d.biases[l].size() != r) {
      return mlp_fail(MlpLoadError::kShapeMismatch,
                      "layer " + std::to_string(l) + " has the wrong number of parameters");
    }
    if (!detail::all_finite_values(d.weights[l]) || !detail::all_finite_values(d.biases[l])) {
      return mlp_fail(MlpLoadError::kNonFinite, "layer " + std::to_string(l));
    }
  }
  if (!std::isfinite(d.norm_eps) || !std::isfinite(d.norm_clip)) {
    return mlp_fail(MlpLoadError::kNonFinite, "normalisation eps/clip");
  }
  if (d.has_normalization) {
    if (d.obs_mean.size() != in || d.obs_var.size() != in) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "normalisation statistics size");
    }
    if (!detail::all_finite_values(d.obs_mean) || !detail::all_finite_values(d.obs_var)) {
      return mlp_fail(MlpLoadError::kNonFinite, "normalisation statistics");
    }
    for (double v : d.obs_var) {
      if (v < 0.0) return mlp_fail(MlpLoadError::kInvalidStatistics, "negative variance");
    }
    if (!(d.norm_eps > 0.0) || !(d.norm_clip > 0.0)) {
      return mlp_fail(MlpLoadError::kInvalidStatistics, "eps and clip must be positive");
    }
  }
  if (d.has_action_scaling) {
    if (d.action_low.size() != out || d.action_high.size() != out) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "action scaling size");
    }
    if (!detail::all_finite_values(d.action_low) || !detail::all_finite_values(d.action_high)) {
      return mlp_fail(MlpLoadError::kNonFinite, "action scaling");
    }
    for (std::size_t i = 0; i < out; ++i) {
      if (d.action_low[i] > d.action_high[i]) {
        return mlp_fail(MlpLoadError::kInvalidStatistics, "action low > high");
      }
    }
  }
  if (!std::isfinite(d.golden_tolerance)) {
    return mlp_fail(MlpLoadError::kNonFinite, "golden tolerance");
  }
  if (d.golden_tolerance < 0.0) {
    return mlp_fail(MlpLoadError::kInvalidStatistics, "negative golden tolerance");
  }
  if (d.golden_inputs.size() != d.golden_outputs.size() || d.golden_inputs.size() > 256) {
    return mlp_fail(MlpLoadError::kBadHeader, "golden count");
  }
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    if (d.golden_inputs[g].size() != in || d.golden_outputs[g].size() != out) {
      return mlp_fail(MlpLoadError::kShapeMismatch, "golden vector size");
    }
    if (!detail::all_finite_values(d.golden_inputs[g]) ||
        !detail::all_finite_values(d.golden_outputs[g])) {
      return mlp_fail(MlpLoadError::kNonFinite, "golden vector " + std::to_string(g));
    }
  }
  return {};
}

/// The same network with weights and biases rounded to bfloat16 (dtype kBfloat16; round to
/// nearest even from float32, as MlpBf16 stores them). Statistics, ranges and goldens are copied
/// unchanged: the goldens describe the unrounded network, so a producer re-evaluates them on the
/// rounded weights before writing (policy_tools to-bf16 does, in double precision).
inline MlpFileData to_bfloat16_weights(const MlpFileData& d) {
  MlpFileData r = d;
  r.dtype = MlpDtype::kBfloat16;
  for (auto* layers : {&r.weights, &r.biases}) {
    for (auto& v : *layers) {
      for (double& x : v) x = double(bfloat16_to_float(bfloat16_from_float(float(x))));
    }
  }
  return r;
}

}  // namespace aeromanip
