# policy_tools: AEROMLP info / export to a C++ header / ONNX import (the last only with Debian's
# libonnx-dev + libprotobuf; the header-only library never depends on them).
add_executable(policy_tools main.cpp)
target_link_libraries(policy_tools PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps)
# ONNXConfig's onnx_proto links protobuf::libprotobuf, so protobuf must be found first.
find_package(Protobuf QUIET)
if(Protobuf_FOUND AND TARGET protobuf::libprotobuf)
  find_package(ONNX QUIET)
endif()
if(ONNX_FOUND AND TARGET onnx_proto)
  target_sources(policy_tools PRIVATE onnx_import.cpp)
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
  add_test(NAME policy_tools:cli
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:policy_tools>
                   -DDATA=${PROJECT_SOURCE_DIR}/tests/data/policy -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                   -DONNX=${policy_tools_onnx} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
  set_tests_properties(policy_tools:cli PROPERTIES LABELS "policy;tools")
endif()
