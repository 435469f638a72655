# End-to-end check of the policy_tools CLI (run by ctest):
#   cmake -DTOOL=<policy_tools> -DDATA=<tests/data/policy> -DOUT=<dir> -DONNX=0|1
#         [-DPYTHON=/usr/bin/python3 -DCHECK=check_onnx.py] -P cli_test.cmake
# export-header must reproduce the committed header byte for byte; import-onnx (when built) must
# turn the torch.onnx export into a file whose goldens reproduce, and `info` must accept it.
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${TOOL} info ${DATA}/small_f32.amlp)
run(${TOOL} export-header ${DATA}/small_f32.amlp ${OUT}/small_policy_f32.hpp small_policy_f32)
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/small_policy_f32.hpp
                        ${DATA}/small_policy_f32.hpp RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "export-header output differs from the committed small_policy_f32.hpp")
endif()
if(ONNX)
  run(${TOOL} import-onnx ${DATA}/small_f32.onnx ${OUT}/imported.amlp --golden-io
      ${DATA}/small_io_f32.bin --goldens 8)
  run(${TOOL} info ${OUT}/imported.amlp)
  # export-onnx re-imports what it wrote and compares the actions; check_onnx.py checks the model
  # with onnx.checker and evaluates the graph with numpy against the same actions.
  foreach(f small_f32 small_f64 small_bf16)
    run(${TOOL} export-onnx ${DATA}/${f}.amlp ${OUT}/${f}_export.onnx --io-csv ${OUT}/${f}_io.csv)
    if(PYTHON)
      run(${PYTHON} ${CHECK} ${OUT}/${f}_export.onnx ${OUT}/${f}_io.csv)
    endif()
  endforeach()
endif()
# A missing file must make the tool fail with a message.
execute_process(COMMAND ${TOOL} info ${OUT}/does_not_exist.amlp RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "cannot open")
  message(FATAL_ERROR "info on a missing file: rc ${rc}, '${err}'")
endif()
# to-bf16 must reproduce the committed bfloat16 fixture byte for byte, and export-header of it the
# committed bfloat16 header.
run(${TOOL} to-bf16 ${DATA}/small_f32.amlp ${OUT}/small_bf16.amlp)
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/small_bf16.amlp
                        ${DATA}/small_bf16.amlp RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "to-bf16 output differs from the committed small_bf16.amlp")
endif()
run(${TOOL} export-header ${DATA}/small_bf16.amlp ${OUT}/small_policy_bf16.hpp small_policy_bf16)
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/small_policy_bf16.hpp
                        ${DATA}/small_policy_bf16.hpp RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "export-header output differs from the committed small_policy_bf16.hpp")
endif()
