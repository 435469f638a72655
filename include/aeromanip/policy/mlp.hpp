#pragma once
// Static-size multilayer perceptron for policy inference (paper, Sec. "Policy Training Procedure
// and Setup": actor MLP 33 -> [512, 256, 128] -> 10 with ELU, deployed through ONNX at 100 Hz),
// with the input normalisation and output clipping that PPO trainers apply, so that a trained
// policy reproduces its training-time deterministic action.
//
// Conventions (docs/mlp.md):
// - Mlp<Scalar, Act, S0, S1, ..., SL>: L dense layers y = W x + b, W of shape (S_{i+1} x S_i);
//   activation `Act` after every layer except the last (linear output = the Gaussian mean mu).
//   set_layer() takes W in PyTorch's nn.Linear order (row-major [out][in]) and b.
// - ELU is alpha = 1: elu(x) = x for x > 0, expm1(x) otherwise (torch.nn.ELU()).
// - Normalisation (rl_games RunningMeanStd): x_n = clamp((x - mean) / sqrt(var + eps), -clip,
//   clip) with eps = 1e-5, clip = 5, evaluated in Scalar after casting the statistics to Scalar
//   (rl_games keeps them in float64 and casts with .float()).
// - Output (rl_games player, deterministic): a = clamp(mu, -1, 1); action = a * (high - low) / 2
//   + (high + low) / 2 (rescale_actions), by clip_and_rescale() of policy/action_scaling.hpp, the
//   same function policy/action.hpp decodes with. Defaults low = -1, high = 1: the identity. A
//   non-finite output is never flown: update() holds the last valid action, valid = false.
// - Storage: each layer's weights live in a 64-byte aligned std::array inside the object, in
//   "panel" order: the outputs are grouped in panels of P = 8 SIMD registers (128 floats with
//   AVX-512, 64 with AVX2, 32 with SSE/NEON; AEROMANIP_MLP_PANEL_BYTES below); panel p stores,
//   for every input j, the P weights W(p*P + k, j), k = 0..P-1, contiguously. forward()
//   therefore reads every weight exactly once, front to back (with a software prefetch ahead),
//   and each input x_j is broadcast into 8 independent FMA accumulators (no horizontal sums),
//   which is what a memory-bound batch-1 matvec needs. Outputs are zero-padded to whole panels.
//   A narrow layer (one panel of at most a quarter of that width, e.g. 128 -> 10) runs four
//   interleaved accumulator chains over the inputs instead, so it is not FMA-latency bound.
// - Weight storage (BasicMlp's WeightTag): Scalar, or Bfloat16Weights: every weight and bias kept
//   as bfloat16 bits (half the bytes of float), widened by a 16-bit shift inside the same panel
//   loop and accumulated in Scalar; set_layer() rounds to nearest even.
// - Hidden ELU uses a vectorised expm1 (exp below -0.7, a Taylor polynomial above): <= 1.1 eps
//   relative error, measured.
// - No heap, no exceptions after construction: the object owns all its storage and may be a
//   static (firmware) or heap object. A paper-size float actor is ~0.75 MB: keep it off the stack
//   (static storage or std::unique_ptr). No Eigen fixed-size matrix larger than a vector is
//   instantiated, so EIGEN_STACK_ALLOCATION_LIMIT never matters.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "aeromanip/core/config.hpp"
#include "aeromanip/policy/action_scaling.hpp"

// Panel width: the number of SIMD registers that accumulate one panel of outputs (8: enough
// independent FMA chains to cover the FMA latency, and half the register file of SSE / AVX2 so
// the loop never spills), times the register width of the ISA this TU is compiled for. It
// changes the object layout, so every translation unit of a program must agree (like Eigen's
// alignment under -march=native); override with AEROMANIP_MLP_PANEL_BYTES.
#ifndef AEROMANIP_MLP_PANEL_BYTES
#if defined(__AVX512F__)
#define AEROMANIP_MLP_PANEL_BYTES 512
#elif defined(__AVX__)
#define AEROMANIP_MLP_PANEL_BYTES 256
#else
#define AEROMANIP_MLP_PANEL_BYTES 128
#endif
#endif

// Software prefetch distance of the weight stream in bytes (0 disables).
#ifndef AEROMANIP_MLP_PREFETCH_BYTES
#define AEROMANIP_MLP_PREFETCH_BYTES 2048
#endif

