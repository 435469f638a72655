// The timing harness of bench_policy (harness.hpp).
#include "harness.hpp"

namespace bench {
namespace {

using Clock = std::chrono::steady_clock;

double time_per_call(const std::function<void()>& f, long iters) {
  const auto t0 = Clock::now();
  for (long i = 0; i < iters; ++i) f();
  return std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / double(iters);
}

}  // namespace

void run_rows(std::vector<Row>& rows, int rounds, int cold_samples, void (*flush)()) {
  std::vector<long> iters(rows.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int w = 0; w < 200; ++w) rows[r].call();
    const double t = time_per_call(rows[r].call, 200);
    iters[r] = std::max(1L, long(5e4 / std::max(t, 1.0)));
  }
  std::vector<std::vector<double>> warm(rows.size()), cold(rows.size());
  for (int k = 0; k < rounds; ++k) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (int b = 0; b < 25; ++b) warm[r].push_back(time_per_call(rows[r].call, iters[r]));
    }
  }
  for (int k = 0; k < cold_samples; ++k) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      flush();
      const auto t0 = Clock::now();
      rows[r].call();
      cold[r].push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count());
    }
  }
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r].warm_ns = median(warm[r]);
    rows[r].cold_ns = median(cold[r]);
  }
}

}  // namespace bench
