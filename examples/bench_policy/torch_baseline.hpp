#pragma once
// libtorch baselines for bench_policy, behind a torch-free interface so that only
// torch_baseline.cpp pays for the torch headers.
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace bench {

/// One dense layer in PyTorch order: weight row-major [out][in], bias [out].
struct LayerF32 {
  int in = 0, out = 0;
  std::vector<float> weight, bias;
};

class TorchActor {
 public:
  /// ELU between layers, linear output. Uses 1 intra-op thread and InferenceMode.
  explicit TorchActor(const std::vector<LayerF32>& layers);
  ~TorchActor();
  /// nn::Sequential forward on a [1, in] tensor; copies the result into y.
  void forward_sequential(const float* x, float* y);
  /// Same network as chained at::addmm_out / elu_ into preallocated tensors (libtorch's floor).
  void forward_addmm(const float* x, float* y);
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace bench