namespace aeromanip {

/// Hidden-layer activation (the output layer is always linear).
enum class Activation : std::uint32_t { kIdentity = 0, kRelu = 1, kElu = 2, kTanh = 3 };

/// Weight-storage tag: weights and biases stored as bfloat16 (the upper 16 bits of an IEEE
/// float32: 8 exponent bits, 8 significant bits, unit round-off 2^-8), multiplied and accumulated
/// in Scalar. Half the
/// bytes of float32, so half the memory traffic of a cold, bandwidth-bound batch-1 forward.
struct Bfloat16Weights {};

/// float32 -> bfloat16 bits, round to nearest, ties to even (a NaN stays a quiet NaN).
inline std::uint16_t bfloat16_from_float(float x) noexcept {
  std::uint32_t u = 0;
  std::memcpy(&u, &x, 4);
  if ((u & 0x7FFFFFFFu) > 0x7F800000u) return std::uint16_t((u >> 16) | 0x0040u);
  u += 0x7FFFu + ((u >> 16) & 1u);
  return std::uint16_t(u >> 16);
}

/// bfloat16 bits -> float32 (exact).
inline float bfloat16_to_float(std::uint16_t h) noexcept {
  const std::uint32_t u = std::uint32_t(h) << 16;
  float x = 0.0f;
  std::memcpy(&x, &u, 4);
  return x;
}

namespace detail {

/// How a layer stores its parameters: as Scalar (WeightTag = Scalar), or as bfloat16 bits.
template <typename Scalar, typename WeightTag>
struct MlpStorage {
  static_assert(std::is_same<Scalar, WeightTag>::value,
                "weights are stored as the evaluator's Scalar or as Bfloat16Weights");
  using type = Scalar;
  static Scalar load(type w) noexcept { return w; }
  static type store(Scalar x) noexcept { return x; }
};
template <typename Scalar>
struct MlpStorage<Scalar, Bfloat16Weights> {
  using type = std::uint16_t;
  static Scalar load(type w) noexcept { return static_cast<Scalar>(bfloat16_to_float(w)); }
  static type store(Scalar x) noexcept { return bfloat16_from_float(static_cast<float>(x)); }
};

constexpr int mlp_round_up(int n, int m) { return ((n + m - 1) / m) * m; }
constexpr int mlp_min(int a, int b) { return a < b ? a : b; }

/// Memory layout of one dense layer (see the header comment).
template <typename Scalar, int In, int Out>
struct DenseLayout {
  static_assert(In > 0 && Out > 0, "layer sizes must be positive");
  static constexpr int kVector = int(16 / sizeof(Scalar));  // one 128-bit register
  static constexpr int kMaxPanel = int(AEROMANIP_MLP_PANEL_BYTES / sizeof(Scalar));
  static_assert(kMaxPanel % kVector == 0, "AEROMANIP_MLP_PANEL_BYTES: a multiple of 16");
  static constexpr int kPanel = mlp_min(kMaxPanel, mlp_round_up(Out, kVector));
  static constexpr int kOutPadded = mlp_round_up(Out, kPanel);
  static constexpr int kPanels = kOutPadded / kPanel;
  static constexpr std::size_t kWeightCount = std::size_t(kOutPadded) * std::size_t(In);
};

/// expm1(x) for x <= 0, vectorisable: exp(x) - 1 below -0.7 (|result| > 0.5, so the
/// subtraction keeps a relative error of about 2 u), a Taylor polynomial on [-0.7, 0] (degree 9 in
/// float, 16 in double: truncation below u relative). Max error measured in the tests: ~2 ulp.
template <typename Scalar, int N>
inline void mlp_expm1_nonpositive(const Scalar* __restrict x, Scalar* __restrict out) noexcept {
  constexpr int kDegree = sizeof(Scalar) == 4 ? 9 : 16;
  alignas(64) std::array<Scalar, std::size_t(N)> e;
  Eigen::Map<Eigen::Array<Scalar, N, 1>, Eigen::Aligned64>(e.data()) =
      Eigen::Map<const Eigen::Array<Scalar, N, 1>, Eigen::Aligned64>(x).exp();
  std::array<Scalar, std::size_t(kDegree + 1)> c;
  c[0] = Scalar(1);
  for (std::size_t k = 1; k < c.size(); ++k) c[k] = c[k - 1] / static_cast<Scalar>(k);  // 1/k!
  // Horner over whole arrays (k outer, i inner) so the i loops vectorise on any ISA.
  for (std::size_t i = 0; i < std::size_t(N); ++i) out[i] = c[std::size_t(kDegree)];
  for (std::size_t k = std::size_t(kDegree) - 1; k >= 1; --k) {
    const Scalar ck = c[k];
    for (std::size_t i = 0; i < std::size_t(N); ++i) out[i] = out[i] * x[i] + ck;
  }
  for (std::size_t i = 0; i < std::size_t(N); ++i) {
    const Scalar taylor = out[i] * x[i];
    out[i] = x[i] < Scalar(-0.7) ? e[i] - Scalar(1) : taylor;
  }
}

template <Activation Act, typename Scalar, int N>
inline void mlp_activate(std::array<Scalar, std::size_t(N)>& y) noexcept {
  if constexpr (Act == Activation::kElu) {
    // elu(x) = max(x, 0) + expm1(min(x, 0)): x exactly for x > 0 (expm1(0) = 0), branch-free,
    // and exp never sees a positive argument (no overflow).
    alignas(64) std::array<Scalar, std::size_t(N)> neg;
    for (std::size_t i = 0; i < std::size_t(N); ++i) neg[i] = y[i] < Scalar(0) ? y[i] : Scalar(0);
    alignas(64) std::array<Scalar, std::size_t(N)> em1;
    mlp_expm1_nonpositive<Scalar, N>(neg.data(), em1.data());
    for (std::size_t i = 0; i < std::size_t(N); ++i) {
      y[i] = (y[i] > Scalar(0) ? y[i] : Scalar(0)) + em1[i];
    }
  } else if constexpr (Act == Activation::kRelu) {
    for (std::size_t i = 0; i < std::size_t(N); ++i) y[i] = y[i] > Scalar(0) ? y[i] : Scalar(0);
  } else if constexpr (Act == Activation::kTanh) {
    Eigen::Map<Eigen::Array<Scalar, N, 1>, Eigen::Aligned64> a(y.data());
    a = a.tanh();
  }
}

/// One dense layer y = W x + b with weights in panel order.
template <typename Scalar, int In, int Out, typename WeightTag = Scalar>
class DenseLayer {
 public:
  using Layout = DenseLayout<Scalar, In, Out>;
  using Storage = MlpStorage<Scalar, WeightTag>;
  using Stored = typename Storage::type;
  static constexpr int kIn = In;
  static constexpr int kOut = Out;
  static constexpr int kOutPadded = Layout::kOutPadded;

