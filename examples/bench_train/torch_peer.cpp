// libtorch peer of bench_train (see torch_peer.hpp).
#include "torch_peer.hpp"

#include <torch/torch.h>

#include <cmath>

namespace bench {

namespace {
constexpr double kEClip = 0.1, kCriticCoef = 2.0, kEntropyCoef = 0.0, kBoundsCoef = 1e-4;
constexpr double kSoftBound = 1.1, kGradNorm = 1.0;

torch::nn::Sequential make_net(const NetF32& net) {
  torch::nn::Sequential seq;
  torch::NoGradGuard ng;
  for (std::size_t l = 0; l + 1 < net.sizes.size(); ++l) {
    torch::nn::Linear lin(net.sizes[l], net.sizes[l + 1]);
    lin->weight.copy_(torch::from_blob(const_cast<float*>(net.weight[l].data()),
                                       {net.sizes[l + 1], net.sizes[l]}));
    lin->bias.copy_(torch::from_blob(const_cast<float*>(net.bias[l].data()), {net.sizes[l + 1]}));
    seq->push_back(lin);
    if (l + 2 < net.sizes.size()) seq->push_back(torch::nn::ELU());
  }
  return seq;
}

torch::Tensor from(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape).clone();
}
}  // namespace

struct TorchPeer::Impl {
  torch::nn::Sequential actor{nullptr}, critic{nullptr};
  torch::Tensor log_std;
  std::unique_ptr<torch::optim::Adam> opt;
  std::vector<torch::Tensor> params;
  torch::Tensor x, actions, old_mu, old_sigma, old_nlp, old_v, adv, ret;
  int A = 0;
};

TorchPeer::TorchPeer(const NetF32& actor, const NetF32& critic, const std::vector<float>& log_std,
                     const BatchF32& b, int threads)
    : impl_(new Impl) {
  torch::set_num_threads(threads);
  auto& m = *impl_;
  m.actor = make_net(actor);
  m.critic = make_net(critic);
  m.log_std = from(log_std, {int64_t(log_std.size())}).requires_grad_(true);
  for (auto& p : m.actor->parameters()) m.params.push_back(p);
  m.params.push_back(m.log_std);
  for (auto& p : m.critic->parameters()) m.params.push_back(p);
  m.opt.reset(new torch::optim::Adam(m.params, torch::optim::AdamOptions(1e-4).eps(1e-8)));
  m.A = b.act;
  m.x = from(b.x, {b.n, b.obs});
  m.actions = from(b.actions, {b.n, b.act});
  m.old_mu = from(b.old_mu, {b.n, b.act});
  m.old_sigma = from(b.old_sigma, {b.n, b.act});
  m.old_nlp = from(b.old_neglogp, {b.n});
  m.old_v = from(b.old_values, {b.n});
  m.adv = from(b.advantages, {b.n});
  m.ret = from(b.returns, {b.n});
}

TorchPeer::~TorchPeer() = default;

double TorchPeer::update() {
  auto& m = *impl_;
  const torch::Tensor mu = m.actor->forward(m.x);
  const torch::Tensor v = m.critic->forward(m.x).squeeze(1);
  const torch::Tensor logstd = mu * 0 + m.log_std;
  const torch::Tensor sigma = torch::exp(logstd);
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  const torch::Tensor nlp =
      0.5 * ((m.actions - mu) / sigma).pow(2).sum(-1) + half_log_2pi * m.A + logstd.sum(-1);
  const torch::Tensor ratio = torch::exp(m.old_nlp - nlp);
  const torch::Tensor a_loss =
      torch::max(-(m.adv * ratio), -(m.adv * torch::clamp(ratio, 1.0 - kEClip, 1.0 + kEClip)))
          .mean();
  const torch::Tensor v_c = m.old_v + (v - m.old_v).clamp(-kEClip, kEClip);
  const torch::Tensor c_loss = torch::max((v - m.ret).pow(2), (v_c - m.ret).pow(2)).mean();
  const torch::Tensor entropy = (0.5 + half_log_2pi + logstd).sum(-1).mean();
  const torch::Tensor b_loss = (torch::clamp_min(mu - kSoftBound, 0.0).pow(2) +
                                torch::clamp_max(mu + kSoftBound, 0.0).pow(2))
                                   .sum(-1)
                                   .mean();
  const torch::Tensor loss =
      a_loss + 0.5 * kCriticCoef * c_loss - kEntropyCoef * entropy + kBoundsCoef * b_loss;
  m.opt->zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_norm_(m.params, kGradNorm);
  m.opt->step();
  {
    torch::NoGradGuard ng;  // rl_games policy_kl for the schedule
    const torch::Tensor s0 = sigma.detach(), mu0 = mu.detach();
    const torch::Tensor kl =
        (torch::log(m.old_sigma / s0 + 1e-5) +
         (s0.pow(2) + (m.old_mu - mu0).pow(2)) / (2.0 * (m.old_sigma.pow(2) + 1e-5)) - 0.5)
            .sum(-1)
            .mean();
    return loss.item<double>() + 0.0 * kl.item<double>();
  }
}

void TorchPeer::rollout_forward(int n) {
  auto& m = *impl_;
  c10::InferenceMode guard;
  const torch::Tensor x = m.x.narrow(0, 0, n);
  const torch::Tensor mu = m.actor->forward(x);
  const torch::Tensor v = m.critic->forward(x);
  const torch::Tensor a = mu + torch::exp(m.log_std) * torch::randn_like(mu);
  (void)v.data_ptr<float>();
  (void)a.data_ptr<float>();
}

std::string TorchPeer::description() const {
  return std::string("libtorch ") + TORCH_VERSION + ", " +
         std::to_string(torch::get_num_threads()) + " threads";
}

}  // namespace bench
