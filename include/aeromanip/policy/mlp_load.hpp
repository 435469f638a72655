#pragma once
// Loading parsed AEROMLP data into a static-size MLP policy (MlpPolicy<Scalar, Act, Sizes...>):
// dtype, activation and shape checks, then the golden check of policy/mlp_golden.hpp. INIT TIME
// ONLY (std::string, std::vector).
//
// Failure behaviour: a file that does not match the evaluator (dtype, shape, activation, invalid
// data) is refused before anything is written and the policy is left as it was. A matching file
// is copied in and its goldens re-evaluated; when they do not reproduce the policy is rejected
// (MlpPolicy::reject(): zero network, update() returns the centre of the action range with
// valid = false) and the result is kGoldenMismatch. The generated headers of
// policy/mlp_header_export.hpp behave the same way through the same verify_goldens().

#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "aeromanip/policy/mlp_file_data.hpp"
#include "aeromanip/policy/mlp_file_io.hpp"
#include "aeromanip/policy/mlp_golden.hpp"
#include "aeromanip/policy/mlp_load_error.hpp"

namespace aeromanip {

namespace detail {
/// The file's goldens flattened into the contiguous layout of MlpGoldens.
struct MlpGoldenStorage {
  std::vector<double> inputs, outputs;
  MlpGoldens view(const MlpFileData& d) const noexcept {
    return {inputs.data(), outputs.data(), int(d.golden_inputs.size()), d.golden_tolerance};
  }
};
inline MlpGoldenStorage mlp_golden_storage(const MlpFileData& d) {
  MlpGoldenStorage s;
  for (std::size_t g = 0; g < d.golden_inputs.size(); ++g) {
    s.inputs.insert(s.inputs.end(), d.golden_inputs[g].begin(), d.golden_inputs[g].end());
    s.outputs.insert(s.outputs.end(), d.golden_outputs[g].begin(), d.golden_outputs[g].end());
  }
  return s;
}
}  // namespace detail

/// Largest |mu_policy - mu_golden| / max(1, |mu_golden|) over the file's goldens (0 when none),
/// computed by mlp_golden_error(). The data must match the policy's shape.
template <class Policy>
double golden_error(const MlpFileData& d, const Policy& policy) {
  const detail::MlpGoldenStorage g = detail::mlp_golden_storage(d);
  return mlp_golden_error(policy, g.view(d));
}

/// Copy parsed data into a static-size policy after checking dtype, activation and shape, then
/// run the golden check (see the header comment for what each failure leaves behind).
template <class Policy>
MlpLoadResult load_policy(const MlpFileData& d, Policy& policy) {
  using detail::mlp_fail;
  using S = typename Policy::InputVector::Scalar;
  using Net = typename Policy::Network;
  MlpLoadResult v = validate_mlp_data(d);
  if (!v.ok()) return v;
  const MlpDtype want =
      std::is_same<typename Net::weight_tag, Bfloat16Weights>::value
          ? MlpDtype::kBfloat16
          : (std::is_same<S, float>::value ? MlpDtype::kFloat32 : MlpDtype::kFloat64);
  if (d.dtype != want) {
    return mlp_fail(MlpLoadError::kDtypeMismatch, std::string("file is ") + to_string(d.dtype) +
                                                      ", evaluator is " + to_string(want));
  }
  const std::vector<int> expect(Net::kSizes.begin(), Net::kSizes.end());
  if (d.sizes != expect) {
    return mlp_fail(MlpLoadError::kShapeMismatch, "file has " + detail::mlp_sizes_string(d.sizes) +
                                                      ", evaluator expects " +
                                                      detail::mlp_sizes_string(expect));
  }
  if (d.activation != Net::kActivation) {
    return mlp_fail(MlpLoadError::kActivationMismatch,
                    "file has " + std::to_string(std::uint32_t(d.activation)) + ", evaluator " +
                        std::to_string(std::uint32_t(Net::kActivation)));
  }
  for (int l = 0; l < Net::kLayers; ++l) {
    std::vector<S> w(d.weights[std::size_t(l)].size()), b(d.biases[std::size_t(l)].size());
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<S>(d.weights[std::size_t(l)][i]);
    for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<S>(d.biases[std::size_t(l)][i]);
    policy.network().set_layer(l, w.data(), b.data());
  }
  if (d.has_normalization) {
    if (!policy.normalizer().set(d.obs_mean.data(), d.obs_var.data(), d.norm_eps, d.norm_clip)) {
      policy.reject();
      return mlp_fail(MlpLoadError::kInvalidStatistics,
                      "normalisation statistics not representable in the evaluator's scalar");
    }
  } else {
    policy.normalizer().set_identity();
  }
  if (d.has_action_scaling) {
    if (!policy.scaling().set(d.action_low.data(), d.action_high.data())) {
      policy.reject();
      return mlp_fail(MlpLoadError::kInvalidStatistics,
                      "action range not representable in the evaluator's scalar");
    }
  } else {
    policy.scaling().set_identity();
  }
  policy.reset();
  const detail::MlpGoldenStorage goldens = detail::mlp_golden_storage(d);
  const MlpGoldenCheck check = verify_goldens(policy, goldens.view(d));
  if (!check.ok) {
    char buf[128];
    std::snprintf(buf, sizeof(buf), "relative error %.3g exceeds tolerance %.3g", check.worst_error,
                  d.golden_tolerance);
    return mlp_fail(MlpLoadError::kGoldenMismatch, buf);
  }
  return {};
}

/// Read, parse and load a file into a policy (see load_policy).
template <class Policy>
MlpLoadResult load_policy_file(const std::string& path, Policy& policy) {
  MlpFileData d;
  MlpLoadResult r = read_mlp_file(path, d);
  if (!r.ok()) return r;
  r = load_policy(d, policy);
  if (!r.ok()) r.message += " (" + path + ")";
  return r;
}

}  // namespace aeromanip
