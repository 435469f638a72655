# MuJoCo 2.2.2 (Debian libmujoco-dev) as an optional dependency, shared by tests/sim and the apps.
# Defines the INTERFACE target aeromanip_mujoco (our adapter headers in examples/mujoco + MuJoCo)
# and AEROMANIP_HAVE_MUJOCO, or prints a message and defines nothing when MuJoCo is absent.
#
# Debian's mujocoTargets.cmake (libmujoco-dev 2.2.2-3) lists /usr/include/libqhull_r/ in
# INTERFACE_INCLUDE_DIRECTORIES, which exists only when libqhull-dev is installed, so CMake fails
# at generate time without it (docs/toolchain.md): drop every listed directory that does not
# exist. The imported target is promoted to GLOBAL so that other
# directories see it after include_guard(GLOBAL) skips this file there.
include_guard(GLOBAL)

set(AEROMANIP_HAVE_MUJOCO OFF)
find_package(mujoco QUIET)
if(TARGET mujoco::mujoco)
  get_target_property(_aeromanip_mj_dirs mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  set(_aeromanip_mj_ok "")
  foreach(_d IN LISTS _aeromanip_mj_dirs)
    if(EXISTS "${_d}")
      list(APPEND _aeromanip_mj_ok "${_d}")
    else()
      message(STATUS "aeromanip: dropping non-existent MuJoCo include dir ${_d}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_aeromanip_mj_ok}" IMPORTED_GLOBAL TRUE)
  add_library(aeromanip_mujoco INTERFACE)
  target_include_directories(aeromanip_mujoco INTERFACE ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(aeromanip_mujoco INTERFACE aeromanip mujoco::mujoco)
  set(AEROMANIP_HAVE_MUJOCO ON)
  set(AEROMANIP_HAVE_MUJOCO ON CACHE INTERNAL "MuJoCo found")
  message(STATUS "aeromanip: MuJoCo ${mujoco_VERSION} found, adapter and cross-checks enabled")
else()
  set(AEROMANIP_HAVE_MUJOCO OFF CACHE INTERNAL "MuJoCo found")
  message(STATUS "aeromanip: MuJoCo not found: MuJoCo adapter, cross-check tests and the MuJoCo "
                 "column of bench_plant are skipped")
endif()
