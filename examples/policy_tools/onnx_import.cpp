// ONNX -> AEROMLP import (see onnx_import.hpp).
#include "onnx_import.hpp"

#include <onnx/onnx_pb.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <vector>

namespace policy_tools {
namespace {

using aeromanip::MlpLoadError;
using aeromanip::MlpLoadResult;

MlpLoadResult fail(MlpLoadError e, const std::string& what) {
  return {e, std::string(aeromanip::to_string(e)) + ": " + what};
}

struct Tensor {
  std::vector<std::int64_t> dims;
  std::vector<double> values;
  bool is_double = false;
};

bool to_tensor(const onnx::TensorProto& t, Tensor& out) {
  out.dims.assign(t.dims().begin(), t.dims().end());
  // Negative dimensions, or a product that wraps around, would let a tiny tensor claim a huge
  // shape (and the layer copy below index past its data): refused. 2^31 elements is far beyond
  // any policy layer.
  constexpr std::size_t kMaxElements = std::size_t(1) << 31;
  std::size_t n = 1;
  for (auto d : out.dims) {
    if (d < 0 || (d > 0 && n > kMaxElements / std::size_t(d))) return false;
    n *= std::size_t(d);
  }
  out.values.clear();
  if (t.data_type() == onnx::TensorProto::FLOAT) {
    if (!t.raw_data().empty()) {
      if (t.raw_data().size() != 4 * n) return false;
      std::vector<float> f(n);
      std::memcpy(f.data(), t.raw_data().data(), 4 * n);
      out.values.assign(f.begin(), f.end());
    } else {
      out.values.assign(t.float_data().begin(), t.float_data().end());
    }
  } else if (t.data_type() == onnx::TensorProto::DOUBLE) {
    out.is_double = true;
    if (!t.raw_data().empty()) {
      if (t.raw_data().size() != 8 * n) return false;
      out.values.resize(n);
      std::memcpy(out.values.data(), t.raw_data().data(), 8 * n);
    } else {
      out.values.assign(t.double_data().begin(), t.double_data().end());
    }
  } else {
    return false;
  }
  return out.values.size() == n;
}

float attr_f(const onnx::NodeProto& n, const std::string& name, float dflt) {
  for (const auto& a : n.attribute()) {
    if (a.name() == name) return a.f();
  }
  return dflt;
}
std::int64_t attr_i(const onnx::NodeProto& n, const std::string& name, std::int64_t dflt) {
  for (const auto& a : n.attribute()) {
    if (a.name() == name) return a.i();
  }
  return dflt;
}

}  // namespace

MlpLoadResult import_onnx_mlp(const std::string& path, aeromanip::MlpFileData& out) {
  GOOGLE_PROTOBUF_VERIFY_VERSION;
  std::ifstream f(path, std::ios::binary);
  if (!f) return fail(MlpLoadError::kCannotOpen, path);
  onnx::ModelProto model;
  if (!model.ParseFromIstream(&f))
    return fail(MlpLoadError::kBadHeader, "not an ONNX model: " + path);
  const onnx::GraphProto& g = model.graph();

  std::map<std::string, Tensor> consts;
  for (const auto& t : g.initializer()) {
    Tensor x;
    if (!to_tensor(t, x))
      return fail(MlpLoadError::kBadHeader, "unsupported initializer " + t.name());
    consts[t.name()] = x;
  }
  std::vector<std::string> inputs;
  for (const auto& vi : g.input()) {
    if (!consts.count(vi.name())) inputs.push_back(vi.name());
  }
  if (inputs.size() != 1 || g.output_size() != 1) {
    return fail(MlpLoadError::kBadHeader, "need exactly one graph input and one output");
  }

  out = aeromanip::MlpFileData{};
  std::string cur = inputs[0];
  std::vector<double> mean, denom;
  double clip = 0.0;
  bool in_layers = false, pending_add = false, have_act = false, act_after_last = false;
  aeromanip::Activation act = aeromanip::Activation::kIdentity;
  bool any_double = false;
  const auto get = [&consts](const std::string& name) -> const Tensor* {
    auto it = consts.find(name);
    return it == consts.end() ? nullptr : &it->second;
  };

  for (const auto& n : g.node()) {
    const std::string& op = n.op_type();
    if (n.output_size() < 1) {
      return fail(MlpLoadError::kBadHeader, "node " + n.name() + " (" + op + ") has no output");
    }
    if (op == "Constant") {
      for (const auto& a : n.attribute()) {
        if (a.name() == "value") {
          Tensor x;
          if (!to_tensor(a.t(), x)) return fail(MlpLoadError::kBadHeader, "unsupported Constant");
          consts[n.output(0)] = x;
        }
      }
      continue;
    }
    if (n.input_size() < 1 || n.input(0) != cur) {
      return fail(MlpLoadError::kBadHeader, "node " + n.name() + " (" + op +
                                                ") does not continue the chain: not a plain MLP");
    }
    const Tensor* c1 = n.input_size() > 1 ? get(n.input(1)) : nullptr;
    if (op == "Sub" && !in_layers && c1) {
      mean = c1->values;
    } else if (op == "Div" && !in_layers && c1) {
      denom = c1->values;
    } else if (op == "Mul" && !in_layers && c1) {
      denom.clear();
      for (double v : c1->values) denom.push_back(1.0 / v);
    } else if (op == "Clip") {
      const Tensor* lo = n.input_size() > 1 ? get(n.input(1)) : nullptr;
      const Tensor* hi = n.input_size() > 2 ? get(n.input(2)) : nullptr;
      if (!lo || !hi || lo->values.size() != 1 || hi->values.size() != 1 ||
          lo->values[0] != -hi->values[0]) {
        return fail(MlpLoadError::kBadHeader, "Clip needs constant symmetric bounds");
      }
      if (!in_layers) {
        clip = hi->values[0];
      } else if (hi->values[0] != 1.0) {
        return fail(MlpLoadError::kBadHeader, "only Clip(-1, 1) may follow the last layer");
      }
    } else if (op == "Gemm" || op == "MatMul") {
      if (pending_add) return fail(MlpLoadError::kBadHeader, "MatMul without Add");
      if (in_layers && !act_after_last && out.weights.size() > 0) {
        return fail(MlpLoadError::kBadHeader, "two layers without an activation between them");
      }
      const Tensor* w = c1;
      if (!w || w->dims.size() != 2) return fail(MlpLoadError::kBadHeader, "layer weight not 2-D");
      const bool trans_b = op == "Gemm" && attr_i(n, "transB", 0) == 1;
      if (op == "Gemm" && (attr_f(n, "alpha", 1.0f) != 1.0f || attr_f(n, "beta", 1.0f) != 1.0f ||
                           attr_i(n, "transA", 0) != 0)) {
        return fail(MlpLoadError::kBadHeader, "Gemm with alpha/beta != 1 or transA");
      }
      const std::size_t rows = std::size_t(trans_b ? w->dims[0] : w->dims[1]);
      const std::size_t cols = std::size_t(trans_b ? w->dims[1] : w->dims[0]);
      std::vector<double> wr(rows * cols);  // row-major [out][in]
      for (std::size_t r = 0; r < rows; ++r) {
        for (std::size_t c = 0; c < cols; ++c) {
          wr[r * cols + c] = trans_b ? w->values[r * cols + c] : w->values[c * rows + r];
        }
      }
      if (out.sizes.empty()) out.sizes.push_back(int(cols));
      if (out.sizes.back() != int(cols)) return fail(MlpLoadError::kShapeMismatch, "layer chain");
      out.sizes.push_back(int(rows));
      out.weights.push_back(wr);
      any_double = any_double || w->is_double;
      if (op == "Gemm") {
        const Tensor* b = n.input_size() > 2 ? get(n.input(2)) : nullptr;
        out.biases.push_back(b ? b->values : std::vector<double>(rows, 0.0));
        if (b && b->values.size() != rows) return fail(MlpLoadError::kShapeMismatch, "bias");
      } else {
        pending_add = true;
      }
      in_layers = true;
      act_after_last = false;
    } else if (op == "Add" && pending_add && c1) {
      if (c1->values.size() != std::size_t(out.sizes.back())) {
        return fail(MlpLoadError::kShapeMismatch, "bias");
      }
      out.biases.push_back(c1->values);
      pending_add = false;
    } else if ((op == "Elu" || op == "Relu" || op == "Tanh") && in_layers && !pending_add) {
      aeromanip::Activation a = op == "Elu"    ? aeromanip::Activation::kElu
                                : op == "Relu" ? aeromanip::Activation::kRelu
                                               : aeromanip::Activation::kTanh;
      if (op == "Elu" && attr_f(n, "alpha", 1.0f) != 1.0f) {
        return fail(MlpLoadError::kBadHeader, "Elu alpha != 1");
      }
      if (have_act && a != act) return fail(MlpLoadError::kBadHeader, "mixed activations");
      act = a;
      have_act = true;
      act_after_last = true;
    } else {
      return fail(MlpLoadError::kBadHeader, "unsupported node " + op);
    }
    cur = n.output(0);
  }
  if (pending_add) return fail(MlpLoadError::kBadHeader, "MatMul without Add at the end");
  if (out.weights.empty()) return fail(MlpLoadError::kBadHeader, "no layers");
  if (act_after_last) return fail(MlpLoadError::kBadHeader, "activation after the output layer");
  if (cur != g.output(0).name()) return fail(MlpLoadError::kBadHeader, "graph output not reached");
  out.activation = have_act ? act : aeromanip::Activation::kIdentity;
  out.dtype = any_double ? aeromanip::MlpDtype::kFloat64 : aeromanip::MlpDtype::kFloat32;
  const std::size_t in = std::size_t(out.sizes.front());
  if (!mean.empty() || !denom.empty() || clip > 0.0) {
    if (mean.empty()) mean.assign(in, 0.0);
    if (denom.empty()) denom.assign(in, 1.0);
    if (mean.size() == 1) mean.assign(in, mean[0]);
    if (denom.size() == 1) denom.assign(in, denom[0]);
    if (mean.size() != in || denom.size() != in) {
      return fail(MlpLoadError::kShapeMismatch, "normalisation constants");
    }
    out.has_normalization = true;
    out.norm_eps = 1e-5;
    out.norm_clip = clip > 0.0 ? clip : 1e30;
    out.obs_mean = mean;
    out.obs_var.resize(in);
    for (std::size_t i = 0; i < in; ++i) {
      out.obs_var[i] = std::max(0.0, denom[i] * denom[i] - out.norm_eps);
    }
  }
  return aeromanip::validate_mlp_data(out);
}

}  // namespace policy_tools
