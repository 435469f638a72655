// bench_policy: batch-1 latency of the paper's actor 33-512-256-128-10 (ELU), all variants in one
// process and one run, interleaved round by round; medians over rounds. See docs/mlp.md.
//
//   bench_policy [--json FILE] [--rounds N] [--cold-samples N]
//
// Rows: ours (aeromanip::Mlp float / double), the reference implementations of
// reference_mlps.hpp, libtorch nn::Sequential and chained addmm_out (1 thread, InferenceMode)
// when built with Torch, the full 100 Hz policy step; ratios to ours f32 and to the roofline
// max(FLOPs / peak FLOP/s, bytes / read bandwidth) of roofline.hpp, measured at start-up on this
// CPU. Warm = the same input, weights resident; cold = caches flushed before each call
// (harness.hpp). The table and the JSON file are written by report.hpp.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "harness.hpp"
#include "report.hpp"
#include "roofline.hpp"
#include "variants.hpp"

#ifndef AEROMANIP_BENCH_FLAGS
#define AEROMANIP_BENCH_FLAGS "unknown"
#endif

using namespace bench;

int main(int argc, char** argv) {
  std::string json_path;
  int rounds = 21, cold_samples = 41;
  CLI::App app{
      "bench_policy: batch-1 latency of the paper actor 33-512-256-128-10 (ELU) for our "
      "static MLP and its baselines, warm and cold, against the measured roofline"};
  app.add_option("--json", json_path, "also write every figure to this JSON file");
  app.add_option("--rounds", rounds, "warm rounds (each 25 batches of ~50 us per variant)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--cold-samples", cold_samples, "single calls after a cache flush per variant")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  auto v = std::make_unique<Variants>();
  v->print_agreement();

  ReportInput report;
  report.flags = AEROMANIP_BENCH_FLAGS;
  report.torch_description = v->torch_description();
  report.flops = double(OursF::flops());
  report.bytes = double(OursF::parameter_count() * sizeof(float));
  report.bytes_bf16 = double(OursBf16::parameter_bytes());
  report.small_flops = double(OursSmall::flops());
  report.small_bytes = double(OursSmall::parameter_count() * sizeof(float));
  report.machine = measure_machine(std::size_t(report.bytes));
  report.roofline_ns = report.machine.roofline_ns(report.flops, report.bytes, false);
  report.roofline_cold_ns = report.machine.roofline_ns(report.flops, report.bytes, true);
  run_rows(v->rows, rounds, cold_samples, flush_caches);
  report.rows = v->rows;
  report.first_small = v->first_small;
  report.rounds = rounds;
  report.cold_samples = cold_samples;
  print_report(report);
  if (!json_path.empty()) {
    if (!write_json(report, json_path)) {
      std::fprintf(stderr, "cannot write %s\n", json_path.c_str());
      return 1;
    }
    std::printf("wrote %s\n", json_path.c_str());
  }
  return 0;
}
