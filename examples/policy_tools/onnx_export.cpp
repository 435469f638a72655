// AEROMLP -> ONNX export (see onnx_export.hpp).
#include "onnx_export.hpp"

#include <onnx/onnx_pb.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

namespace policy_tools {
namespace {

void set_values(onnx::TensorProto& t, const std::vector<double>& v, bool as_double) {
  if (as_double) {
    t.set_data_type(onnx::TensorProto::DOUBLE);
    for (double x : v) t.add_double_data(x);
  } else {
    t.set_data_type(onnx::TensorProto::FLOAT);
    for (double x : v) t.add_float_data(static_cast<float>(x));
  }
}

void add_tensor(onnx::GraphProto& g, const std::string& name, const std::vector<std::int64_t>& dims,
                const std::vector<double>& v, bool as_double) {
  onnx::TensorProto* t = g.add_initializer();
  t->set_name(name);
  for (auto d : dims) t->add_dims(d);
  set_values(*t, v, as_double);
}

onnx::NodeProto* add_node(onnx::GraphProto& g, const std::string& op, const std::string& name,
                          const std::vector<std::string>& in, const std::string& out) {
  onnx::NodeProto* n = g.add_node();
  n->set_op_type(op);
  n->set_name(name);
  for (const auto& s : in) n->add_input(s);
  n->add_output(out);
  return n;
}

void set_io(onnx::ValueInfoProto* v, const std::string& name, std::int64_t features,
            bool as_double) {
  v->set_name(name);
  onnx::TypeProto_Tensor* tt = v->mutable_type()->mutable_tensor_type();
  tt->set_elem_type(as_double ? onnx::TensorProto::DOUBLE : onnx::TensorProto::FLOAT);
  onnx::TensorShapeProto* s = tt->mutable_shape();
  s->add_dim()->set_dim_param("batch");
  s->add_dim()->set_dim_value(features);
}

}  // namespace

std::string export_onnx_mlp(const aeromanip::MlpFileData& d, const std::string& path) {
  GOOGLE_PROTOBUF_VERIFY_VERSION;
  const aeromanip::MlpLoadResult v = aeromanip::validate_mlp_data(d);
  if (!v.ok()) return v.message;
  const bool dbl = d.dtype == aeromanip::MlpDtype::kFloat64;
  onnx::ModelProto m;
  m.set_ir_version(7);
  m.set_producer_name("aeromanip policy_tools");
  m.set_producer_version("1");
  onnx::OperatorSetIdProto* ops = m.add_opset_import();
  ops->set_domain("");
  ops->set_version(13);
  onnx::GraphProto& g = *m.mutable_graph();
  g.set_name("aeromanip_mlp_policy");
  const std::int64_t in = d.sizes.front(), out = d.sizes.back();
  set_io(g.add_input(), "observation", in, dbl);
  std::string cur = "observation";
  if (d.has_normalization) {
    std::vector<double> denom(static_cast<std::size_t>(in));
    for (std::size_t i = 0; i < denom.size(); ++i) denom[i] = std::sqrt(d.obs_var[i] + d.norm_eps);
    add_tensor(g, "obs_mean", {in}, d.obs_mean, dbl);
    add_tensor(g, "obs_denominator", {in}, denom, dbl);
    add_tensor(g, "obs_clip_low", {}, {-d.norm_clip}, dbl);
    add_tensor(g, "obs_clip_high", {}, {d.norm_clip}, dbl);
    add_node(g, "Sub", "normalize_sub", {cur, "obs_mean"}, "obs_centered");
    add_node(g, "Div", "normalize_div", {"obs_centered", "obs_denominator"}, "obs_scaled");
    add_node(g, "Clip", "normalize_clip", {"obs_scaled", "obs_clip_low", "obs_clip_high"},
             "obs_normalized");
    cur = "obs_normalized";
  }
  const std::size_t layers = d.sizes.size() - 1;
  for (std::size_t l = 0; l < layers; ++l) {
    const std::string w = "layer" + std::to_string(l) + ".weight";
    const std::string b = "layer" + std::to_string(l) + ".bias";
    add_tensor(g, w, {d.sizes[l + 1], d.sizes[l]}, d.weights[l], dbl);  // [out][in], row-major
    add_tensor(g, b, {d.sizes[l + 1]}, d.biases[l], dbl);
    const bool last = l + 1 == layers;
    const std::string z = last ? std::string("mu") : "z" + std::to_string(l);
    onnx::NodeProto* n = add_node(g, "Gemm", "layer" + std::to_string(l), {cur, w, b}, z);
    onnx::AttributeProto* a = n->add_attribute();
    a->set_name("transB");
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(1);
    cur = z;
    if (!last && d.activation != aeromanip::Activation::kIdentity) {
      const char* op = d.activation == aeromanip::Activation::kElu    ? "Elu"
                       : d.activation == aeromanip::Activation::kRelu ? "Relu"
                                                                      : "Tanh";
      const std::string h = "h" + std::to_string(l);
      onnx::NodeProto* act = add_node(g, op, std::string("act") + std::to_string(l), {cur}, h);
      if (d.activation == aeromanip::Activation::kElu) {
        onnx::AttributeProto* al = act->add_attribute();
        al->set_name("alpha");
        al->set_type(onnx::AttributeProto::FLOAT);
        al->set_f(1.0f);
      }
      cur = h;
    }
  }
  add_tensor(g, "action_low", {}, {-1.0}, dbl);
  add_tensor(g, "action_high", {}, {1.0}, dbl);
  add_node(g, "Clip", "action_clip", {"mu", "action_low", "action_high"}, "action");
  set_io(g.add_output(), "action", out, dbl);
  std::ofstream f(path, std::ios::binary);
  if (!f || !m.SerializeToOstream(&f)) return "cannot write " + path;
  return {};
}

}  // namespace policy_tools
