// bench_policy: batch-1 latency of the paper's actor 33-512-256-128-10 (ELU), all variants in one
// process and one run, interleaved round by round; medians over rounds. See docs/mlp.md.
//
//   bench_policy [--json FILE] [--rounds N] [--cold-samples N]
//
// Rows: ours (aeromanip::Mlp float / double), a naive loop, Eigen with dynamic matrices, Eigen
// fixed-size (Map over aligned storage), libtorch nn::Sequential and chained addmm_out (1
// thread, InferenceMode) when built with Torch; ratios to ours f32 and to the roofline
// max(FLOPs / peak FLOP/s, bytes / read bandwidth), with peak and bandwidth measured at start-up
// on this CPU (AVX-512 / AVX2 FMA kernels, warm working set of the weights' size, cold = after a
// 64 MiB cache flush). Warm = the same input, weights resident; cold = caches flushed before each
// call.
#include <dlfcn.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "aeromanip/policy/mlp.hpp"
#ifdef AEROMANIP_BENCH_HAVE_TORCH
#include "torch_baseline.hpp"
#endif
#ifdef AEROMANIP_BENCH_POLICY_STEP
#include "policy_step.hpp"
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define BENCH_X86 1
#endif

#ifndef AEROMANIP_BENCH_FLAGS
#define AEROMANIP_BENCH_FLAGS "unknown"
#endif

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kSizes[] = {33, 512, 256, 128, 10};
constexpr int kLayers = 4;

template <class T>
inline void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

// ---------------------------------------------------------------- machine peak / bandwidth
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
void flush_caches() {
  auto& b = flush_buffer();
  for (std::size_t i = 0; i < b.size(); i += 64) b[i] = char(b[i] + 1);
  escape(b.data());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}

// ---------------------------------------------------------------- variants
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
// The smaller actor of MACHINE_NOTES, reported in a second table.
constexpr int kSmallSizes[] = {33, 128, 128, 64, 10};
using OursSmall = aeromanip::Mlp<float, aeromanip::Activation::kElu, 33, 128, 128, 64, 10>;
using OursD = aeromanip::Mlp<double, aeromanip::Activation::kElu, 33, 512, 256, 128, 10>;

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

struct Row {
  std::string name;
  std::string json_key;
  std::function<void()> call;
  double warm_ns;
  double cold_ns;
  std::vector<double> warm_samples;
};

double time_per_call(const std::function<void()>& f, long iters) {
  const auto t0 = Clock::now();
  for (long i = 0; i < iters; ++i) f();
  return std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / double(iters);
}

std::string libblas_in_use() {
  std::ifstream maps("/proc/self/maps");
  std::string line, found;
  while (std::getline(maps, line)) {
    if (line.find("libblas") != std::string::npos || line.find("openblas") != std::string::npos) {
      found = line.substr(line.find('/'));
      if (found.find("openblas") != std::string::npos) break;
    }
  }
  return found.empty() ? "none loaded" : found;
}

