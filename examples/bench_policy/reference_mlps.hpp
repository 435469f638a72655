#pragma once
// The reference implementations bench_policy times beside aeromanip::Mlp, all computing the paper
// actor 33-512-256-128-10 (ELU) from the same weights: a naive loop, Eigen with dynamic matrices,
// Eigen fixed-size (Map over aligned storage). The libtorch baselines are in torch_baseline.hpp.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "aeromanip/policy/mlp.hpp"

namespace bench {

constexpr int kSizes[] = {33, 512, 256, 128, 10};
constexpr int kLayers = 4;

struct Weights {
  std::vector<std::vector<float>> w, b;  // PyTorch order
};

Weights random_weights(const int* sizes = kSizes, int layers = kLayers) {
  std::mt19937 g(20261214u);
  Weights W;
  for (int l = 0; l < layers; ++l) {
    const int in = sizes[l], out = sizes[l + 1];
    const float bound = 1.0f / std::sqrt(float(in));  // torch.nn.Linear default init range
    std::uniform_real_distribution<float> d(-bound, bound);
    std::vector<float> w(std::size_t(in) * std::size_t(out));
    std::vector<float> b(static_cast<std::size_t>(out));
    for (auto& x : w) x = d(g);
    for (auto& x : b) x = d(g);
    W.w.push_back(std::move(w));
    W.b.push_back(std::move(b));
  }
  return W;
}

using OursF = aeromanip::Mlp<float, aeromanip::Activation::kElu, 33, 512, 256, 128, 10>;
// A smaller actor (33-128-128-64-10), the size a flight-controller MCU can hold, reported in a
// second table.
constexpr int kSmallSizes[] = {33, 128, 128, 64, 10};
using OursSmall = aeromanip::Mlp<float, aeromanip::Activation::kElu, 33, 128, 128, 64, 10>;
using OursD = aeromanip::Mlp<double, aeromanip::Activation::kElu, 33, 512, 256, 128, 10>;
// bfloat16 weights, float accumulation: half the bytes to stream.
using OursBf16 = aeromanip::MlpBf16<aeromanip::Activation::kElu, 33, 512, 256, 128, 10>;

struct Naive {
  const Weights* W;
  std::vector<float> a, b;
  void forward(const float* x, float* y) {
    a.assign(x, x + 33);
    for (int l = 0; l < kLayers; ++l) {
      const int in = kSizes[l], out = kSizes[l + 1];
      b.assign(std::size_t(out), 0.0f);
      for (int o = 0; o < out; ++o) {
        float s = W->b[std::size_t(l)][std::size_t(o)];
        for (int i = 0; i < in; ++i) {
          s += W->w[std::size_t(l)][std::size_t(o * in + i)] * a[std::size_t(i)];
        }
        b[std::size_t(o)] = (l + 1 < kLayers && s <= 0.0f) ? std::expm1(s) : s;
      }
      a.swap(b);
    }
    std::copy(a.begin(), a.end(), y);
  }
};

struct EigenDynamic {
  std::vector<Eigen::MatrixXf> w;
  std::vector<Eigen::VectorXf> b, a;
  Eigen::VectorXf x;
  explicit EigenDynamic(const Weights& W) : x(33) {
    for (int l = 0; l < kLayers; ++l) {
      const int in = kSizes[l], out = kSizes[l + 1];
      w.push_back(
          Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              W.w[std::size_t(l)].data(), out, in));
      b.push_back(Eigen::Map<const Eigen::VectorXf>(W.b[std::size_t(l)].data(), out));
      a.emplace_back(out);
    }
  }
  void forward(const float* in, float* y) {
    x = Eigen::Map<const Eigen::VectorXf>(in, 33);
    const Eigen::VectorXf* cur = &x;
    for (std::size_t l = 0; l < w.size(); ++l) {
      a[l].noalias() = w[l] * *cur;
      a[l] += b[l];
      if (l + 1 < w.size()) {
        a[l] = a[l].array().max(0.0f) + a[l].array().min(0.0f).expm1();
      }
      cur = &a[l];
    }
    std::copy(cur->data(), cur->data() + 10, y);
  }
};

// Eigen fixed-size, column-major (Eigen's default) matrices viewed through Map over aligned
// static storage: what "plain Eigen fixed-size" code does without the stack limit problem.
struct EigenFixed {
  alignas(64) float w0[512 * 33], w1[256 * 512], w2[128 * 256], w3[10 * 128];
  alignas(64) float b0[512], b1[256], b2[128], b3[10];
  template <int O, int I>
  static void fill(float* dst, const std::vector<float>& src) {
    Eigen::Map<Eigen::Matrix<float, O, I>, Eigen::Aligned64> m(dst);
    m = Eigen::Map<const Eigen::Matrix<float, O, I, Eigen::RowMajor>>(src.data());
  }
  explicit EigenFixed(const Weights& W) {
    fill<512, 33>(w0, W.w[0]);
    fill<256, 512>(w1, W.w[1]);
    fill<128, 256>(w2, W.w[2]);
    fill<10, 128>(w3, W.w[3]);
    std::copy(W.b[0].begin(), W.b[0].end(), b0);
    std::copy(W.b[1].begin(), W.b[1].end(), b1);
    std::copy(W.b[2].begin(), W.b[2].end(), b2);
    std::copy(W.b[3].begin(), W.b[3].end(), b3);
  }
  template <int O, int I>
  static Eigen::Matrix<float, O, 1> layer(const float* w, const float* b,
                                          const Eigen::Matrix<float, I, 1>& x, bool act) {
    Eigen::Matrix<float, O, 1> y = Eigen::Map<const Eigen::Matrix<float, O, 1>>(b);
    y.noalias() += Eigen::Map<const Eigen::Matrix<float, O, I>, Eigen::Aligned64>(w) * x;
    if (act) y = y.array().max(0.0f) + y.array().min(0.0f).expm1();
    return y;
  }
  void forward(const float* in, float* out) const {
    const Eigen::Matrix<float, 33, 1> x = Eigen::Map<const Eigen::Matrix<float, 33, 1>>(in);
    const auto h0 = layer<512, 33>(w0, b0, x, true);
    const auto h1 = layer<256, 512>(w1, b1, h0, true);
    const auto h2 = layer<128, 256>(w2, b2, h1, true);
    const auto y = layer<10, 128>(w3, b3, h2, false);
    std::copy(y.data(), y.data() + 10, out);
  }
};

}  // namespace bench
