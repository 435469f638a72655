#pragma once
// The ELU of the training networks' hidden layers, z <- elu(z) in place on one column of a batch,
// with a kernel chosen at run time on x86-64 for builds that do not target AVX2.
//
// Why: in a build for generic x86-64 (SSE2, the default preset) Eigen evaluates exp() on 4-wide
// packets without SSE4.1's rounding instruction, and the ELU of the forward passes then costs
// more than the rest of a PPO update outside the GEMMs (docs/learning.md, "Speed"). A build that
// targets AVX2 or wider (the native preset) uses Eigen's own vectorised exp and never reaches the
// run-time kernel. Outside x86-64 with GCC or Clang (e.g. the firmware targets) only Eigen's
// path exists.
//
// The AVX2 + FMA kernel evaluates exp(min(z, 0)) with the Cephes single-precision scheme: range
// reduction x = n ln2 + f with n = round(x / ln2) and ln2 split in two parts, a degree-5
// polynomial for (e^f - 1 - f) / f^2 on |f| <= ln2 / 2, and the scale 2^n built in the exponent
// bits. Its error is within 2 ulp of e^x (tests/learning/test_elu_kernel.cpp measures it against
// double precision), the same order as Eigen's pexp. Inputs below -87.33 are clamped to it
// (e^x is then below the smallest normal float and elu is -1 to float precision). NaN
// propagates. Results of one build on one machine are deterministic; a generic build on an AVX2
// machine and on a machine without AVX2 differ in the last bits of the ELU. Define
// AEROMANIP_NO_RUNTIME_DISPATCH to keep Eigen's path everywhere.

#include <Eigen/Core>
#include <cstddef>
#include <type_traits>

#if (defined(__x86_64__) || defined(_M_X64)) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(__AVX2__) && !defined(AEROMANIP_NO_RUNTIME_DISPATCH)
#define AEROMANIP_ELU_RUNTIME_DISPATCH 1
#include <immintrin.h>
#else
#define AEROMANIP_ELU_RUNTIME_DISPATCH 0
#endif

namespace aeromanip {
namespace learning {

/// The kernels a build can use for the ELU of one column.
enum class EluKernel {
  kEigen,  ///< Eigen's vectorised exp, for the instruction set the build targets
  kAvx2,   ///< an AVX2 + FMA kernel (below) (float, generic x86-64 builds on an AVX2 CPU)
};

/// The kernel this build uses for Scalar on this CPU (decided once, at init time).
template <typename Scalar>
inline EluKernel select_elu_kernel() noexcept {
#if AEROMANIP_ELU_RUNTIME_DISPATCH
  __builtin_cpu_init();  // safe to repeat; needed if this runs inside a static initialiser
  if (std::is_same<Scalar, float>::value && __builtin_cpu_supports("avx2") &&
      __builtin_cpu_supports("fma")) {
    return EluKernel::kAvx2;
  }
#endif
  return EluKernel::kEigen;
}

/// A short name of the kernel, for reports ("eigen", "avx2 (run-time)").
inline const char* elu_kernel_name(EluKernel k) noexcept {
  return k == EluKernel::kAvx2 ? "avx2 (run-time)" : "eigen";
}

/// True where `k` can run for Scalar in this build on this CPU.
template <typename Scalar>
inline bool elu_kernel_available(EluKernel k) noexcept {
  return k == EluKernel::kEigen || select_elu_kernel<Scalar>() == k;
}

namespace detail {

/// z[i] = elu(z[i]) for i < n, with Eigen's exp (the reference path, any Scalar).
template <typename Scalar>
inline void elu_eigen(Scalar* z, std::ptrdiff_t n) noexcept {
  Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>> a(z, n);
  a = a.max(Scalar(0)) + (a.min(Scalar(0)).exp() - Scalar(1));
}

#if AEROMANIP_ELU_RUNTIME_DISPATCH
// One 8-wide step of the AVX2 + FMA kernel: elu(v).
__attribute__((target("avx2,fma"))) inline __m256 elu8_avx2(__m256 v) noexcept {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 one = _mm256_set1_ps(1.0f);
  // Operand order keeps NaN: _mm256_min/max_ps return the second operand when either is NaN.
  __m256 x = _mm256_min_ps(zero, v);
  x = _mm256_max_ps(_mm256_set1_ps(-87.3365402f), x);  // e^x >= 2^-126 (smallest normal)
  const __m256 r = _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504088896341f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 f = _mm256_fnmadd_ps(r, _mm256_set1_ps(0.693359375f), x);  // x - r ln2 (high part)
  f = _mm256_fnmadd_ps(r, _mm256_set1_ps(-2.12194440e-4f), f);      // ... (low part)
  __m256 p = _mm256_set1_ps(1.9875691500e-4f);
  p = _mm256_fmadd_ps(p, f, _mm256_set1_ps(1.3981999507e-3f));
  p = _mm256_fmadd_ps(p, f, _mm256_set1_ps(8.3334519073e-3f));
  p = _mm256_fmadd_ps(p, f, _mm256_set1_ps(4.1665795894e-2f));
  p = _mm256_fmadd_ps(p, f, _mm256_set1_ps(1.6666665459e-1f));
  p = _mm256_fmadd_ps(p, f, _mm256_set1_ps(5.0000001201e-1f));
  const __m256 e = _mm256_add_ps(_mm256_fmadd_ps(_mm256_mul_ps(p, f), f, f), one);  // e^f
  const __m256i n = _mm256_cvtps_epi32(r);                                          // in [-126, 0]
  const __m256 scale =
      _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(n, _mm256_set1_epi32(127)), 23));
  // max(v, 0) + (e^x - 1); for v > 0, x = 0 gives e^x - 1 = 0 exactly and h = v.
  return _mm256_add_ps(_mm256_max_ps(zero, v), _mm256_fmsub_ps(e, scale, one));
}

/// z[i] = elu(z[i]) for i < n, AVX2 + FMA; the tail goes through the same arithmetic.
__attribute__((target("avx2,fma"))) inline void elu_avx2(float* z, std::ptrdiff_t n) noexcept {
  std::ptrdiff_t i = 0;
  for (; i + 8 <= n; i += 8) _mm256_storeu_ps(z + i, elu8_avx2(_mm256_loadu_ps(z + i)));
  if (i < n) {
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(int(n - i)), lane);
    _mm256_maskstore_ps(z + i, mask, elu8_avx2(_mm256_maskload_ps(z + i, mask)));
  }
}
#endif

/// z[i] = elu(z[i]) for i < n with the given kernel (kAvx2 only where select_elu_kernel()
/// returned it).
template <typename Scalar>
inline void elu(EluKernel kernel, Scalar* z, std::ptrdiff_t n) noexcept {
#if AEROMANIP_ELU_RUNTIME_DISPATCH
  if constexpr (std::is_same<Scalar, float>::value) {
    if (kernel == EluKernel::kAvx2) {
      elu_avx2(z, n);
      return;
    }
  }
#endif
  (void)kernel;
  elu_eigen(z, n);
}

}  // namespace detail
}  // namespace learning
}  // namespace aeromanip
