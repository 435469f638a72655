# MLP evaluator, AEROMLP format, header exporter (test_policy_mlp) and the ONNX importer
# (test_policy_mlp_onnx, only when Debian's libonnx-dev / libprotobuf are installed).
set(policy_data_dir ${PROJECT_SOURCE_DIR}/tests/data/policy)
aeromanip_add_test(test_policy_mlp test_mlp.cpp test_mlp_reference.cpp test_mlp_bf16.cpp LABELS policy)
target_include_directories(test_policy_mlp PRIVATE ${policy_data_dir})
target_compile_definitions(test_policy_mlp PRIVATE
  AEROMANIP_POLICY_DATA_DIR="${policy_data_dir}" AEROMANIP_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# ONNXConfig's onnx_proto links protobuf::libprotobuf, so protobuf must be found first.
find_package(Protobuf QUIET)
if(Protobuf_FOUND AND TARGET protobuf::libprotobuf)
  find_package(ONNX QUIET)
endif()
if(ONNX_FOUND AND TARGET onnx_proto)
  aeromanip_add_test(test_policy_mlp_onnx test_mlp_onnx.cpp
                     ${PROJECT_SOURCE_DIR}/examples/policy_tools/onnx_import.cpp
                     LABELS policy onnx LIBS onnx_proto)
  target_include_directories(test_policy_mlp_onnx PRIVATE ${PROJECT_SOURCE_DIR}/examples/policy_tools)
  target_compile_definitions(test_policy_mlp_onnx PRIVATE AEROMANIP_POLICY_DATA_DIR="${policy_data_dir}")
else()
  message(STATUS "tests/policy/mlp: libonnx-dev not found, the ONNX import test is not built")
endif()
