#pragma once
// Batched multilayer perceptron for training: forward over a batch of samples and backward
// (reverse-mode gradient of every weight and bias), on the layer types and weight layout of the
// static evaluator (policy/mlp.hpp), so that exporting a trained network is a copy.
//
// Conventions (docs/learning.md):
// - Sizes (S0, ..., SL): L dense layers y = W x + b, W of shape (S_{l+1} x S_l). The activation
//   (ELU alpha = 1, ReLU, tanh or identity) follows every layer except the last (linear output).
// - Parameters live in one flat array owned by the caller, in torch.nn.Linear / state_dict order:
//   for each layer, W row-major [out][in], then b[out]. Gradients use the same layout. Adam,
//   gradient-norm clipping and export then work on plain arrays.
// - Batches are column-major matrices with one sample per column (features x n), so a sample is
//   contiguous, exactly like an observation vector.
// - ELU: elu(z) = max(z, 0) + (exp(min(z, 0)) - 1): z exactly for z > 0, and exp never sees a
//   positive argument (learning/elu_kernel.hpp evaluates it, with a run-time AVX2 kernel in
//   generic x86-64 builds). Its derivative is recovered from the output h alone: 1 for h > 0, h + 1
//   = exp(z) otherwise (torch's elu_backward uses exp(z) for z <= 0 as well).
// - Buffers for activations and gradients are sized by init() for a maximum batch and reused:
//   forward() and backward() do not allocate. init() allocates (init time only) and reports bad
//   sizes by returning false; nothing throws.
// - Threads: the element-wise passes (bias + activation, the activation's backward, zeroing a
//   product's destination) run column by column on the OpenMP team when the application builds
//   with OpenMP and the batch has 256 columns or more, serially otherwise (the header needs no
//   OpenMP; the pragmas are compiled only under _OPENMP). Column-wise only: the same results for
//   any thread count.
// - Products go through Eigen's GEMM, so an application may define EIGEN_USE_BLAS and link a
//   BLAS (docs/learning.md measures both); all translation units of a program must then agree.

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "aeromanip/core/config.hpp"
#include "aeromanip/learning/elu_kernel.hpp"
#include "aeromanip/policy/mlp.hpp"
#include "aeromanip/sim/random.hpp"

namespace aeromanip {
namespace learning {

/// A batch: one sample per column (features x n).
template <typename Scalar>
using BatchMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
/// A dynamic-size column vector.
template <typename Scalar>
using BatchVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

/// Training-side MLP over batches: forward and reverse-mode backward on a caller-owned flat
/// parameter array in torch.nn.Linear order (see the header comment). Sized by init()
/// (allocates); forward() and backward() do not allocate.
template <typename Scalar>
class BatchedMlp {
 public:
  /// A batch, one sample per column.
  using Matrix = BatchMatrix<Scalar>;
  /// A column vector.
  using Vector = BatchVector<Scalar>;
  /// Read-only view of one layer's weight W (out x in, row-major) inside the parameter array.
  using WeightMap =
      Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
  /// Writable view of one layer's weight gradient inside the gradient array.
  using WeightGradMap =
      Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
  /// Read-only view of one layer's bias inside the parameter array.
  using BiasMap = Eigen::Map<const Vector>;
  /// Writable view of one layer's bias gradient inside the gradient array.
  using BiasGradMap = Eigen::Map<Vector>;
  /// The first n columns of a buffer (the current batch's part of an activation).
  using ConstBlock = Eigen::Block<const Matrix, Eigen::Dynamic, Eigen::Dynamic, true>;

  /// sizes = (input, hidden..., output), at least two entries, each >= 1; max_batch >= 1.
  /// Allocates the activation and gradient buffers. Returns false (and stays empty) otherwise.
  bool init(const std::vector<int>& sizes, Activation activation, int max_batch) {
    sizes_.clear();
    h_.clear();
    g_.clear();
    if (sizes.size() < 2 || max_batch < 1) return false;
    for (int s : sizes) {
      if (s < 1) return false;
    }
    if (std::uint32_t(activation) > 3u) return false;
    sizes_ = sizes;
    activation_ = activation;
    max_batch_ = max_batch;
    offsets_.assign(sizes.size(), 0);
    std::size_t off = 0;
    for (int l = 0; l < layers(); ++l) {
      offsets_[std::size_t(l)] = off;
      off += std::size_t(out_size(l)) * std::size_t(in_size(l) + 1);
    }
    offsets_.back() = off;
    h_.resize(std::size_t(layers()));
    g_.resize(std::size_t(layers()));
    for (int l = 0; l < layers(); ++l) {
      h_[std::size_t(l)].setZero(out_size(l), max_batch);
      g_[std::size_t(l)].setZero(out_size(l), max_batch);
    }
    return true;
  }