  DenseLayer() noexcept { clear(); }

  void clear() noexcept {
    weights_.fill(Storage::store(Scalar(0)));
    bias_.fill(Scalar(0));
  }

  /// W in row-major [out][in] order (torch.nn.Linear.weight), b[out]; rounded to the storage
  /// type (bias included, so the layer is exactly the stored network).
  void set(const Scalar* weight_row_major, const Scalar* bias) noexcept {
    for (int o = 0; o < Out; ++o) {
      for (int i = 0; i < In; ++i) {
        weights_[index(o, i)] =
            Storage::store(weight_row_major[std::size_t(o) * std::size_t(In) + std::size_t(i)]);
      }
      bias_[std::size_t(o)] = Storage::load(Storage::store(bias[o]));
    }
  }
  /// The same from values already in the storage type (e.g. bfloat16 bits of a generated header).
  void set_stored(const Stored* weight_row_major, const Stored* bias) noexcept {
    for (int o = 0; o < Out; ++o) {
      for (int i = 0; i < In; ++i) {
        weights_[index(o, i)] = weight_row_major[std::size_t(o) * std::size_t(In) + std::size_t(i)];
      }
      bias_[std::size_t(o)] = Storage::load(bias[o]);
    }
  }

  Scalar weight(int o, int i) const noexcept { return Storage::load(weights_[index(o, i)]); }
  Scalar bias(int o) const noexcept { return bias_[std::size_t(o)]; }

