# bench_inner_loop: ns per update of each inner loop (delay-based estimator, cascaded PID, INDI)
# and of Mellinger + allocation, float and double (Google Benchmark; skipped if absent).
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "bench_inner_loop: Google Benchmark not found, skipping")
  return()
endif()
add_executable(bench_inner_loop main.cpp)
target_link_libraries(bench_inner_loop PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps benchmark::benchmark)
