# bench_train: one PPO minibatch update of the paper's actor and critic (8192 samples) and the
# rollout-side forward, ours against libtorch (when find_package(Torch) succeeds) in one run.
# Two builds of the same source, because the GEMM backend changes what Eigen compiles (every
# translation unit of a program must agree):
#   bench_train        Eigen hands its products to OpenBLAS (EIGEN_USE_BLAS), when found
#   bench_train_eigen  Eigen's own GEMM, parallel through OpenMP
# docs/learning.md has the measured table and the command. Skipped without Google Benchmark,
# CLI11 or nlohmann-json.
find_package(benchmark QUIET)
find_package(CLI11 QUIET)
find_package(nlohmann_json QUIET)
if(NOT benchmark_FOUND OR NOT CLI11_FOUND OR NOT nlohmann_json_FOUND)
  message(STATUS "bench_train: Google Benchmark, CLI11 or nlohmann-json not found, skipping")
  return()
endif()
find_package(OpenMP QUIET)
string(TOUPPER "${CMAKE_BUILD_TYPE}" bench_bt)
set(bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bench_bt}}")
if(AEROMANIP_NATIVE)
  string(APPEND bench_flags " -march=native")
endif()
string(STRIP "${bench_flags}" bench_flags)

find_package(Torch QUIET)
if(Torch_FOUND)
  # Torch's headers are slow and noisy: the peer lives in its own TU, without our warning set.
  add_library(bench_train_torch STATIC torch_peer.cpp)
  target_link_libraries(bench_train_torch PUBLIC ${TORCH_LIBRARIES})
  target_compile_features(bench_train_torch PUBLIC cxx_std_17)
  message(STATUS "bench_train: libtorch ${Torch_VERSION} peer enabled")
else()
  message(STATUS "bench_train: libtorch not found, its rows are skipped")
endif()

function(bench_train_variant name gemm)
  add_executable(${name} main.cpp)
  target_link_libraries(${name} PRIVATE aeromanip aeromanip_warnings benchmark::benchmark
                        CLI11::CLI11 nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
  target_compile_definitions(${name} PRIVATE "AEROMANIP_BENCH_FLAGS=\"${bench_flags}\""
                             "AEROMANIP_BENCH_GEMM=\"${gemm}\"")
  if(TARGET bench_train_torch)
    target_link_libraries(${name} PRIVATE bench_train_torch)
    target_compile_definitions(${name} PRIVATE AEROMANIP_BENCH_HAVE_TORCH=1)
  endif()
endfunction()

find_library(AEROMANIP_OPENBLAS NAMES openblas libopenblas.so.0)
if(AEROMANIP_OPENBLAS)
  bench_train_variant(bench_train "OpenBLAS (EIGEN_USE_BLAS)")
  target_compile_definitions(bench_train PRIVATE EIGEN_USE_BLAS)
  target_link_libraries(bench_train PRIVATE ${AEROMANIP_OPENBLAS})
  if(OpenMP_CXX_FOUND)
    target_link_libraries(bench_train PRIVATE OpenMP::OpenMP_CXX)
    bench_train_variant(bench_train_eigen "Eigen (OpenMP)")
    target_link_libraries(bench_train_eigen PRIVATE OpenMP::OpenMP_CXX)
  endif()
else()
  message(STATUS "bench_train: OpenBLAS not found, bench_train uses Eigen's own GEMM")
  if(OpenMP_CXX_FOUND)
    bench_train_variant(bench_train "Eigen (OpenMP)")
    target_link_libraries(bench_train PRIVATE OpenMP::OpenMP_CXX)
  else()
    bench_train_variant(bench_train "Eigen (1 thread)")
  endif()
endif()

if(AEROMANIP_BUILD_TESTS)
  # Bad sizes are refused at parse time with a message, before any network or environment is
  # built (a negative environment count once ended in std::length_error).
  add_test(NAME apps:bad:bench_train:policy_envs_multiple
           COMMAND bench_train --no-torch --policy-envs 300)
  add_test(NAME apps:bad:bench_train:policy_envs_negative
           COMMAND bench_train --no-torch --policy-envs -3)
  set_tests_properties(apps:bad:bench_train:policy_envs_multiple PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "must be a multiple of 256")
  set_tests_properties(apps:bad:bench_train:policy_envs_negative PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "not in range 256 to 65536")
endif()
