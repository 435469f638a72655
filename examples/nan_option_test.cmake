# ctest case apps:nan:<app>: a number option given as NaN is refused at parse time with
# kFiniteNumber's message (examples/cli_checks.hpp) and a non-zero exit status, before anything runs.
#   cmake -DAPP=<executable> "-DARGS=<arg>;<arg>;..." -P nan_option_test.cmake
execute_process(COMMAND ${APP} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT "${out}${err}" MATCHES "expected a finite number")
  message(FATAL_ERROR "${APP} ${ARGS}: exit status ${rc}, expected a refusal of the NaN\n"
                      "${out}${err}")
endif()
