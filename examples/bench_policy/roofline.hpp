#pragma once
// The roofline probe of bench_policy: this CPU's FMA peak (AVX-512 / AVX2 kernels) and the read
// bandwidth of a buffer of a given size, warm (resident) and cold (after a 64 MiB cache flush),
// measured in the same run as the variants because a shared machine drifts between runs.
#include <cstddef>

namespace bench {

struct MachineFigures {
  double peak_avx512_flops = 0.0;   ///< best of 10 runs; NaN without AVX-512
  double peak_avx2_flops = 0.0;     ///< best of 10 runs; NaN without AVX2 + FMA
  double bandwidth_warm_Bps = 0.0;  ///< 90th percentile of 400 passes over the buffer
  double bandwidth_cold_Bps = 0.0;  ///< median of 15 passes, each after a 64 MiB flush
  /// The peak used by the roofline: AVX-512 when present, else AVX2.
  double peak_flops() const;
  /// max(flops / peak, bytes / bandwidth) in ns, warm or cold.
  double roofline_ns(double flops, double bytes, bool cold) const;
};

/// Measure the figures for a working set of `bytes` (the weights' size).
MachineFigures measure_machine(std::size_t bytes);

/// Evict the caches: write one byte per line of a 64 MiB buffer.
void flush_caches();

}  // namespace bench
