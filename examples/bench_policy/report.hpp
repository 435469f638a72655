#pragma once
// The report of bench_policy: the readable table on stdout and the --json file.
#include <cstddef>
#include <string>
#include <vector>

#include "harness.hpp"
#include "roofline.hpp"

namespace bench {

struct ReportInput {
  std::vector<Row> rows;  ///< timed; rows [0, first_small) are the paper actor
  std::size_t first_small = 0;
  MachineFigures machine;
  double flops = 0.0, bytes = 0.0;              ///< paper actor, float32 parameters
  double bytes_bf16 = 0.0;                      ///< paper actor, bfloat16 parameters
  double small_flops = 0.0, small_bytes = 0.0;  ///< small actor
  double roofline_ns = 0.0, roofline_cold_ns = 0.0;
  int rounds = 0, cold_samples = 0;
  std::string flags;              ///< compile flags of the benchmark
  std::string torch_description;  ///< empty when built without libtorch
};

/// OpenBLAS's chosen kernel set ("n/a" when OpenBLAS is not loaded), and the mapped libblas.
std::string openblas_core();
std::string libblas_in_use();

void print_report(const ReportInput& in);
/// Returns false when the file cannot be written.
bool write_json(const ReportInput& in, const std::string& path);

}  // namespace bench