  /// True after a successful init().
  bool initialized() const noexcept { return !sizes_.empty(); }
  /// Layer widths (input, hidden..., output).
  const std::vector<int>& sizes() const noexcept { return sizes_; }
  /// Activation after every layer but the last.
  Activation activation() const noexcept { return activation_; }
  /// The ELU kernel in use: by default the fastest this build has on this CPU
  /// (learning/elu_kernel.hpp).
  EluKernel elu_kernel() const noexcept { return elu_kernel_; }
  /// Selects the ELU kernel (tests and benchmarks compare them); false, and no change, where `k`
  /// is not available in this build on this CPU.
  bool set_elu_kernel(EluKernel k) noexcept {
    if (!elu_kernel_available<Scalar>(k)) return false;
    elu_kernel_ = k;
    return true;
  }
  /// Number of dense layers.
  int layers() const noexcept { return int(sizes_.size()) - 1; }
  /// Input width.
  int inputs() const noexcept { return sizes_.front(); }
  /// Output width.
  int outputs() const noexcept { return sizes_.back(); }
  /// Largest batch forward() and backward() accept (the buffers' width).
  int max_batch() const noexcept { return max_batch_; }
  /// Input width of layer l.
  int in_size(int l) const noexcept { return sizes_[std::size_t(l)]; }
  /// Output width of layer l.
  int out_size(int l) const noexcept { return sizes_[std::size_t(l) + 1]; }

  /// Number of weights + biases (the length of the parameter and gradient arrays).
  std::size_t parameter_count() const noexcept { return offsets_.empty() ? 0 : offsets_.back(); }
  /// Offset of layer l's weight (row-major [out][in]); its bias follows at + out * in.
  std::size_t weight_offset(int l) const noexcept { return offsets_[std::size_t(l)]; }
  /// Offset of layer l's bias in the parameter array (right after its weight).
  std::size_t bias_offset(int l) const noexcept {
    return offsets_[std::size_t(l)] + std::size_t(out_size(l)) * std::size_t(in_size(l));
  }
  /// Multiply-adds of one sample's forward pass times 2.
  std::size_t flops_per_sample() const noexcept {
    std::size_t n = 0;
    for (int l = 0; l < layers(); ++l) n += 2 * std::size_t(out_size(l)) * std::size_t(in_size(l));
    return n;
  }

  /// Layer l's weight (out x in) inside the parameter array `params`.
  WeightMap weight(const Scalar* params, int l) const noexcept {
    return WeightMap(params + weight_offset(l), out_size(l), in_size(l));
  }
  /// Layer l's bias inside the parameter array `params`.
  BiasMap bias(const Scalar* params, int l) const noexcept {
    return BiasMap(params + bias_offset(l), out_size(l));
  }

  /// rl_games' default initialisation: weights as torch.nn.Linear's default (kaiming uniform with
  /// a = sqrt(5), i.e. U(-1/sqrt(in), 1/sqrt(in))), biases zero. The last layer's weights are
  /// then scaled by `last_layer_gain` (1 keeps the default).
  void initialize(Scalar* params, sim::Rng& rng, Scalar last_layer_gain = Scalar(1)) const {
    using std::sqrt;
    for (int l = 0; l < layers(); ++l) {
      const double bound = 1.0 / std::sqrt(double(in_size(l)));
      const Scalar gain = l + 1 == layers() ? last_layer_gain : Scalar(1);
      Scalar* w = params + weight_offset(l);
      const std::size_t nw = std::size_t(out_size(l)) * std::size_t(in_size(l));
      for (std::size_t i = 0; i < nw; ++i) {
        w[i] = gain * static_cast<Scalar>(rng.uniform(-bound, bound));
      }
      Scalar* b = params + bias_offset(l);
      for (int o = 0; o < out_size(l); ++o) b[o] = Scalar(0);
    }
  }

  /// Forward pass of n = X.cols() <= max_batch samples (X: inputs x n). Returns the output block
  /// (outputs x n), valid until the next forward(); the hidden activations are kept for
  /// backward().
  template <typename Derived>
  ConstBlock forward(const Scalar* params, const Eigen::MatrixBase<Derived>& X) noexcept {
    AEROMANIP_ASSERT(X.rows() == inputs() && X.cols() <= max_batch_);
    const Eigen::Index n = X.cols();
    for (int l = 0; l < layers(); ++l) {
      auto Z = h_[std::size_t(l)].leftCols(n);
      zero_columns(Z);  // what Eigen's product does first, on every thread
      if (l == 0) {
        Z.noalias() += weight(params, l) * X;
      } else {
        Z.noalias() += weight(params, l) * h_[std::size_t(l) - 1].leftCols(n);
      }
      if (l + 1 < layers()) {
        bias_activate(Z, bias(params, l));  // one column at a time: bias and activation in L1
      } else {
        Z.colwise() += bias(params, l);
      }
    }
    return static_cast<const Matrix&>(h_.back()).leftCols(n);
  }

