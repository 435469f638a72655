// The report of bench_policy (report.hpp).
#include "report.hpp"

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace bench {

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

void print_report(const ReportInput& in) {
  const MachineFigures& m = in.machine;
  const double ours = in.rows[0].warm_ns, ours_cold = in.rows[0].cold_ns;
  std::printf("\nbench_policy: paper actor 33-512-256-128-10 ELU, batch 1\n");
  std::printf("compile flags: %s;", in.flags.c_str());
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
  if (!in.torch_description.empty()) {
    std::printf("%s; libblas mapped: %s; OpenBLAS core: %s (OPENBLAS_CORETYPE=%s)\n",
                in.torch_description.c_str(), libblas_in_use().c_str(), openblas_core().c_str(),
                std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "unset");
  } else {
    std::printf("libtorch: not built (find_package(Torch) failed): libtorch rows are null\n");
  }
  std::printf("network: %.0f FLOP (2 per multiply-add), %.0f bytes of f32 parameters\n", in.flops,
              in.bytes);
  std::printf(
      "CPU (measured now): FMA peak f32 (best of 10) AVX-512 %.1f GFLOP/s, AVX2 %.1f "
      "GFLOP/s; read bandwidth of a %.0f KiB set warm (p90) %.1f GB/s, cold (after 64 MiB "
      "flush, median) %.1f GB/s\n",
      m.peak_avx512_flops * 1e-9, m.peak_avx2_flops * 1e-9, in.bytes / 1024.0,
      m.bandwidth_warm_Bps * 1e-9, m.bandwidth_cold_Bps * 1e-9);
  std::printf("roofline = max(FLOP/peak, bytes/bandwidth): warm %.0f ns, cold %.0f ns\n",
              in.roofline_ns, in.roofline_cold_ns);
  std::printf(
      "bfloat16 weights: %.0f bytes, roofline warm %.0f ns, cold %.0f ns (the ratios below use "
      "the float32 roofline)\n\n",
      in.bytes_bf16, m.roofline_ns(in.flops, in.bytes_bf16, false),
      m.roofline_ns(in.flops, in.bytes_bf16, true));
  std::printf("| %-46s | %10s | %8s | %9s | %10s | %8s | %9s |\n", "variant", "warm ns", "x ours",
              "x roofline", "cold ns", "x ours", "x roofline");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|\n", std::string(48, '-').c_str(),
              std::string(12, '-').c_str(), std::string(10, '-').c_str(),
              std::string(11, '-').c_str(), std::string(12, '-').c_str(),
              std::string(10, '-').c_str(), std::string(11, '-').c_str());
  for (std::size_t i = 0; i < in.first_small; ++i) {
    const Row& r = in.rows[i];
    std::printf("| %-46s | %10.0f | %8.2f | %10.2f | %10.0f | %8.2f | %10.2f |\n", r.name.c_str(),
                r.warm_ns, r.warm_ns / ours, r.warm_ns / in.roofline_ns, r.cold_ns,
                r.cold_ns / ours_cold, r.cold_ns / in.roofline_cold_ns);
  }
  if (in.torch_description.empty()) {
    std::printf("| %-46s | %10s | %8s | %10s | %10s | %8s | %10s |\n", "libtorch", "null", "-", "-",
                "null", "-", "-");
  }
  const double roof_s = m.roofline_ns(in.small_flops, in.small_bytes, false);
  std::printf(
      "\nsmall actor 33-128-128-64-10: %.0f FLOP, %.0f bytes, roofline (same peak and "
      "bandwidth) %.0f ns\n",
      in.small_flops, in.small_bytes, roof_s);
  const Row& small = in.rows[in.first_small];
  for (std::size_t i = in.first_small; i < in.rows.size(); ++i) {
    const Row& r = in.rows[i];
    std::printf("| %-46s | %10.0f | %8.2f | %10.2f | %10.0f | %8.2f |\n", r.name.c_str(), r.warm_ns,
                r.warm_ns / small.warm_ns, r.warm_ns / roof_s, r.cold_ns,
                r.cold_ns / small.cold_ns);
  }
  std::printf(
      "(warm: median of %d rounds x 25 batches of ~50 us; cold: median of %d single calls "
      "after a 64 MiB flush)\n",
      in.rounds, in.cold_samples);
}

namespace {
// JSON has no NaN: a figure that was not measured (no AVX-512, no libtorch) is null.
nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}
}  // namespace

bool write_json(const ReportInput& in, const std::string& path) {
  const MachineFigures& m = in.machine;
  nlohmann::ordered_json js = {
      {"network", "33-512-256-128-10 elu"},
      {"flags", in.flags},
      {"openblas_core", openblas_core()},
      {"flops", in.flops},
      {"bytes", in.bytes},
      {"peak_gflops_avx512", number(m.peak_avx512_flops * 1e-9)},
      {"peak_gflops_avx2", number(m.peak_avx2_flops * 1e-9)},
      {"bandwidth_warm_gbs", number(m.bandwidth_warm_Bps * 1e-9)},
      {"bandwidth_cold_gbs", number(m.bandwidth_cold_Bps * 1e-9)},
      {"roofline_ns", number(in.roofline_ns)},
      {"roofline_cold_ns", number(in.roofline_cold_ns)},
      {"bytes_bf16", in.bytes_bf16},
      {"roofline_bf16_ns", number(m.roofline_ns(in.flops, in.bytes_bf16, false))},
      {"roofline_bf16_cold_ns", number(m.roofline_ns(in.flops, in.bytes_bf16, true))},
      {"libtorch_ns", nullptr},
      {"libtorch_cold_ns", nullptr}};
  for (const Row& r : in.rows) {
    std::string cold_key = r.json_key;
    cold_key.insert(cold_key.size() - 3, "_cold");  // "x_ns" -> "x_cold_ns"
    js[r.json_key] = number(r.warm_ns);
    js[cold_key] = number(r.cold_ns);
  }
  std::ofstream f(path);
  f << js.dump(2) << "\n";
  return bool(f);
}

}  // namespace bench
