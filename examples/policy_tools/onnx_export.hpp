#pragma once
// AEROMLP -> ONNX export of an MLP policy (Debian libonnx-dev / libprotobuf; tool code, not part
// of the header-only library). See docs/mlp.md ("ONNX").
//
// The graph is the form import_onnx_mlp accepts (onnx_import.hpp), so export then import is the
// identity on the network:
//   input  "observation"  [batch, in], float32 (float64 for a float64 file)
//   [Sub(x, mean) -> Div(., sqrt(var + eps)) -> Clip(., -clip, clip)]   the observation normaliser
//   Gemm(., W, b, transB = 1) -> Elu | Relu | Tanh   ... for every hidden layer
//   Gemm(., W, b, transB = 1)                         output layer: "mu"
//   Clip(mu, -1, 1)                                   output "action": what the controller takes
// opset 13. A bfloat16 file is written with float32 tensors holding the bfloat16 values exactly.
// Action scaling (a file's physical action range) is not part of the graph: the action output
// is the normalised action in [-1, 1], decoded by the consumer (policy/action.hpp).
#include <string>

#include "aeromanip/policy/mlp_format.hpp"

namespace policy_tools {

/// Write `d` as an ONNX model to `path`. Returns an empty string, or what went wrong.
std::string export_onnx_mlp(const aeromanip::MlpFileData& d, const std::string& path);

}  // namespace policy_tools
