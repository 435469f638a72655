# policy_tools: AEROMLP info / export to a C++ header / ONNX export and import (the last only with Debian's
# libonnx-dev + libprotobuf; the header-only library never depends on them).
add_executable(policy_tools main.cpp)
target_link_libraries(policy_tools PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps)
# The files it writes (the goldens it re-evaluates in double) must not depend on the instruction
# set it was built for: no fused multiply-add contraction, so a -march=native build writes the
# same bytes as a generic one (the cli test compares them with committed fixtures).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(policy_tools PRIVATE -ffp-contract=off)
endif()
# ONNXConfig's onnx_proto links protobuf::libprotobuf, so protobuf must be found first.
find_package(Protobuf QUIET)
if(Protobuf_FOUND AND TARGET protobuf::libprotobuf)
  find_package(ONNX QUIET)
endif()
if(ONNX_FOUND AND TARGET onnx_proto)
  target_sources(policy_tools PRIVATE onnx_import.cpp onnx_export.cpp)
  target_link_libraries(policy_tools PRIVATE onnx_proto)
  target_compile_definitions(policy_tools PRIVATE AEROMANIP_HAVE_ONNX=1)
  message(STATUS "policy_tools: ONNX import enabled")
else()
  message(STATUS "policy_tools: libonnx-dev not found, import-onnx is not built")
endif()

if(AEROMANIP_BUILD_TESTS)
  if(TARGET onnx_proto)
    set(policy_tools_onnx 1)
  else()
    set(policy_tools_onnx 0)
  endif()
  # The exported ONNX models are checked independently by check_onnx.py (onnx.checker and a numpy
  # evaluation of the graph) when Debian's python3 has python3-onnx and python3-numpy.
  set(policy_tools_pycheck "")
  if(policy_tools_onnx AND EXISTS /usr/bin/python3)
    execute_process(COMMAND /usr/bin/python3 -c "import onnx, numpy" RESULT_VARIABLE py_rc
                    OUTPUT_QUIET ERROR_QUIET)
    if(py_rc EQUAL 0)
      set(policy_tools_pycheck /usr/bin/python3)
    else()
      message(STATUS "policy_tools: python3-onnx not found, the independent ONNX check is skipped")
    endif()
  endif()
  if(policy_tools_onnx)  # a NaN in an action range is refused at parse time
    add_test(NAME apps:nan:policy_tools
             COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:policy_tools>
                     "-DARGS=import-onnx;model.onnx;out.amlp;--action-low;0,nan" -P
                     ${PROJECT_SOURCE_DIR}/examples/nan_option_test.cmake)
    set_tests_properties(apps:nan:policy_tools PROPERTIES LABELS "apps")
  endif()
  add_test(NAME policy_tools:cli
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:policy_tools>
                   -DDATA=${PROJECT_SOURCE_DIR}/tests/data/policy -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                   -DONNX=${policy_tools_onnx} -DPYTHON=${policy_tools_pycheck}
                   -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_onnx.py -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
  set_tests_properties(policy_tools:cli PROPERTIES LABELS "policy;tools")
endif()
