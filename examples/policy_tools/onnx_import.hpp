#pragma once
// ONNX -> AEROMLP import for MLP policies (Debian libonnx-dev / libprotobuf; init-time tool code,
// not part of the header-only library). See docs/mlp.md.
//
// Accepted graphs (one input, one output, nodes in ONNX's topological order), as torch.onnx
// writes them for an nn.Sequential actor, optionally preceded by the rl_games normaliser:
//   [Sub(x, mean)] [Div(., denom) | Mul(., 1/denom)] [Clip(., -c, c)]      normalisation
//   (Gemm(., W, b) | MatMul(., W) Add(., b)) [Elu | Relu | Tanh]  ...       layers
//   [Clip(., -1, 1)]                                                       ignored: MlpPolicy
//   clamps
// Gemm needs alpha = beta = 1 (transB 0 or 1); Elu needs alpha = 1; every hidden layer must use
// the same activation and the last layer none. Constants come from initializers or Constant
// nodes, float32 or float64 (raw_data or typed fields). The normaliser's variance is recovered
// as denom^2 - eps (eps = 1e-5) since torch.onnx folds sqrt(var + eps) into one constant; the
// loader's sqrt(var + eps) then reproduces denom to within one rounding.
#include <string>

#include "aeromanip/policy/mlp_format.hpp"

namespace policy_tools {

/// Parse `path` into `out` (dtype from the weights, no goldens, no action scaling).
aeromanip::MlpLoadResult import_onnx_mlp(const std::string& path, aeromanip::MlpFileData& out);

}  // namespace policy_tools
