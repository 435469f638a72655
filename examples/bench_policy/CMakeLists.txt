# bench_policy: batch-1 latency of the paper's actor (33-512-256-128-10, ELU) for our static MLP
# (float, double), a naive loop, Eigen with dynamic matrices, Eigen fixed-size, and libtorch when
# find_package(Torch) succeeds. See docs/mlp.md for the table and the command.
string(TOUPPER "${CMAKE_BUILD_TYPE}" bench_bt)
set(bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${bench_bt}}")
if(AEROMANIP_NATIVE)
  string(APPEND bench_flags " -march=native")
endif()
string(STRIP "${bench_flags}" bench_flags)

add_executable(bench_policy main.cpp harness.cpp roofline.cpp report.cpp)
target_link_libraries(bench_policy PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps ${CMAKE_DL_LIBS})
target_compile_definitions(bench_policy PRIVATE "AEROMANIP_BENCH_FLAGS=\"${bench_flags}\"")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 false positives inside the AVX-512 intrinsics of the peak / bandwidth probes.
  target_compile_options(bench_policy PRIVATE -Wno-uninitialized)
endif()

# The full 100 Hz policy step needs the policy/observation.hpp and policy/action.hpp headers.
if(EXISTS ${PROJECT_SOURCE_DIR}/include/aeromanip/policy/observation.hpp AND
   EXISTS ${PROJECT_SOURCE_DIR}/include/aeromanip/policy/action.hpp)
  target_compile_definitions(bench_policy PRIVATE AEROMANIP_BENCH_POLICY_STEP=1)
endif()

find_package(Torch QUIET)
if(Torch_FOUND)
  # Torch's headers are slow and noisy: they live in their own TU, without our warning set.
  add_library(bench_policy_torch STATIC torch_baseline.cpp)
  target_link_libraries(bench_policy_torch PUBLIC ${TORCH_LIBRARIES})
  target_compile_features(bench_policy_torch PUBLIC cxx_std_17)
  target_link_libraries(bench_policy PRIVATE bench_policy_torch)
  target_compile_definitions(bench_policy PRIVATE AEROMANIP_BENCH_HAVE_TORCH=1)
  message(STATUS "bench_policy: libtorch ${Torch_VERSION} baseline enabled")
else()
  message(STATUS "bench_policy: libtorch not found, its rows will be null")
endif()
