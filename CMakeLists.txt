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
  # pkg-config file beside the CMake package (share/pkgconfig: header-only, any architecture),
  # for Make-based builds: `pkg-config --cflags aeromanip` (C++17 is the consumer's flag).
  # The prefix is found relative to the .pc file, so the installed tree can be moved.
  set(AEROMANIP_PKGCONFIG_DIR ${CMAKE_INSTALL_DATADIR}/pkgconfig)
  file(RELATIVE_PATH _aeromanip_pc_to_prefix /${AEROMANIP_PKGCONFIG_DIR} /)
  string(REGEX REPLACE "/$" "" _aeromanip_pc_to_prefix "${_aeromanip_pc_to_prefix}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/aeromanip.pc.in [=[
prefix=${pcfiledir}/@_aeromanip_pc_to_prefix@
includedir=${prefix}/@CMAKE_INSTALL_INCLUDEDIR@

Name: aeromanip
Description: @PROJECT_DESCRIPTION@ (C++17)
Version: @PROJECT_VERSION@
Requires: eigen3 >= 3.4
Cflags: -I${includedir}
]=])
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/aeromanip.pc.in ${CMAKE_CURRENT_BINARY_DIR}/aeromanip.pc
                 @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aeromanip.pc DESTINATION ${AEROMANIP_PKGCONFIG_DIR})
endif()

# ---- API reference (Doxygen; docs/api.md) ---------------------------------------------------------
# Target docs, only when doxygen is found. AEROMANIP_DOCS_INPUT: the headers or folders (relative
# to the source dir) covered. AEROMANIP_DOCS_CHECK: also warn about every undocumented
# declaration and fail on any warning (what CI runs over its scope).
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(AEROMANIP_DOCS_INPUT "include/aeromanip" CACHE STRING
      "Headers/folders (relative to the source dir) the API reference covers")
  option(AEROMANIP_DOCS_CHECK "docs: warn about undocumented declarations, fail on warnings" OFF)
  set(AEROMANIP_DOCS_OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/docs)
  set(AEROMANIP_DOCS_INPUT_PATHS "")
  foreach(_in IN LISTS AEROMANIP_DOCS_INPUT)
    string(APPEND AEROMANIP_DOCS_INPUT_PATHS " \"${CMAKE_CURRENT_SOURCE_DIR}/${_in}\"")
  endforeach()
  if(AEROMANIP_DOCS_CHECK)
    set(AEROMANIP_DOCS_EXTRACT_ALL NO)
    set(AEROMANIP_DOCS_WARN_UNDOC YES)
    set(AEROMANIP_DOCS_WARN_AS_ERROR FAIL_ON_WARNINGS)
  else()
    set(AEROMANIP_DOCS_EXTRACT_ALL YES)
    set(AEROMANIP_DOCS_WARN_UNDOC NO)
    set(AEROMANIP_DOCS_WARN_AS_ERROR NO)
  endif()
  configure_file(docs/Doxyfile.in ${AEROMANIP_DOCS_OUTPUT_DIR}/Doxyfile @ONLY)
  add_custom_target(docs
    COMMAND Doxygen::doxygen ${AEROMANIP_DOCS_OUTPUT_DIR}/Doxyfile
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "Doxygen API reference -> ${AEROMANIP_DOCS_OUTPUT_DIR}/html/index.html" VERBATIM)
else()
  message(STATUS "aeromanip: doxygen not found, target docs skipped")
endif()

if(AEROMANIP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AEROMANIP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
