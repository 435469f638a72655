# Fuzzing of the init-time loaders (docs/firmware.md, "Fuzzing"): the AEROMLP weight loader, the
# ONNX importer and the figure-eight scenario parser (docs/figure_eight.md). The seed corpora run through the targets in every test build (replay_main);
# with AEROMANIP_BUILD_FUZZERS (clang, libFuzzer + ASan + UBSan; preset "fuzz") the same targets
# are built as libFuzzer executables.
option(AEROMANIP_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)

set(fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set(policy_data ${PROJECT_SOURCE_DIR}/tests/data/policy)
set(onnx_import_dir ${PROJECT_SOURCE_DIR}/examples/policy_tools)
set(scenario_dir ${PROJECT_SOURCE_DIR}/examples/figure_eight)
find_package(nlohmann_json 3 QUIET CONFIG)

find_package(Protobuf QUIET)
if(Protobuf_FOUND AND TARGET protobuf::libprotobuf)
  find_package(ONNX QUIET)
endif()
set(fuzz_have_onnx OFF)
if(ONNX_FOUND AND TARGET onnx_proto)
  set(fuzz_have_onnx ON)
endif()

add_executable(fuzz_replay_amlp replay_main.cpp fuzz_amlp_loader.cpp)
target_link_libraries(fuzz_replay_amlp PRIVATE aeromanip aeromanip_warnings)
add_test(NAME fuzz:amlp_seeds
         COMMAND fuzz_replay_amlp ${fuzz_corpus}/amlp ${CMAKE_CURRENT_SOURCE_DIR}/regressions/amlp
                 ${policy_data}/small_f32.amlp
                 ${policy_data}/small_f64.amlp ${policy_data}/paper_f32.amlp)
set_tests_properties(fuzz:amlp_seeds PROPERTIES LABELS "fuzz" TIMEOUT 120)
if(fuzz_have_onnx)
  add_executable(fuzz_replay_onnx replay_main.cpp fuzz_onnx_import.cpp
                 ${onnx_import_dir}/onnx_import.cpp)
  target_include_directories(fuzz_replay_onnx PRIVATE ${onnx_import_dir})
  target_link_libraries(fuzz_replay_onnx PRIVATE aeromanip aeromanip_warnings onnx_proto)
  add_test(NAME fuzz:onnx_seeds
           COMMAND fuzz_replay_onnx ${fuzz_corpus}/onnx ${CMAKE_CURRENT_SOURCE_DIR}/regressions/onnx
                   ${policy_data}/small_f32.onnx)
  set_tests_properties(fuzz:onnx_seeds PROPERTIES LABELS "fuzz" TIMEOUT 120)
else()
  message(STATUS "fuzz: libonnx-dev not found, the ONNX importer target is skipped")
endif()

if(nlohmann_json_FOUND)
  add_executable(fuzz_replay_scenario replay_main.cpp fuzz_scenario.cpp ${scenario_dir}/scenario.cpp)
  target_include_directories(fuzz_replay_scenario PRIVATE ${scenario_dir})
  target_link_libraries(fuzz_replay_scenario PRIVATE aeromanip aeromanip_warnings
                                                     nlohmann_json::nlohmann_json)
  add_test(NAME fuzz:scenario_seeds
           COMMAND fuzz_replay_scenario ${fuzz_corpus}/scenario
                   ${CMAKE_CURRENT_SOURCE_DIR}/regressions/scenario ${scenario_dir}/scenarios)
  set_tests_properties(fuzz:scenario_seeds PROPERTIES LABELS "fuzz" TIMEOUT 120)
else()
  message(STATUS "fuzz: nlohmann-json not found, the scenario parser target is skipped")
endif()

if(AEROMANIP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(WARNING "AEROMANIP_BUILD_FUZZERS needs clang (libFuzzer); use the 'fuzz' preset")
    return()
  endif()
  set(fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                 -fno-omit-frame-pointer -g -O1)
  add_executable(fuzz_amlp_loader fuzz_amlp_loader.cpp)
  target_link_libraries(fuzz_amlp_loader PRIVATE aeromanip)
  target_compile_options(fuzz_amlp_loader PRIVATE ${fuzz_flags})
  target_link_options(fuzz_amlp_loader PRIVATE ${fuzz_flags})
  if(nlohmann_json_FOUND)
    add_executable(fuzz_scenario fuzz_scenario.cpp ${scenario_dir}/scenario.cpp)
    target_include_directories(fuzz_scenario PRIVATE ${scenario_dir})
    target_link_libraries(fuzz_scenario PRIVATE aeromanip nlohmann_json::nlohmann_json)
    target_compile_options(fuzz_scenario PRIVATE ${fuzz_flags})
    target_link_options(fuzz_scenario PRIVATE ${fuzz_flags})
  endif()
  if(fuzz_have_onnx)
    add_executable(fuzz_onnx_import fuzz_onnx_import.cpp ${onnx_import_dir}/onnx_import.cpp)
    target_include_directories(fuzz_onnx_import PRIVATE ${onnx_import_dir})
    target_link_libraries(fuzz_onnx_import PRIVATE aeromanip onnx_proto)
    target_compile_options(fuzz_onnx_import PRIVATE ${fuzz_flags})
    target_link_options(fuzz_onnx_import PRIVATE ${fuzz_flags})
  endif()
endif()
