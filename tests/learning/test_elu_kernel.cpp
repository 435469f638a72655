// The ELU kernels of the training networks (learning/elu_kernel.hpp) against expm1 in double
// precision over a dense sweep of float inputs, against each other, and through a BatchedMlp
// forward pass; the edge cases (positive inputs exact, NaN, infinities, underflow) and the
// masked tail of the AVX2 kernel.
//
// Error bound. For z <= 0 both kernels compute h = e^z - 1 as (e^z rounded) - 1 with one final
// rounding. e^z lies in (0, 1], where an ulp is at most 2^-24 (2^-23 only at e^z = 1, i.e. z = 0,
// where the result is exact), and Cephes' and Eigen's single-precision exp are within 2 ulp; the
// final subtraction adds at most half an ulp of |h| < 1, i.e. 2^-25. Hence
//   |h - expm1(z)| <= 2 * 2^-24 + 2^-25 = 2^-23 + 2^-25 ~= 1.49e-7
// for every z <= 0. (A relative bound does not hold near z = 0: e^z - 1 cancels there, as in
// Eigen's path; expm1 would not, but torch's ELU forward on CPU also uses exp - 1.)
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "aeromanip/learning/batched_mlp.hpp"
#include "aeromanip/learning/elu_kernel.hpp"
#include "aeromanip/sim/random.hpp"

namespace {

using aeromanip::Activation;
using namespace aeromanip::learning;

constexpr double kBound = 1.0 / 8388608.0 + 1.0 / 33554432.0;  // 2^-23 + 2^-25

std::vector<EluKernel> available_kernels() {
  std::vector<EluKernel> k{EluKernel::kEigen};
  if (elu_kernel_available<float>(EluKernel::kAvx2)) k.push_back(EluKernel::kAvx2);
  return k;
}

// Every 97th float from -0 down to -90 (about 11 million inputs, each binade sampled densely).
std::vector<float> negative_sweep() {
  std::vector<float> z;
  for (std::uint32_t u = 0x80000000u;; u += 97u) {
    float x;
    std::memcpy(&x, &u, sizeof x);
    if (x < -90.0f) break;
    z.push_back(x);
  }
  return z;
}

}  // namespace

TEST_CASE("ELU kernels are within 2^-23 + 2^-25 of expm1 for every sampled z <= 0",
          "[learning][elu]") {
  const std::vector<float> z = negative_sweep();
  REQUIRE(z.size() > 10'000'000);
  for (const EluKernel k : available_kernels()) {
    DYNAMIC_SECTION("kernel " << elu_kernel_name(k)) {
      std::vector<float> h = z;
      detail::elu(k, h.data(), std::ptrdiff_t(h.size()));
      double worst = 0.0;
      float worst_z = 0.0f;
      for (std::size_t i = 0; i < z.size(); ++i) {
        const double err = std::abs(double(h[i]) - std::expm1(double(z[i])));
        if (err > worst) {
          worst = err;
          worst_z = z[i];
        }
      }
      INFO("worst |h - expm1(z)| = " << worst << " at z = " << worst_z);
      CHECK(worst <= kBound);
      // the bound is not loose by orders of magnitude: both kernels round somewhere
      CHECK(worst > 1e-9);
    }
  }
}

TEST_CASE("ELU kernels: positive inputs exact, NaN kept, infinities and underflow defined",
          "[learning][elu]") {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const EluKernel k : available_kernels()) {
    DYNAMIC_SECTION("kernel " << elu_kernel_name(k)) {
      std::vector<float> z = {1.25f,  2.0f, 3e30f, 1e-30f, 0.0f,     -0.0f, -100.0f,
                              -1e30f, -inf, inf,   nan,    1.5e-45f, -88.0f};
      std::vector<float> h = z;
      detail::elu(k, h.data(), std::ptrdiff_t(h.size()));
      CHECK(h[0] == 1.25f);  // z > 0: exactly z
      CHECK(h[1] == 2.0f);
      CHECK(h[2] == 3e30f);
      CHECK(h[3] == 1e-30f);
      CHECK(h[4] == 0.0f);
      CHECK(h[5] == 0.0f);
      CHECK(h[6] == -1.0f);  // e^-100 is far below the float spacing at -1
      CHECK(h[7] == -1.0f);
      CHECK(h[8] == -1.0f);
      CHECK(h[9] == inf);
      CHECK(std::isnan(h[10]));  // a diverged network stays visible to the trainer's checks
      CHECK(h[11] == 1.5e-45f);  // the smallest subnormal
      CHECK(std::abs(double(h[12]) - std::expm1(-88.0)) <= kBound);
    }
  }
}

