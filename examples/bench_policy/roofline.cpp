// The roofline probe of bench_policy (roofline.hpp).
#include "roofline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "harness.hpp"
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define BENCH_X86 1
#endif

namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

#ifdef BENCH_X86
__attribute__((target("avx512f,fma"))) double fma_peak_avx512(long iters) {
  __m512 a[16];
  for (int i = 0; i < 16; ++i) a[i] = _mm512_set1_ps(1.0f + 1e-7f * float(i));
  const __m512 m = _mm512_set1_ps(0.999999f), c = _mm512_set1_ps(1e-7f);
  const auto t0 = Clock::now();
  for (long k = 0; k < iters; ++k) {
    for (int i = 0; i < 16; ++i) a[i] = _mm512_fmadd_ps(a[i], m, c);
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  alignas(64) float buf[16];
  float sink = 0.0f;
  for (int i = 0; i < 16; ++i) {
    _mm512_store_ps(buf, a[i]);
    for (float v : buf) sink += v;
  }
  escape(&sink);
  return double(iters) * 16.0 * 16.0 * 2.0 / s;
}
__attribute__((target("avx2,fma"))) double fma_peak_avx2(long iters) {
  __m256 a[12];
  for (int i = 0; i < 12; ++i) a[i] = _mm256_set1_ps(1.0f + 1e-7f * float(i));
  const __m256 m = _mm256_set1_ps(0.999999f), c = _mm256_set1_ps(1e-7f);
  const auto t0 = Clock::now();
  for (long k = 0; k < iters; ++k) {
    for (int i = 0; i < 12; ++i) a[i] = _mm256_fmadd_ps(a[i], m, c);
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  alignas(32) float buf[8];
  float sink = 0.0f;
  for (int i = 0; i < 12; ++i) {
    _mm256_store_ps(buf, a[i]);
    for (float v : buf) sink += v;
  }
  escape(&sink);
  return double(iters) * 12.0 * 8.0 * 2.0 / s;
}
__attribute__((target("avx512f"))) float read_pass_avx512(const float* p, std::size_t n) {
  // 8 independent accumulators: the loads, not the add latency, set the pace.
  __m512 s0 = _mm512_setzero_ps(), s1 = s0, s2 = s0, s3 = s0, s4 = s0, s5 = s0, s6 = s0, s7 = s0;
  for (std::size_t i = 0; i + 128 <= n; i += 128) {
    s0 = _mm512_add_ps(s0, _mm512_load_ps(p + i));
    s1 = _mm512_add_ps(s1, _mm512_load_ps(p + i + 16));
    s2 = _mm512_add_ps(s2, _mm512_load_ps(p + i + 32));
    s3 = _mm512_add_ps(s3, _mm512_load_ps(p + i + 48));
    s4 = _mm512_add_ps(s4, _mm512_load_ps(p + i + 64));
    s5 = _mm512_add_ps(s5, _mm512_load_ps(p + i + 80));
    s6 = _mm512_add_ps(s6, _mm512_load_ps(p + i + 96));
    s7 = _mm512_add_ps(s7, _mm512_load_ps(p + i + 112));
  }
  s0 = _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(s0, s1), _mm512_add_ps(s2, s3)),
                     _mm512_add_ps(_mm512_add_ps(s4, s5), _mm512_add_ps(s6, s7)));
  alignas(64) float b[16];
  _mm512_store_ps(b, s0);
  float t = 0.0f;
  for (float v : b) t += v;
  return t;
}
#endif

float read_pass(const float* p, std::size_t n) {
#ifdef BENCH_X86
  if (__builtin_cpu_supports("avx512f")) return read_pass_avx512(p, n);
#endif
  float s = 0.0f;
  for (std::size_t i = 0; i < n; ++i) s += p[i];
  return s;
}

std::vector<char>& flush_buffer() {
  static std::vector<char> buf(std::size_t(64) << 20, 1);
  return buf;
}

}  // namespace

void flush_caches() {
  auto& b = flush_buffer();
  for (std::size_t i = 0; i < b.size(); i += 64) b[i] = char(b[i] + 1);
  escape(b.data());
}

double MachineFigures::peak_flops() const {
  return std::isfinite(peak_avx512_flops) ? peak_avx512_flops : peak_avx2_flops;
}

double MachineFigures::roofline_ns(double flops, double bytes, bool cold) const {
  return std::max(flops / peak_flops(), bytes / (cold ? bandwidth_cold_Bps : bandwidth_warm_Bps)) *
         1e9;
}

MachineFigures measure_machine(std::size_t bytes) {
  MachineFigures m;
  m.peak_avx512_flops = std::nan("");
  m.peak_avx2_flops = std::nan("");
#ifdef BENCH_X86
  if (__builtin_cpu_supports("avx512f")) {
    std::vector<double> s;
    for (int i = 0; i < 10; ++i) s.push_back(fma_peak_avx512(1000000));
    m.peak_avx512_flops = *std::max_element(s.begin(), s.end());
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    std::vector<double> s;
    for (int i = 0; i < 10; ++i) s.push_back(fma_peak_avx2(1000000));
    m.peak_avx2_flops = *std::max_element(s.begin(), s.end());
  }
#endif
  const std::size_t nfloat = (bytes / 4 + 127) / 128 * 128;
  float* buf = static_cast<float*>(std::aligned_alloc(64, nfloat * 4));
  for (std::size_t i = 0; i < nfloat; ++i) buf[i] = 1e-3f * float(i % 7);
  std::vector<double> bw_w, bw_c;
  for (int i = 0; i < 400; ++i) {
    const auto t0 = Clock::now();
    float s = read_pass(buf, nfloat);
    const double t = std::chrono::duration<double>(Clock::now() - t0).count();
    escape(&s);
    if (i >= 3) bw_w.push_back(double(nfloat) * 4.0 / t);
  }
  for (int i = 0; i < 15; ++i) {
    flush_caches();
    const auto t0 = Clock::now();
    float s = read_pass(buf, nfloat);
    const double t = std::chrono::duration<double>(Clock::now() - t0).count();
    escape(&s);
    bw_c.push_back(double(nfloat) * 4.0 / t);
  }
  std::free(buf);
  // The roofline is what the hardware can do: best-of peak FLOP/s, and the 90th percentile of
  // the warm bandwidth samples (robust to the preemption of a shared machine, unlike the max);
  // cold bandwidth is the median (DRAM / L3 after a flush).
  std::sort(bw_w.begin(), bw_w.end());
  m.bandwidth_warm_Bps = bw_w[bw_w.size() * 9 / 10];
  m.bandwidth_cold_Bps = median(bw_c);
  return m;
}

}  // namespace bench
