#pragma once
// Seeded, platform-independent random numbers for the simulation (domain randomisation, sensor
// noise, gusts). std::uniform_real_distribution / std::normal_distribution are implementation-
// defined, so a seed would not replay across standard libraries; this xoshiro256** generator
// (Blackman & Vigna), seeded through splitmix64, with our own uniform and Box-Muller normal,
// gives bit-identical sequences everywhere. No heap, no exceptions, trivially copyable.

#include <cmath>
#include <cstdint>

#include "aeromanip/core/config.hpp"

namespace aeromanip {
namespace sim {

/// xoshiro256** generator with Box-Muller normals: the same sequence on every platform for one
/// seed.
class Rng {
 public:
  /// Seeded as seed_with(seed).
  explicit Rng(std::uint64_t seed = 0) noexcept { seed_with(seed); }

  /// Restart the sequence from seed (state expanded by splitmix64).
  void seed_with(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& s : s_) s = splitmix64(x);
    has_spare_ = false;
  }

  /// Next 64 random bits.
  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5u, 7) * 9u;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform01() noexcept {
    return static_cast<double>(next_u64() >> 11) * (1.0 / 9007199254740992.0);
  }

  /// Uniform in [lo, hi).
  template <typename Scalar>
  Scalar uniform(Scalar lo, Scalar hi) noexcept {
    return lo + static_cast<Scalar>(uniform01()) * (hi - lo);
  }

  /// Standard normal (Box-Muller, the spare value is kept for the next call).
  template <typename Scalar>
  Scalar normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return static_cast<Scalar>(spare_);
    }
    double u1 = uniform01();
    while (u1 <= 0.0) u1 = uniform01();
    const double u2 = uniform01();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double th = 2.0 * 3.141592653589793 * u2;
    spare_ = r * std::sin(th);
    has_spare_ = true;
    return static_cast<Scalar>(r * std::cos(th));
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) noexcept {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::uint64_t s_[4] = {0, 0, 0, 0};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace sim
}  // namespace aeromanip
