#pragma once
// Test support: tolerances, seeded random samples, and a counting global allocator.
//
// The counting allocator interposes glibc's malloc family for every test executable (linked
// through aeromanip_test_support), so it sees operator new, std containers and Eigen alike.
// AllocationGuard counts allocations made on the current thread while it lives:
// REQUIRE(guard.count() == 0) proves a call is heap-free. Under AddressSanitizer counting is
// off (allocation_counting_enabled() is false) because the sanitizer owns malloc.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

namespace aeromanip_test {

/// Number of heap allocations performed on this thread since program start.
std::uint64_t allocation_count() noexcept;

/// False in sanitizer builds, where the counter cannot interpose malloc.
bool allocation_counting_enabled() noexcept;

/// Counts allocations on this thread during its lifetime.
class AllocationGuard {
 public:
  AllocationGuard() noexcept : start_(allocation_count()) {}
  std::uint64_t count() const noexcept { return allocation_count() - start_; }

 private:
  std::uint64_t start_;
};

/// Loose tolerance for comparing against independent references: ~1e3 epsilon, i.e. 1.2e-4 in
/// float and 2.2e-13 in double (a few hundred round-off steps of a chain of 3x3 products).
template <typename Scalar>
constexpr Scalar tol() {
  return Scalar(1000) * std::numeric_limits<Scalar>::epsilon();
}

/// Fixed-seed generator (never time-seeded).
inline std::mt19937_64& rng(std::uint64_t reseed = 0) {
  static std::mt19937_64 g(0x5eed5eedULL);
  if (reseed != 0) g.seed(reseed);
  return g;
}

template <typename Scalar>
inline Scalar uniform(Scalar lo, Scalar hi) {
  std::uniform_real_distribution<double> d(static_cast<double>(lo), static_cast<double>(hi));
  return static_cast<Scalar>(d(rng()));
}

template <typename Scalar, int N>
inline Eigen::Matrix<Scalar, N, 1> uniform_vector(Scalar lo, Scalar hi) {
  Eigen::Matrix<Scalar, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = uniform<Scalar>(lo, hi);
  return v;
}

/// Uniformly distributed unit quaternion (Shoemake), computed in double then cast.
template <typename Scalar>
inline Eigen::Quaternion<Scalar> random_quaternion() {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector4d v(n(rng()), n(rng()), n(rng()), n(rng()));
  v.normalize();
  return Eigen::Quaternion<Scalar>(static_cast<Scalar>(v(0)), static_cast<Scalar>(v(1)),
                                   static_cast<Scalar>(v(2)), static_cast<Scalar>(v(3)));
}

/// Random unit axis.
template <typename Scalar>
inline Eigen::Matrix<Scalar, 3, 1> random_axis() {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng()), n(rng()), n(rng()));
  v.normalize();
  return v.cast<Scalar>();
}

}  // namespace aeromanip_test
