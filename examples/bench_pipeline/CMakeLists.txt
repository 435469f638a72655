# bench_pipeline: ns per tick of the composed flight controller (delay-based estimator + paper
# actor), policy ticks and hold ticks, beside its parts, float and double (Google Benchmark;
# skipped if absent).
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "bench_pipeline: Google Benchmark not found, skipping")
  return()
endif()
add_executable(bench_pipeline main.cpp)
target_link_libraries(bench_pipeline PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps benchmark::benchmark)
