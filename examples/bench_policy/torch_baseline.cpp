// libtorch baselines (see torch_baseline.hpp). Compiled only when find_package(Torch) succeeds.
#include "torch_baseline.hpp"

#include <torch/torch.h>

#include <cstring>

namespace bench {

struct TorchActor::Impl {
  torch::nn::Sequential seq;
  std::vector<torch::Tensor> w, b, act;
  torch::Tensor input;
  int n_in = 0, n_out = 0;
};

TorchActor::TorchActor(const std::vector<LayerF32>& layers) : impl_(new Impl) {
  torch::set_num_threads(1);
  c10::InferenceMode guard;
  auto& m = *impl_;
  m.n_in = layers.front().in;
  m.n_out = layers.back().out;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const LayerF32& L = layers[l];
    torch::nn::Linear lin(L.in, L.out);
    {
      torch::NoGradGuard ng;
      lin->weight.copy_(torch::from_blob(const_cast<float*>(L.weight.data()), {L.out, L.in}));
      lin->bias.copy_(torch::from_blob(const_cast<float*>(L.bias.data()), {L.out}));
    }
    m.seq->push_back(lin);
    if (l + 1 < layers.size()) m.seq->push_back(torch::nn::ELU());
    m.w.push_back(lin->weight.detach().clone());
    m.b.push_back(lin->bias.detach().clone().unsqueeze(0));
    m.act.push_back(torch::empty({1, L.out}));
  }
  m.seq->eval();
  m.input = torch::empty({1, m.n_in});
}

TorchActor::~TorchActor() = default;

void TorchActor::forward_sequential(const float* x, float* y) {
  c10::InferenceMode guard;
  auto& m = *impl_;
  std::memcpy(m.input.data_ptr<float>(), x, sizeof(float) * std::size_t(m.n_in));
  torch::Tensor out = m.seq->forward(m.input);
  std::memcpy(y, out.data_ptr<float>(), sizeof(float) * std::size_t(m.n_out));
}

void TorchActor::forward_addmm(const float* x, float* y) {
  c10::InferenceMode guard;
  auto& m = *impl_;
  std::memcpy(m.input.data_ptr<float>(), x, sizeof(float) * std::size_t(m.n_in));
  const torch::Tensor* cur = &m.input;
  for (std::size_t l = 0; l < m.w.size(); ++l) {
    at::addmm_out(m.act[l], m.b[l], *cur, m.w[l].t());
    if (l + 1 < m.w.size()) at::elu_(m.act[l]);
    cur = &m.act[l];
  }
  std::memcpy(y, cur->data_ptr<float>(), sizeof(float) * std::size_t(m.n_out));
}

std::string TorchActor::description() const {
  return std::string("libtorch ") + TORCH_VERSION + ", intra-op threads " +
         std::to_string(torch::get_num_threads());
}

}  // namespace bench
