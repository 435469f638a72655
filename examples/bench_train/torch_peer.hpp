#pragma once
// libtorch peer of bench_train: the same PPO minibatch update (rl_games a2c_continuous losses,
// autograd backward, clip_grad_norm_, torch::optim::Adam) and the rollout-side forward pass, in
// their own translation unit so that Torch's headers stay away from ours.
#include <memory>
#include <string>
#include <vector>

namespace bench {

/// One network: per layer W row-major [out][in] and b, sizes (in, hidden..., out).
struct NetF32 {
  std::vector<int> sizes;
  std::vector<std::vector<float>> weight, bias;
};

/// A minibatch, sample by sample (the same arrays our side uses).
struct BatchF32 {
  int n = 0, obs = 0, act = 0;
  std::vector<float> x, actions, old_mu, old_sigma, old_neglogp, old_values, advantages, returns;
};

class TorchPeer {
 public:
  TorchPeer(const NetF32& actor, const NetF32& critic, const std::vector<float>& log_std,
            const BatchF32& batch, int threads);
  ~TorchPeer();
  /// Forward, losses, backward, gradient clipping, Adam step; returns the total loss.
  double update();
  /// Rollout side: actor + critic forward (InferenceMode) on the first n observations.
  void rollout_forward(int n);
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bench
