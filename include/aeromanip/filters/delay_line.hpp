#pragma once
// Fixed-capacity delay line (ring buffer in std::array) for the delay-based estimator: it holds
// the last Capacity samples of an N-vector and returns the one pushed `delay` pushes ago
// (delay 0 = the newest). It refuses non-finite samples (push() returns false and the buffer is
// unchanged), so nothing non-finite can ever come back out of it. size() counts valid samples
// since reset(); callers check has(delay) before trusting a delayed value. No heap.

#include <Eigen/Core>
#include <array>
#include <cstddef>

#include "aeromanip/core/config.hpp"

namespace aeromanip {

/// Ring buffer of the last Capacity N-vectors (see the header comment).
template <typename Scalar, int N, int Capacity>
class DelayLine {
  static_assert(Capacity >= 1, "DelayLine needs at least one slot");

 public:
  /// N-channel sample.
  using Vector = Eigen::Matrix<Scalar, N, 1>;

  /// Empty the buffer (size() = 0).
  void reset() noexcept {
    head_ = 0;
    size_ = 0;
    for (auto& v : buf_) v.setZero();
  }

  /// Append a sample; false (nothing stored) if it is not finite.
  bool push(const Vector& x) noexcept {
    if (!x.allFinite()) return false;
    head_ = (head_ + 1) % static_cast<std::size_t>(Capacity);
    buf_[head_] = x;
    if (size_ < Capacity) ++size_;
    return true;
  }

  /// True when a sample `delay` pushes old exists.
  bool has(int delay) const noexcept { return delay >= 0 && delay < size_; }

  /// The sample pushed `delay` pushes ago (0 = newest); zero if it does not exist.
  const Vector& at(int delay) const noexcept {
    if (!has(delay)) return zero_;
    const std::size_t cap = static_cast<std::size_t>(Capacity);
    return buf_[(head_ + cap - static_cast<std::size_t>(delay)) % cap];
  }

  /// Number of valid samples since reset(), at most Capacity.
  int size() const noexcept { return size_; }
  /// The fixed capacity.
  static constexpr int capacity() noexcept { return Capacity; }

 private:
  std::array<Vector, static_cast<std::size_t>(Capacity)> buf_{};
  std::size_t head_ = 0;
  int size_ = 0;
  Vector zero_ = Vector::Zero();
};

}  // namespace aeromanip
