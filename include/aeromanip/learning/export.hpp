#pragma once
// Export of a trained actor to the evaluator's AEROMLP weight format (policy/mlp_format.hpp):
// the weights are copied as they are (the trainer and the evaluator share the torch.nn.Linear
// layout), the observation statistics go in as float64 with rl_games' eps and clip, and golden
// vectors record the trainer's own deterministic action mu for given raw observations, so the
// loader re-checks that the evaluator reproduces the trainer. INIT / TOOL TIME ONLY: this header
// allocates and does file I/O through mlp_format.hpp; the maths lives in the other headers.

#include <Eigen/Core>
#include <string>
#include <type_traits>
#include <vector>

#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/ppo.hpp"
#include "aeromanip/learning/running_mean_std.hpp"
#include "aeromanip/policy/mlp_format.hpp"

namespace aeromanip {
namespace learning {

/// Default golden tolerance (relative to max(1, |mu|)): the evaluator and the trainer sum in
/// different orders and evaluate ELU differently, a few hundred unit round-offs apart on the
/// paper-size actor (docs/learning.md); 1e-4 in float, 1e-10 in double.
template <typename Scalar>
constexpr double default_golden_tolerance() {
  return std::is_same<Scalar, float>::value ? 1e-4 : 1e-10;
}

/// AEROMLP data of a network (params in BatchedMlp layout), optionally with its observation
/// statistics and action range. No goldens: see add_goldens().
template <typename Scalar>
MlpFileData network_file_data(const BatchedMlp<Scalar>& net, const Scalar* params,
                              const RunningMeanStd* obs_stats = nullptr,
                              const std::vector<double>* action_low = nullptr,
                              const std::vector<double>* action_high = nullptr) {
  MlpFileData d;
  d.dtype = std::is_same<Scalar, float>::value ? MlpDtype::kFloat32 : MlpDtype::kFloat64;
  d.activation = net.activation();
  d.sizes = net.sizes();
  for (int l = 0; l < net.layers(); ++l) {
    const std::size_t nw = std::size_t(net.out_size(l)) * std::size_t(net.in_size(l));
    const Scalar* w = params + net.weight_offset(l);
    const Scalar* b = params + net.bias_offset(l);
    d.weights.emplace_back(w, w + nw);
    d.biases.emplace_back(b, b + net.out_size(l));
  }
  if (obs_stats != nullptr) {
    d.has_normalization = true;
    d.norm_eps = obs_stats->eps();
    d.norm_clip = obs_stats->clip();
    d.obs_mean.assign(obs_stats->mean().data(), obs_stats->mean().data() + obs_stats->size());
    d.obs_var.assign(obs_stats->var().data(), obs_stats->var().data() + obs_stats->size());
  }
  if (action_low != nullptr && action_high != nullptr) {
    d.has_action_scaling = true;
    d.action_low = *action_low;
    d.action_high = *action_high;
  }
  return d;
}

/// The trainer's actor (with its observation statistics when it normalises inputs) and, for
/// each column of `golden_obs` (raw observations, O x n, n <= 256 and <= the minibatch size),
/// the trainer's deterministic action mu as a golden vector.
template <typename Scalar>
MlpFileData export_actor(PpoTrainer<Scalar>& trainer, const BatchMatrix<Scalar>& golden_obs,
                         double golden_tolerance = default_golden_tolerance<Scalar>(),
                         const std::vector<double>* action_low = nullptr,
                         const std::vector<double>* action_high = nullptr) {
  MlpFileData d = network_file_data(
      trainer.actor(), trainer.actor_parameters(),
      trainer.config().normalize_input ? &trainer.observation_statistics() : nullptr, action_low,
      action_high);
  BatchMatrix<Scalar> mu;
  trainer.deterministic_action(golden_obs, mu);
  d.golden_tolerance = golden_tolerance;
  for (Eigen::Index j = 0; j < golden_obs.cols(); ++j) {
    std::vector<double> in(std::size_t(golden_obs.rows())), out(std::size_t(mu.rows()));
    for (Eigen::Index i = 0; i < golden_obs.rows(); ++i) in[std::size_t(i)] = golden_obs(i, j);
    for (Eigen::Index i = 0; i < mu.rows(); ++i) out[std::size_t(i)] = mu(i, j);
    d.golden_inputs.push_back(std::move(in));
    d.golden_outputs.push_back(std::move(out));
  }
  return d;
}

}  // namespace learning
}  // namespace aeromanip