  /// y[0..kOutPadded) = W x + b (padding rows give 0). x needs In entries.
  void apply(const Scalar* __restrict x, Scalar* __restrict y) const noexcept {
    if constexpr (Layout::kPanels == 1 && 4 * Layout::kPanel <= Layout::kMaxPanel && In >= 8) {
      apply_narrow(x, y);
    } else {
      apply_panels(x, y);
    }
  }

  void apply_panels(const Scalar* __restrict x, Scalar* __restrict y) const noexcept {
    constexpr std::size_t P = std::size_t(Layout::kPanel);
    constexpr std::size_t N = std::size_t(In);
    for (std::size_t p = 0; p < std::size_t(Layout::kPanels); ++p) {
      const Stored* __restrict w = weights_.data() + p * P * N;
      alignas(64) Scalar acc[P];
      for (std::size_t k = 0; k < P; ++k) acc[k] = bias_[p * P + k];
      for (std::size_t j = 0; j < N; ++j) {
#if defined(__GNUC__) && AEROMANIP_MLP_PREFETCH_BYTES > 0
        // Software prefetch a fixed distance ahead of the stream (its measured effect is in
        // docs/mlp.md). Prefetches never fault; the address is formed as an integer so nothing
        // points past the array.
        for (std::size_t k = 0; k < P; k += 64 / sizeof(Stored)) {
          __builtin_prefetch(reinterpret_cast<const void*>(reinterpret_cast<std::uintptr_t>(w + k) +
                                                           AEROMANIP_MLP_PREFETCH_BYTES),
                             0, 3);
        }
#endif
        const Scalar xj = x[j];
        for (std::size_t k = 0; k < P; ++k) acc[k] += xj * Storage::load(w[k]);
        w += P;
      }
      for (std::size_t k = 0; k < P; ++k) y[p * P + k] = acc[k];
    }
  }

  // A narrow layer (one panel of at most a quarter of the register budget, e.g. the 10 actions):
  // one accumulator chain would be FMA-latency bound, so four interleaved chains over j.
  void apply_narrow(const Scalar* __restrict x, Scalar* __restrict y) const noexcept {
    constexpr std::size_t P = std::size_t(Layout::kPanel);
    constexpr std::size_t N = std::size_t(In);
    const Stored* __restrict w = weights_.data();
    alignas(64) Scalar a0[P], a1[P], a2[P], a3[P];
    for (std::size_t k = 0; k < P; ++k) {
      a0[k] = bias_[k];
      a1[k] = Scalar(0);
      a2[k] = Scalar(0);
      a3[k] = Scalar(0);
    }
    constexpr std::size_t N4 = N - N % 4;
    for (std::size_t j = 0; j < N4; j += 4) {
      const Scalar x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], x3 = x[j + 3];
      for (std::size_t k = 0; k < P; ++k) {
        a0[k] += x0 * Storage::load(w[k]);
        a1[k] += x1 * Storage::load(w[P + k]);
        a2[k] += x2 * Storage::load(w[2 * P + k]);
        a3[k] += x3 * Storage::load(w[3 * P + k]);
      }
      w += 4 * P;
    }
    if constexpr (N4 < N) {
      for (std::size_t j = N4; j < N; ++j) {
        const Scalar xj = x[j];
        for (std::size_t k = 0; k < P; ++k) a0[k] += xj * Storage::load(w[k]);
        w += P;
      }
    }
    for (std::size_t k = 0; k < P; ++k) y[k] = (a0[k] + a1[k]) + (a2[k] + a3[k]);
  }

 private:
  static std::size_t index(int o, int i) noexcept {
    constexpr int P = Layout::kPanel;
    return std::size_t(o / P) * std::size_t(P * In) + std::size_t(i) * std::size_t(P) +
           std::size_t(o % P);
  }

