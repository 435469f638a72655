# bench_plant: our plant vs MuJoCo's mj_step on the same model (same integrator kind and
# timestep, single thread, one run) and batch throughput on 2 threads. Without MuJoCo the app is
# built with our columns only.
include(${PROJECT_SOURCE_DIR}/examples/mujoco/mujoco.cmake)
find_package(Threads REQUIRED)
add_executable(bench_plant main.cpp)
target_link_libraries(bench_plant PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps Threads::Threads)
if(TARGET aeromanip_mujoco)
  target_link_libraries(bench_plant PRIVATE aeromanip_mujoco)
  target_compile_definitions(bench_plant PRIVATE AEROMANIP_BENCH_WITH_MUJOCO=1)
else()
  message(STATUS "bench_plant: MuJoCo not found, building without the MuJoCo column")
endif()
