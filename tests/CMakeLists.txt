find_package(Catch2 2 REQUIRED)
include(Catch)

# Shared test support: tolerances, seeded generators, the counting allocator.
add_library(aeromanip_test_support STATIC support/alloc_counter.cpp)
target_include_directories(aeromanip_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aeromanip_test_support PUBLIC aeromanip aeromanip_warnings Catch2::Catch2)

# aeromanip_add_test(<name> <sources...> [LABELS <labels...>] [LIBS <libs...>])
# One executable per group of related headers (one source file per header inside it): Eigen-heavy
# translation units dominate CI time, so groups compile in parallel and link once.
function(aeromanip_add_test name)
  cmake_parse_arguments(ARG "" "" "LABELS;LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE aeromanip_test_support Catch2::Catch2WithMain ${ARG_LIBS})
  set(labels unit ${ARG_LABELS})
  # --warn NoTests: a discovered name that matches no test case fails instead of passing with no
  # test run. Test names must not contain ';' or an unbalanced '[' or ']': CMake's list splitting
  # would cut the name, or join every later name of the executable into one that matches nothing.
  catch_discover_tests(${name} TEST_PREFIX "${name}:" TEST_LIST ${name}_TESTS DISCOVERY_TIMEOUT 60
                       EXTRA_ARGS --warn NoTests)
  # The labels are not given to catch_discover_tests(PROPERTIES ...): it flattens the properties
  # into one list, so LABELS "unit;sim" would arrive as LABELS unit plus a property named sim. A test include file of our own, read by ctest after the one that defines
  # the discovered tests (and the list ${name}_TESTS), sets the whole list instead.
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${labels_file}
       "if(DEFINED ${name}_TESTS)\n"
       "  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${labels}\")\n"
       "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
endfunction()

# Every public header compiles on its own (and twice in one TU: #pragma once works).
file(GLOB_RECURSE AEROMANIP_PUBLIC_HEADERS CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/aeromanip/*.hpp)
set(header_tus "")
foreach(h IN LISTS AEROMANIP_PUBLIC_HEADERS)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/include ${h})
  string(MAKE_C_IDENTIFIER ${rel} id)
  set(tu ${CMAKE_CURRENT_BINARY_DIR}/header_check/${id}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include <${rel}>\n#include <${rel}>\n")
  list(APPEND header_tus ${tu})
endforeach()
add_library(aeromanip_header_check OBJECT ${header_tus})
target_link_libraries(aeromanip_header_check PRIVATE aeromanip aeromanip_warnings)
target_compile_options(aeromanip_header_check PRIVATE -O0)

# Firmware translation unit: float only, no exceptions, no RTTI; its object must not reference
# operator new, malloc or __cxa_throw.
add_library(aeromanip_firmware_tu OBJECT firmware/firmware_tu.cpp)
target_link_libraries(aeromanip_firmware_tu PRIVATE aeromanip aeromanip_warnings)
target_compile_options(aeromanip_firmware_tu PRIVATE -fno-exceptions -fno-rtti -DNDEBUG)
find_program(AEROMANIP_NM nm REQUIRED)
add_test(NAME firmware:no_heap_no_throw
         COMMAND ${CMAKE_COMMAND} -DNM=${AEROMANIP_NM} "-DOBJECTS=$<TARGET_OBJECTS:aeromanip_firmware_tu>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/firmware/check_symbols.cmake)
set_tests_properties(firmware:no_heap_no_throw PROPERTIES LABELS "firmware")

# The firmware port: host replay, trace generator, Cortex-M7 image run in QEMU (docs/firmware.md).
add_subdirectory(firmware)
# Fuzz targets of the loaders; their seed corpora replay in every test build.
add_subdirectory(fuzz)

# Test groups: one subdirectory per part of include/aeromanip/, added when present.
foreach(group core geometry kinematics filters control policy sim pipeline learning integration)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${group}/CMakeLists.txt)
    add_subdirectory(${group})
  endif()
endforeach()

add_subdirectory(packaging)