  alignas(64) std::array<Stored, Layout::kWeightCount> weights_;
  alignas(64) std::array<Scalar, std::size_t(Layout::kOutPadded)> bias_;
};

template <typename Scalar, typename WeightTag, Activation Act, int... Sizes>
class MlpChain;

// Last layer: linear output.
template <typename Scalar, typename WeightTag, Activation Act, int In, int Out>
class MlpChain<Scalar, WeightTag, Act, In, Out> {
 public:
  static constexpr int kLayers = 1;
  void run(const Scalar* x, Scalar* out) const noexcept {
    alignas(64) std::array<Scalar, std::size_t(Layer::kOutPadded)> y;
    layer_.apply(x, y.data());
    for (int o = 0; o < Out; ++o) out[o] = y[std::size_t(o)];
  }
  bool set_layer(int index, const Scalar* w, const Scalar* b) noexcept {
    if (index != 0) return false;
    layer_.set(w, b);
    return true;
  }
  bool clear_layer(int index) noexcept {
    if (index != 0) return false;
    layer_.clear();
    return true;
  }
  template <typename Stored>
  bool set_layer_stored(int index, const Stored* w, const Stored* b) noexcept {
    if (index != 0) return false;
    layer_.set_stored(w, b);
    return true;
  }
  Scalar weight(int index, int o, int i) const noexcept {
    return index == 0 ? layer_.weight(o, i) : Scalar(0);
  }
  Scalar bias(int index, int o) const noexcept { return index == 0 ? layer_.bias(o) : Scalar(0); }

 private:
  using Layer = DenseLayer<Scalar, In, Out, WeightTag>;
  Layer layer_;
};

template <typename Scalar, typename WeightTag, Activation Act, int In, int Mid, int Next,
          int... Rest>
class MlpChain<Scalar, WeightTag, Act, In, Mid, Next, Rest...> {
 public:
  static constexpr int kLayers = 1 + MlpChain<Scalar, WeightTag, Act, Mid, Next, Rest...>::kLayers;
  void run(const Scalar* x, Scalar* out) const noexcept {
    alignas(64) std::array<Scalar, std::size_t(Layer::kOutPadded)> y;
    layer_.apply(x, y.data());
    mlp_activate<Act, Scalar, Layer::kOutPadded>(y);
    next_.run(y.data(), out);
  }
  bool set_layer(int index, const Scalar* w, const Scalar* b) noexcept {
    if (index == 0) {
      layer_.set(w, b);
      return true;
    }
    return next_.set_layer(index - 1, w, b);
  }
  bool clear_layer(int index) noexcept {
    if (index == 0) {
      layer_.clear();
      return true;
    }
    return next_.clear_layer(index - 1);
  }
  template <typename Stored>
  bool set_layer_stored(int index, const Stored* w, const Stored* b) noexcept {
    if (index == 0) {
      layer_.set_stored(w, b);
      return true;
    }
    return next_.set_layer_stored(index - 1, w, b);
  }
  Scalar weight(int index, int o, int i) const noexcept {
    return index == 0 ? layer_.weight(o, i) : next_.weight(index - 1, o, i);
  }
  Scalar bias(int index, int o) const noexcept {
    return index == 0 ? layer_.bias(o) : next_.bias(index - 1, o);
  }

 private:
  using Layer = DenseLayer<Scalar, In, Mid, WeightTag>;
  Layer layer_;
  MlpChain<Scalar, WeightTag, Act, Mid, Next, Rest...> next_;
};

template <int First, int... Rest>
struct MlpFirst {
  static constexpr int value = First;
};
template <int... Sizes>
struct MlpLast {
  static constexpr int value = std::array<int, sizeof...(Sizes)>{{Sizes...}}[sizeof...(Sizes) - 1];
};

}  // namespace detail

/// The network alone: Sizes = (input, hidden..., output), at least one layer; parameters stored
/// as WeightTag (Scalar, or Bfloat16Weights), arithmetic in Scalar. Use the aliases Mlp and
/// MlpBf16 below.
template <typename Scalar, typename WeightTag, Activation Act, int... Sizes>
class BasicMlp {
  static_assert(sizeof...(Sizes) >= 2, "an MLP needs an input and an output size");

 public:
  /// Input size (the first of Sizes).
  static constexpr int kInputs = detail::MlpFirst<Sizes...>::value;
  /// Output size (the last of Sizes).
  static constexpr int kOutputs = detail::MlpLast<Sizes...>::value;
  /// Number of dense layers.
  static constexpr int kLayers = int(sizeof...(Sizes)) - 1;
  /// Activation after every layer but the last.
  static constexpr Activation kActivation = Act;
  /// Layer widths (input, hidden..., output).
  static constexpr std::array<int, sizeof...(Sizes)> kSizes{{Sizes...}};
  /// Arithmetic type of forward().
  using value_type = Scalar;
  /// How the parameters are stored: Scalar, or Bfloat16Weights.
  using weight_tag = WeightTag;
  /// What one stored parameter is: Scalar, or std::uint16_t (bfloat16 bits).
  using stored_type = typename detail::MlpStorage<Scalar, WeightTag>::type;
  /// An (already normalised) network input.
  using Input = Eigen::Matrix<Scalar, kInputs, 1>;
  /// A raw network output.
  using Output = Eigen::Matrix<Scalar, kOutputs, 1>;