TEST_CASE("ELU kernels agree with each other, and the AVX2 tail is the same arithmetic",
          "[learning][elu]") {
  if (!elu_kernel_available<float>(EluKernel::kAvx2)) {
    // builds that target AVX2 themselves, other CPUs and other architectures have Eigen's only
    CHECK(select_elu_kernel<float>() == EluKernel::kEigen);
    BatchedMlp<float> net;
    CHECK_FALSE(net.set_elu_kernel(EluKernel::kAvx2));
    CHECK(net.elu_kernel() == EluKernel::kEigen);
    return;
  }
  CHECK(select_elu_kernel<float>() == EluKernel::kAvx2);
  CHECK_FALSE(elu_kernel_available<double>(EluKernel::kAvx2));  // float only
  aeromanip::sim::Rng rng(11);
  const int n = 4099;  // 512 full packets and a tail of 3
  std::vector<float> z(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) z[std::size_t(i)] = float(rng.uniform(-12.0, 6.0));
  std::vector<float> he = z, ha = z;
  detail::elu(EluKernel::kEigen, he.data(), n);
  detail::elu(EluKernel::kAvx2, ha.data(), n);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst, std::abs(double(ha[std::size_t(i)]) - double(he[std::size_t(i)])));
  }
  CHECK(worst <= 2.0 * kBound);  // each within kBound of the exact value

  // Lengths 1..17 from every offset 0..7: the same values as the long call (the masked tail runs
  // the packet arithmetic), and nothing past the end is written.
  for (int len = 1; len <= 17; ++len) {
    for (int off = 0; off < 8; ++off) {
      std::vector<float> part(z.begin() + off, z.begin() + off + len + 8);
      const float sentinel = -12345.0f;
      for (int i = len; i < len + 8; ++i) part[std::size_t(i)] = sentinel;
      detail::elu(EluKernel::kAvx2, part.data(), len);
      for (int i = 0; i < len; ++i) CHECK(part[std::size_t(i)] == ha[std::size_t(off + i)]);
      for (int i = len; i < len + 8; ++i) CHECK(part[std::size_t(i)] == sentinel);
    }
  }
}

TEST_CASE("BatchedMlp forward gives the same activations with every available ELU kernel",
          "[learning][elu]") {
  BatchedMlp<float> net;
  REQUIRE(net.init({7, 21, 13, 3}, Activation::kElu, 37));  // widths that leave tails
  aeromanip::sim::Rng rng(5);
  std::vector<float> params(net.parameter_count());
  net.initialize(params.data(), rng, 2.0f);
  BatchMatrix<float> x(7, 37);
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = float(3.0 * rng.normal<double>());
  REQUIRE(net.set_elu_kernel(EluKernel::kEigen));
  const BatchMatrix<float> ref_out = net.forward(params.data(), x);
  const BatchMatrix<float> ref0 = net.activations(0, 37);
  CHECK((ref0.array() < 0.0f).any());  // the negative branch is exercised
  // Propagated difference: layer 1 differs by at most 2 kBound per entry; a layer with m inputs
  // and |w| <= g / sqrt(m) (torch's default bound, gain g on the last layer) multiplies it by at
  // most m g / sqrt(m) = g sqrt(m), the ELU is 1-Lipschitz, and the kernels' own rounding on
  // layer 2 adds 2 kBound. Summation order is the same on both sides.
  const double d1 = 2.0 * kBound;
  const double d2 = std::sqrt(21.0) * d1 + 2.0 * kBound;
  const double d3 = 2.0 * std::sqrt(13.0) * d2;
  for (const EluKernel k : available_kernels()) {
    DYNAMIC_SECTION("kernel " << elu_kernel_name(k)) {
      REQUIRE(net.set_elu_kernel(k));
      CHECK(net.elu_kernel() == k);
      const BatchMatrix<float> out = net.forward(params.data(), x);
      const BatchMatrix<float> a0 = net.activations(0, 37);
      CHECK(double((a0 - ref0).cwiseAbs().maxCoeff()) <= d1);
      CHECK(double((out - ref_out).cwiseAbs().maxCoeff()) <=
            d3 * 1.01);  // 1 %: products' round-off
    }
  }
}
