#pragma once
// The timing harness of bench_policy: every variant is a Row with a call; run_rows() times them
// all in one process, interleaved round by round (warm) and each after a cache flush (cold), and
// stores medians.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace bench {

template <class T>
inline void escape(T* p) {
  asm volatile("" : : "g"(p) : "memory");
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}

struct Row {
  std::string name;
  std::string json_key;  ///< e.g. "ours_f32_ns"; the cold figure is reported as "..._cold_ns"
  std::function<void()> call;
  double warm_ns = 0.0;
  double cold_ns = 0.0;
};

/// Warm: `rounds` rounds interleaving all rows; each round times 25 short batches (~50 us) per
/// row (medians of batches are robust to the preemption a shared 2-core machine causes). Cold:
/// `cold_samples` single calls per row, each after flush(). Medians into warm_ns / cold_ns.
void run_rows(std::vector<Row>& rows, int rounds, int cold_samples, void (*flush)());

}  // namespace bench