  /// Number of weights + biases (the parameters a file must provide).
  static constexpr std::size_t parameter_count() noexcept {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 1 < kSizes.size(); ++i) {
      n += std::size_t(kSizes[i + 1]) * std::size_t(kSizes[i] + 1);
    }
    return n;
  }

  /// Bytes of stored parameters (what a batch-1 forward streams from memory, padding excluded).
  static constexpr std::size_t parameter_bytes() noexcept {
    return parameter_count() * sizeof(stored_type);
  }

  /// Multiply-adds of one forward pass, counted as 2 FLOP each (excluding activations).
  static constexpr std::size_t flops() noexcept {
    std::size_t n = 0;
    for (std::size_t i = 0; i + 1 < kSizes.size(); ++i) {
      n += 2 * std::size_t(kSizes[i + 1]) * std::size_t(kSizes[i]);
    }
    return n;
  }

  /// Load layer `index` (0-based): W row-major [out][in] as in torch.nn.Linear, b[out].
  /// Returns false for an index out of range.
  bool set_layer(int index, const Scalar* weight_row_major, const Scalar* bias) noexcept {
    return chain_.set_layer(index, weight_row_major, bias);
  }
  /// Load layer `index` from values already in the storage type (bfloat16 bits for MlpBf16), as
  /// a generated header holds them. Returns false for an index out of range.
  bool set_layer_stored(int index, const stored_type* weight_row_major,
                        const stored_type* bias) noexcept {
    return chain_.set_layer_stored(index, weight_row_major, bias);
  }
  /// Zero layer `index` (weights and bias). Returns false for an index out of range.
  bool clear_layer(int index) noexcept { return chain_.clear_layer(index); }
  /// Weight W(o, i) of layer `layer` (0-based), as Scalar (PyTorch's [out][in] indexing).
  Scalar weight(int layer, int o, int i) const noexcept { return chain_.weight(layer, o, i); }
  /// Bias b(o) of layer `layer` (0-based), as Scalar.
  Scalar bias(int layer, int o) const noexcept { return chain_.bias(layer, o); }

  /// Raw network output for an (already normalised) input; pointers to kInputs / kOutputs.
  void forward(const Scalar* x, Scalar* y) const noexcept { chain_.run(x, y); }

  /// Raw network output for an (already normalised) input.
  Output forward(const Input& x) const noexcept {
    alignas(64) std::array<Scalar, std::size_t(kInputs)> in;
    for (int i = 0; i < kInputs; ++i) in[std::size_t(i)] = x(i);
    Output y;
    chain_.run(in.data(), y.data());
    return y;
  }

 private:
  detail::MlpChain<Scalar, WeightTag, Act, Sizes...> chain_;
};

/// Float or double weights and arithmetic.
template <typename Scalar, Activation Act, int... Sizes>
using Mlp = BasicMlp<Scalar, Scalar, Act, Sizes...>;
/// bfloat16 weights, float arithmetic and accumulation.
template <Activation Act, int... Sizes>
using MlpBf16 = BasicMlp<float, Bfloat16Weights, Act, Sizes...>;

/// rl_games-style observation normaliser: clamp((x - mean) / sqrt(var + eps), -clip, clip).
template <typename Scalar, int N>
class ObservationNormalizer {
 public:
  /// An observation.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  ObservationNormalizer() noexcept { set_identity(); }

  /// Pass-through (no normalisation, no clamp).
  void set_identity() noexcept {
    mean_.fill(Scalar(0));
    denom_.fill(Scalar(1));
    clip_ = std::numeric_limits<Scalar>::infinity();
    enabled_ = false;
  }

