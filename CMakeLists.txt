cmake_minimum_required(VERSION 3.16)
project(aeromanip VERSION 0.1.0 DESCRIPTION "Header-only control algorithms for aerial manipulators"
        LANGUAGES CXX)
include(GNUInstallDirs)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(AEROMANIP_IS_TOP_LEVEL ON)
else()
  set(AEROMANIP_IS_TOP_LEVEL OFF)
endif()
option(AEROMANIP_BUILD_TESTS "Build the Catch2 test suite" ${AEROMANIP_IS_TOP_LEVEL})
option(AEROMANIP_BUILD_EXAMPLES "Build the example and benchmark apps" ${AEROMANIP_IS_TOP_LEVEL})
option(AEROMANIP_INSTALL "Generate the install target and the CMake package" ${AEROMANIP_IS_TOP_LEVEL})
option(AEROMANIP_NATIVE "Compile our tests and apps with -march=native (benchmarks)" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---- the library: one INTERFACE target -------------------------------------------------------
add_library(aeromanip INTERFACE)
add_library(aeromanip::aeromanip ALIAS aeromanip)
target_compile_features(aeromanip INTERFACE cxx_std_17)
target_include_directories(aeromanip INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(aeromanip INTERFACE Eigen3::Eigen)

# Warnings and flags for our own test and example targets only (never global flags).
add_library(aeromanip_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(aeromanip_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wdouble-promotion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports false positives from inside Eigen's vectorised kernels and the AVX-512
    # intrinsic headers (avx512fintrin.h's deliberately undefined merge operands,
    # https://gcc.gnu.org/bugzilla/show_bug.cgi?id=105593; docs/toolchain.md).
    target_compile_options(aeromanip_warnings INTERFACE -Wno-maybe-uninitialized -Wno-array-bounds
                           -Wno-stringop-overflow)
  endif()
  if(AEROMANIP_NATIVE)
    target_compile_options(aeromanip_warnings INTERFACE -march=native)
  endif()
endif()

# ---- install + exported package ---------------------------------------------------------------
if(AEROMANIP_INSTALL)
  include(CMakePackageConfigHelpers)
  set(AEROMANIP_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/aeromanip)
  install(TARGETS aeromanip EXPORT aeromanipTargets)
  install(DIRECTORY include/aeromanip DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT aeromanipTargets NAMESPACE aeromanip:: DESTINATION ${AEROMANIP_CMAKE_DIR})
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
include("${CMAKE_CURRENT_LIST_DIR}/aeromanipTargets.cmake")
check_required_components(aeromanip)
]=])
  configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfig.cmake INSTALL_DESTINATION ${AEROMANIP_CMAKE_DIR})
  # Header-only: any architecture may consume the package.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/aeromanipConfigVersion.cmake
          DESTINATION ${AEROMANIP_CMAKE_DIR})
endif()

if(AEROMANIP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AEROMANIP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
