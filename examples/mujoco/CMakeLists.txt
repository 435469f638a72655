# mjcf_export: writes the MJCF of the default (or a randomised) platform for MuJoCo's viewer and,
# when MuJoCo is installed, loads it back and prints MuJoCo's view of it (bodies, mass, nv).
include(${CMAKE_CURRENT_LIST_DIR}/mujoco.cmake)
add_executable(mjcf_export mjcf_export.cpp)
target_link_libraries(mjcf_export PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps)
if(TARGET aeromanip_mujoco)
  target_link_libraries(mjcf_export PRIVATE aeromanip_mujoco)
  target_compile_definitions(mjcf_export PRIVATE AEROMANIP_WITH_MUJOCO=1)
endif()