  /// Statistics as the trainer keeps them (float64), cast to Scalar as rl_games does. Returns
  /// false (and leaves the normaliser unchanged) for a negative / non-finite variance, a
  /// non-finite mean, eps <= 0 or clip <= 0.
  bool set(const double* mean, const double* var, double eps = 1e-5, double clip = 5.0) noexcept {
    using std::sqrt;
    if (!(eps > 0.0) || !(clip > 0.0) || !is_finite(eps) || !is_finite(clip)) return false;
    for (int i = 0; i < N; ++i) {
      if (!is_finite(mean[i]) || !is_finite(var[i]) || !(var[i] >= 0.0)) return false;
      // Statistics finite in double but not in Scalar (e.g. 1e300 in float) are refused.
      if (!is_finite(static_cast<Scalar>(mean[i])) ||
          !is_finite(sqrt(static_cast<Scalar>(var[i]) + static_cast<Scalar>(eps))))
        return false;
    }
    for (int i = 0; i < N; ++i) {
      mean_[std::size_t(i)] = static_cast<Scalar>(mean[i]);
      denom_[std::size_t(i)] = sqrt(static_cast<Scalar>(var[i]) + static_cast<Scalar>(eps));
    }
    clip_ = static_cast<Scalar>(clip);
    enabled_ = true;
    return true;
  }

  /// False in the pass-through state (set_identity()), true after a successful set().
  bool enabled() const noexcept { return enabled_; }
  /// Mean subtracted from element i (0 when disabled).
  Scalar mean(int i) const noexcept { return mean_[std::size_t(i)]; }
  /// Divisor sqrt(var_i + eps) of element i (1 when disabled).
  Scalar denominator(int i) const noexcept { return denom_[std::size_t(i)]; }
  /// Symmetric clamp of the normalised value (infinity when disabled).
  Scalar clip() const noexcept { return clip_; }

  /// out[i] = clamp((x[i] - mean[i]) / denom[i], -clip, clip); identity when disabled.
  void apply(const Scalar* x, Scalar* out) const noexcept {
    if (!enabled_) {
      for (int i = 0; i < N; ++i) out[i] = x[i];
      return;
    }
    for (int i = 0; i < N; ++i) {
      const Scalar v = (x[i] - mean_[std::size_t(i)]) / denom_[std::size_t(i)];
      out[i] = v < -clip_ ? -clip_ : (v > clip_ ? clip_ : v);
    }
  }

 private:
  std::array<Scalar, std::size_t(N)> mean_;
  std::array<Scalar, std::size_t(N)> denom_;
  Scalar clip_;
  bool enabled_;
};

/// Normaliser + network + clip + rescale: the deployed deterministic PPO actor. Use the aliases
/// MlpPolicy (float / double weights) and MlpPolicyBf16 (bfloat16 weights) below.
template <typename Scalar, typename WeightTag, Activation Act, int... Sizes>
class BasicMlpPolicy {
 public:
  /// The network type.
  using Network = BasicMlp<Scalar, WeightTag, Act, Sizes...>;
  /// Observation size.
  static constexpr int kInputs = Network::kInputs;
  /// Action size.
  static constexpr int kOutputs = Network::kOutputs;
  /// A raw (not yet normalised) observation.
  using InputVector = Eigen::Matrix<Scalar, kInputs, 1>;
  /// An action (network output size).
  using ActionVector = Eigen::Matrix<Scalar, kOutputs, 1>;

  /// Result of one update().
  struct Output {
    ActionVector action;   ///< clamp(mu, -1, 1) rescaled to [low, high]
    ActionVector clipped;  ///< clamp(mu, -1, 1)
    ActionVector mu;       ///< raw network output (what an ONNX export of the actor returns)
    bool valid;      ///< false: non-finite observation or output; `action` is the last good one
    bool saturated;  ///< some |mu_i| > 1 was clamped
  };

  BasicMlpPolicy() noexcept { reset(); }

  /// Mark the policy unfit to fly (a loader does this when the golden vectors do not reproduce,
  /// policy/mlp_golden.hpp): the network is zeroed, the normaliser and the scaling become the
  /// identity, and update() returns the centre of the action range with `valid = false` until
  /// accept() is called.
  void reject() noexcept {
    for (int l = 0; l < Network::kLayers; ++l) net_.clear_layer(l);
    norm_.set_identity();
    scaling_.set_identity();
    rejected_ = true;
    reset();
  }
  /// Clear the rejection (loaders call it once the goldens reproduce; a caller that fills the
  /// network by hand after a rejection calls it too).
  void accept() noexcept { rejected_ = false; }
  /// True between reject() and accept(): update() then never returns a valid action.
  bool rejected() const noexcept { return rejected_; }