// OpenBLAS picks its kernels at run time; 0.3.21 does not know every new CPU (it reports what it
// chose through openblas_get_corename). Found with dlsym so nothing links OpenBLAS directly.
std::string openblas_core() {
  using Fn = char* (*)();
  void* sym = dlsym(RTLD_DEFAULT, "openblas_get_corename");
  if (sym == nullptr) return "n/a";
  Fn f;
  std::memcpy(&f, &sym, sizeof(f));
  return f();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.1f", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::string json_path;
  int rounds = 21, cold_samples = 41;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (a == "--rounds" && i + 1 < argc) {
      rounds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--cold-samples" && i + 1 < argc) {
      cold_samples = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: %s [--json FILE] [--rounds N] [--cold-samples N]\n", argv[0]);
      return 2;
    }
  }

  const Weights W = random_weights();
  auto ours_f = std::make_unique<OursF>();
  auto ours_d = std::make_unique<OursD>();
  for (int l = 0; l < kLayers; ++l) {
    ours_f->set_layer(l, W.w[std::size_t(l)].data(), W.b[std::size_t(l)].data());
    std::vector<double> wd(W.w[std::size_t(l)].begin(), W.w[std::size_t(l)].end());
    std::vector<double> bd(W.b[std::size_t(l)].begin(), W.b[std::size_t(l)].end());
    ours_d->set_layer(l, wd.data(), bd.data());
  }
  Naive naive{&W, {}, {}};
  EigenDynamic eig_dyn(W);
  auto eig_fix = std::make_unique<EigenFixed>(W);

  alignas(64) float xf[33];
  alignas(64) double xd[33];
  std::mt19937 g(7u);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (int i = 0; i < 33; ++i) {
    xf[i] = nd(g);
    xd[i] = double(xf[i]);
  }
  alignas(64) float yf[10];
  alignas(64) double yd[10];

  std::vector<Row> rows;
  rows.push_back({"ours f32 (aeromanip::Mlp)",
                  "ours_f32_ns",
                  [&] {
                    ours_f->forward(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"ours f64",
                  "ours_f64_ns",
                  [&] {
                    ours_d->forward(xd, yd);
                    escape(yd);
                  },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"naive loop f32",
                  "naive_ns",
                  [&] {
                    naive.forward(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"Eigen dynamic f32",
                  "eigen_dynamic_ns",
                  [&] {
                    eig_dyn.forward(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"Eigen fixed-size f32 (Map)",
                  "eigen_fixed_ns",
                  [&] {
                    eig_fix->forward(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
#ifdef AEROMANIP_BENCH_HAVE_TORCH
  std::vector<bench::LayerF32> tl;
  for (int l = 0; l < kLayers; ++l) {
    tl.push_back({kSizes[l], kSizes[l + 1], W.w[std::size_t(l)], W.b[std::size_t(l)]});
  }
  bench::TorchActor torch_actor(tl);
  rows.push_back({"libtorch nn::Sequential",
                  "libtorch_ns",
                  [&] {
                    torch_actor.forward_sequential(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"libtorch chained addmm_out",
                  "libtorch_addmm_ns",
                  [&] {
                    torch_actor.forward_addmm(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
#endif
#ifdef AEROMANIP_BENCH_POLICY_STEP
  PolicyStepBench step(W);
  rows.push_back({"100 Hz policy step f32 (obs+norm+MLP+decode)",
                  "policy_step_ns",
                  [&] { step.run(); },
                  0.0,
                  0.0,
                  {}});
  rows.push_back({"  of which observation (FK) + decode, no MLP",
                  "obs_decode_ns",
                  [&] { step.run_without_mlp(); },
                  0.0,
                  0.0,
                  {}});
#endif

  // Second table: the small actor 33-128-128-64-10 (ours vs libtorch), same harness.
  const Weights Ws = random_weights(kSmallSizes, 4);
  auto ours_small = std::make_unique<OursSmall>();
  for (int l = 0; l < 4; ++l) {
    ours_small->set_layer(l, Ws.w[std::size_t(l)].data(), Ws.b[std::size_t(l)].data());
  }
  const std::size_t first_small = rows.size();
  rows.push_back({"small actor 33-128-128-64-10: ours f32",
                  "small_ours_f32_ns",
                  [&] {
                    ours_small->forward(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
#ifdef AEROMANIP_BENCH_HAVE_TORCH
  std::vector<bench::LayerF32> tls;
  for (int l = 0; l < 4; ++l) {
    tls.push_back({kSmallSizes[l], kSmallSizes[l + 1], Ws.w[std::size_t(l)], Ws.b[std::size_t(l)]});
  }
  bench::TorchActor torch_small(tls);
  rows.push_back({"small actor: libtorch nn::Sequential",
                  "small_libtorch_ns",
                  [&] {
                    torch_small.forward_sequential(xf, yf);
                    escape(yf);
                  },
                  0.0,
                  0.0,
                  {}});
#endif

  // Cross-check: every f32 variant computes the same network (max |diff| to ours f32).
  float ref[10];
  ours_f->forward(xf, ref);
  std::printf("output agreement with ours f32 (max |diff|):");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].json_key == "policy_step_ns" || rows[r].json_key == "obs_decode_ns" ||
        r >= first_small) {
      continue;
    }
    std::fill(yf, yf + 10, 0.0f);
    std::fill(yd, yd + 10, 0.0);
    rows[r].call();
    double e = 0.0;
    for (int i = 0; i < 10; ++i) {
      const double v = rows[r].json_key == "ours_f64_ns" ? yd[i] : double(yf[i]);
      e = std::max(e, std::abs(v - double(ref[i])));
    }
    std::printf(" %s %.1e;", rows[r].json_key.c_str(), e);
  }
  std::printf("\n");

  // Machine figures.
  double peak512 = std::nan(""), peak256 = std::nan("");
#ifdef BENCH_X86
  if (__builtin_cpu_supports("avx512f")) {
    std::vector<double> s;
    for (int i = 0; i < 10; ++i) s.push_back(fma_peak_avx512(1000000));
    peak512 = *std::max_element(s.begin(), s.end());
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    std::vector<double> s;
    for (int i = 0; i < 10; ++i) s.push_back(fma_peak_avx2(1000000));
    peak256 = *std::max_element(s.begin(), s.end());
  }
#endif
  const double flops = double(OursF::flops());
  const double bytes = double(OursF::parameter_count() * sizeof(float));
  const std::size_t nfloat = (std::size_t(bytes) / 4 + 127) / 128 * 128;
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
  const double bw_warm = bw_w[bw_w.size() * 9 / 10], bw_cold = median(bw_c);
  const double peak = std::isfinite(peak512) ? peak512 : peak256;
  const double roof_warm = std::max(flops / peak, bytes / bw_warm) * 1e9;
  const double roof_cold = std::max(flops / peak, bytes / bw_cold) * 1e9;

  // Warm: rounds interleaving all variants; each round times 25 short batches (~50 us) per
  // variant. Medians of batches are robust to the preemption a shared 2-core machine causes.
  std::vector<long> iters(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int w = 0; w < 200; ++w) rows[r].call();
    const double t = time_per_call(rows[r].call, 200);
    iters[r] = std::max(1L, long(5e4 / std::max(t, 1.0)));
  }
  for (int k = 0; k < rounds; ++k) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (int b = 0; b < 25; ++b) {
        rows[r].warm_samples.push_back(time_per_call(rows[r].call, iters[r]));
      }
    }
  }
  // Cold: flush before every call, time one call.
  std::vector<std::vector<double>> cold(rows.size());
  for (int k = 0; k < cold_samples; ++k) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      flush_caches();
      const auto t0 = Clock::now();
      rows[r].call();
      cold[r].push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
    }
  }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r].warm_ns = median(rows[r].warm_samples);
    rows[r].cold_ns = median(cold[r]);
  }
  const double ours = rows[0].warm_ns, ours_cold = rows[0].cold_ns;

  std::printf("\nbench_policy: paper actor 33-512-256-128-10 ELU, batch 1\n");
  std::printf("compile flags: %s;", AEROMANIP_BENCH_FLAGS);
#if defined(__AVX512F__)
  std::printf(" ISA in use: AVX-512F%s\n",
#if defined(__FMA__)
              " + FMA"
#else
              ""
#endif
  );
#elif defined(__AVX2__)
  std::printf(" ISA in use: AVX2\n");
#else
  std::printf(" ISA in use: SSE2 baseline (no -march)\n");
#endif
#ifdef AEROMANIP_BENCH_HAVE_TORCH
  std::printf("%s; libblas mapped: %s; OpenBLAS core: %s (OPENBLAS_CORETYPE=%s)\n",
              torch_actor.description().c_str(), libblas_in_use().c_str(), openblas_core().c_str(),
              std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "unset");
#else
  std::printf("libtorch: not built (find_package(Torch) failed): libtorch rows are null\n");
#endif
  std::printf("network: %.0f FLOP (2 per multiply-add), %.0f bytes of f32 parameters\n", flops,
              bytes);
  std::printf(
      "CPU (measured now): FMA peak f32 (best of 10) AVX-512 %.1f GFLOP/s, AVX2 %.1f "
      "GFLOP/s; read bandwidth of a %.0f KiB set warm (p90) %.1f GB/s, cold (after 64 MiB "
      "flush, median) %.1f GB/s\n",
      peak512 * 1e-9, peak256 * 1e-9, bytes / 1024.0, bw_warm * 1e-9, bw_cold * 1e-9);
  std::printf("roofline = max(FLOP/peak, bytes/bandwidth): warm %.0f ns, cold %.0f ns\n\n",
              roof_warm, roof_cold);
  std::printf("| %-46s | %10s | %8s | %9s | %10s | %8s | %9s |\n", "variant", "warm ns", "x ours",
              "x roofline", "cold ns", "x ours", "x roofline");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|\n", std::string(48, '-').c_str(),
              std::string(12, '-').c_str(), std::string(10, '-').c_str(),
              std::string(11, '-').c_str(), std::string(12, '-').c_str(),
              std::string(10, '-').c_str(), std::string(11, '-').c_str());
  for (std::size_t i = 0; i < first_small; ++i) {
    const Row& r = rows[i];
    std::printf("| %-46s | %10.0f | %8.2f | %10.2f | %10.0f | %8.2f | %10.2f |\n", r.name.c_str(),
                r.warm_ns, r.warm_ns / ours, r.warm_ns / roof_warm, r.cold_ns,
                r.cold_ns / ours_cold, r.cold_ns / roof_cold);
  }
#ifndef AEROMANIP_BENCH_HAVE_TORCH
  std::printf("| %-46s | %10s | %8s | %10s | %10s | %8s | %10s |\n", "libtorch", "null", "-", "-",
              "null", "-", "-");
#endif
  {
    const double flops_s = double(OursSmall::flops());
    const double bytes_s = double(OursSmall::parameter_count() * sizeof(float));
    const double roof_s = std::max(flops_s / peak, bytes_s / bw_warm) * 1e9;
    std::printf(
        "\nsmall actor 33-128-128-64-10: %.0f FLOP, %.0f bytes, roofline (same peak and "
        "bandwidth) %.0f ns\n",
        flops_s, bytes_s, roof_s);
    for (std::size_t i = first_small; i < rows.size(); ++i) {
      std::printf("| %-46s | %10.0f | %8.2f | %10.2f | %10.0f | %8.2f |\n", rows[i].name.c_str(),
                  rows[i].warm_ns, rows[i].warm_ns / rows[first_small].warm_ns,
                  rows[i].warm_ns / roof_s, rows[i].cold_ns,
                  rows[i].cold_ns / rows[first_small].cold_ns);
    }
  }
  std::printf(
      "(warm: median of %d rounds x 25 batches of ~50 us; cold: median of %d single calls "
      "after a 64 MiB flush)\n",
      rounds, cold_samples);

  if (!json_path.empty()) {
    std::ofstream js(json_path);
    js << "{\n  \"network\": \"33-512-256-128-10 elu\",\n  \"flags\": \"" << AEROMANIP_BENCH_FLAGS
       << "\",\n  \"openblas_core\": \"" << openblas_core()
       << "\",\n  \"flops\": " << json_number(flops) << ",\n  \"bytes\": " << json_number(bytes)
       << ",\n  \"peak_gflops_avx512\": " << json_number(peak512 * 1e-9)
       << ",\n  \"peak_gflops_avx2\": " << json_number(peak256 * 1e-9)
       << ",\n  \"bandwidth_warm_gbs\": " << json_number(bw_warm * 1e-9)
       << ",\n  \"bandwidth_cold_gbs\": " << json_number(bw_cold * 1e-9)
       << ",\n  \"roofline_ns\": " << json_number(roof_warm)
       << ",\n  \"roofline_cold_ns\": " << json_number(roof_cold);
    bool have_torch = false;
    for (const Row& r : rows) {
      js << ",\n  \"" << r.json_key << "\": " << json_number(r.warm_ns);
      std::string ck = r.json_key;
      ck.insert(ck.size() - 3, "_cold");
      js << ",\n  \"" << ck << "\": " << json_number(r.cold_ns);
      have_torch = have_torch || r.json_key == "libtorch_ns";
    }
    if (!have_torch) js << ",\n  \"libtorch_ns\": null,\n  \"libtorch_cold_ns\": null";
    js << "\n}\n";
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}
