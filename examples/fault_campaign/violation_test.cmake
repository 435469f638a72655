# ctest case apps:fault_campaign:violation: with the rotor thrust asserted against 6 N (below a
# rotor's hover share) the campaign must exit with status 3 and name the first violation.
#   cmake -DAPP=<fault_campaign> -P violation_test.cmake
execute_process(COMMAND ${APP} --model-based --seeds 1 --faults none --inner-loop tde
                        --assert-thrust-max 6
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 3)
  message(FATAL_ERROR "fault_campaign exited with ${rc}, expected 3\n${out}${err}")
endif()
if(NOT err MATCHES "ACTUATOR COMMAND VIOLATION \\(none, tde, seed index 0\\): tick 0 .*rotor [0-3] thrust .* outside \\[0.5, 6\\] N")
  message(FATAL_ERROR "no first violation reported\n${err}")
endif()