  /// Forget the last good action (it becomes the centre of the action range, clipped = 0).
  void reset() noexcept {
    const ScaledAction<Scalar, kOutputs> c = scaling_.centre();
    last_clipped_ = c.normalized;
    last_action_ = c.physical;
  }

  /// The network, to load its layers.
  Network& network() noexcept { return net_; }
  /// The network.
  const Network& network() const noexcept { return net_; }
  /// The observation normaliser, to set its statistics.
  ObservationNormalizer<Scalar, kInputs>& normalizer() noexcept { return norm_; }
  /// The observation normaliser.
  const ObservationNormalizer<Scalar, kInputs>& normalizer() const noexcept { return norm_; }
  /// The output ranges, to set them (call reset() afterwards so the held action is their centre).
  ActionScaling<Scalar, kOutputs>& scaling() noexcept { return scaling_; }
  /// The output ranges.
  const ActionScaling<Scalar, kOutputs>& scaling() const noexcept { return scaling_; }

  /// Normalise + forward, no clamp: the network's mu for a raw observation.
  ActionVector mu(const InputVector& o) const noexcept {
    alignas(64) std::array<Scalar, std::size_t(kInputs)> x;
    norm_.apply(o.data(), x.data());
    ActionVector y;
    net_.forward(x.data(), y.data());
    return y;
  }

  /// One policy step: normalise, forward, clip_and_rescale() (policy/action_scaling.hpp). A
  /// non-finite observation, or a network output with any non-finite element, is never flown:
  /// the last valid action is held and `valid` cleared; the next finite step recovers. A rejected
  /// policy (reject()) holds the centre of the range with `valid = false` on every step.
  Output update(const InputVector& o) noexcept {
    Output out;
    out.saturated = false;
    out.valid = false;
    if (rejected_) {
      out.mu.setZero();
      out.clipped = last_clipped_;
      out.action = last_action_;
      return out;
    }
    out.mu =
        o.allFinite() ? mu(o) : ActionVector::Constant(std::numeric_limits<Scalar>::quiet_NaN());
    const ScaledAction<Scalar, kOutputs> a = scaling_.apply(out.mu);
    if (!a.valid) {
      out.clipped = last_clipped_;
      out.action = last_action_;
      return out;
    }
    out.valid = true;
    out.saturated = a.clipped;
    out.clipped = a.normalized;
    out.action = a.physical;
    last_clipped_ = out.clipped;
    last_action_ = out.action;
    return out;
  }

 private:
  Network net_;
  ObservationNormalizer<Scalar, kInputs> norm_;
  ActionScaling<Scalar, kOutputs> scaling_;
  ActionVector last_clipped_;
  ActionVector last_action_;
  bool rejected_ = false;
};

template <typename Scalar, Activation Act, int... Sizes>
using MlpPolicy = BasicMlpPolicy<Scalar, Scalar, Act, Sizes...>;
template <Activation Act, int... Sizes>
using MlpPolicyBf16 = BasicMlpPolicy<float, Bfloat16Weights, Act, Sizes...>;

/// The paper's actor: 33 -> 512 -> 256 -> 128 -> 10, ELU (~0.73 MB in float: not on the stack;
/// ~0.37 MB with bfloat16 weights).
template <typename Scalar>
using PaperActor = MlpPolicy<Scalar, Activation::kElu, 33, 512, 256, 128, 10>;
using PaperActorf = PaperActor<float>;
using PaperActord = PaperActor<double>;
using PaperActorBf16 = MlpPolicyBf16<Activation::kElu, 33, 512, 256, 128, 10>;

/// The compact actor of the shipped policies (train_ppo --preset cpu): 33 -> 128 -> 128 -> 10,
/// ELU (~88 kB in float).
template <typename Scalar>
using CompactActor = MlpPolicy<Scalar, Activation::kElu, 33, 128, 128, 10>;
using CompactActorf = CompactActor<float>;
using CompactActord = CompactActor<double>;
using CompactActorBf16 = MlpPolicyBf16<Activation::kElu, 33, 128, 128, 10>;

}  // namespace aeromanip