  /// Hidden or output activations of layer l from the last forward() (out_size(l) x n).
  ConstBlock activations(int l, Eigen::Index n) const noexcept {
    return h_[std::size_t(l)].leftCols(n);
  }

  /// Reverse pass after forward(params, X) on the same X: given dY = dLoss/dY (outputs x n),
  /// writes dLoss/dparams into `grads` (overwritten, same layout as params). When dX is non-null
  /// it receives dLoss/dX (inputs x n).
  template <typename DerivedX, typename DerivedG>
  void backward(const Scalar* params, const Eigen::MatrixBase<DerivedX>& X,
                const Eigen::MatrixBase<DerivedG>& dY, Scalar* grads,
                Matrix* dX = nullptr) noexcept {
    const Eigen::Index n = X.cols();
    AEROMANIP_ASSERT(dY.rows() == outputs() && dY.cols() == n);
    g_.back().leftCols(n) = dY;
    for (int l = layers() - 1; l >= 0; --l) {
      auto G = g_[std::size_t(l)].leftCols(n);  // dLoss / dZ_l
      WeightGradMap dW(grads + weight_offset(l), out_size(l), in_size(l));
      BiasGradMap db(grads + bias_offset(l), out_size(l));
      if (l == 0) {
        dW.noalias() = G * X.transpose();
      } else {
        dW.noalias() = G * h_[std::size_t(l) - 1].leftCols(n).transpose();
      }
      db.noalias() = G.rowwise().sum();
      if (l > 0) {
        auto Gp = g_[std::size_t(l) - 1].leftCols(n);
        zero_columns(Gp);
        Gp.noalias() += weight(params, l).transpose() * G;
        activation_backward(h_[std::size_t(l) - 1].leftCols(n), Gp);
      } else if (dX != nullptr) {
        dX->noalias() = weight(params, 0).transpose() * G;
      }
    }
  }

 private:
  // f(j) for every column j < n: on the OpenMP team when the build has OpenMP and the batch is
  // wide (inside another parallel region, e.g. a rollout block, on the calling thread alone), in
  // turn otherwise. Column-wise work only, so the results are the same either way.
  template <typename F>
  static void for_each_column(Eigen::Index n, F&& f) noexcept {
#if defined(_OPENMP)
#pragma omp parallel for schedule(static) if (n >= 256)
#endif
    for (Eigen::Index j = 0; j < n; ++j) f(j);
  }

  template <typename Block>
  static void zero_columns(Block& Z) noexcept {
    for_each_column(Z.cols(), [&Z](Eigen::Index j) { Z.col(j).setZero(); });
  }

  // Z = act(Z + b), column by column (a column stays in L1 between the two operations).
  template <typename Block>
  void bias_activate(Block& Z, const BiasMap& b) const noexcept {
    const auto ba = b.array();
    for_each_column(Z.cols(), [&](Eigen::Index j) {
      auto a = Z.col(j).array();
      switch (activation_) {
        case Activation::kElu:
          a += ba;
          detail::elu(elu_kernel_, Z.col(j).data(), Z.rows());
          break;
        case Activation::kRelu:
          a = (a + ba).max(Scalar(0));
          break;
        case Activation::kTanh:
          a = (a + ba).tanh();
          break;
        case Activation::kIdentity:
          a += ba;
          break;
      }
    });
  }

  // G *= activation'(z), with z recovered from the activation output H.
  template <typename BlockH, typename BlockG>
  void activation_backward(const BlockH& H, BlockG&& G) const noexcept {
    if (activation_ == Activation::kIdentity) return;
    for_each_column(G.cols(), [&](Eigen::Index j) {
      auto g = G.col(j).array();
      const auto h = H.col(j).array();
      switch (activation_) {
        case Activation::kElu:
          g *= h.min(Scalar(0)) + Scalar(1);  // 1 for h > 0, exp(z) = h + 1 otherwise
          break;
        case Activation::kRelu:
          g *= (h > Scalar(0)).template cast<Scalar>();
          break;
        case Activation::kTanh:
          g *= Scalar(1) - h.square();
          break;
        case Activation::kIdentity:
          break;
      }
    });
  }

  std::vector<int> sizes_;
  std::vector<std::size_t> offsets_;
  Activation activation_ = Activation::kElu;
  EluKernel elu_kernel_ = select_elu_kernel<Scalar>();
  int max_batch_ = 0;
  std::vector<Matrix> h_;  // per layer: post-activation outputs (the last: linear output)
  std::vector<Matrix> g_;  // per layer: dLoss / d(pre-activation)
};

}  // namespace learning
}  // namespace aeromanip
