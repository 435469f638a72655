# ctest case apps:fault_campaign:smoke: 2 seeds x 2 faults x every inner loop on one policy file
# must exit 0 (no actuator-command violation), write the JSON with one result per fault and inner
# loop (6) and the per-flight CSV (a header and 12 rows), and give the same CSV with 1 and 2
# threads; with the heading frame, the goal trim and the calibrated arm the NaN burst still
# violates nothing and the settings are reported.
#   cmake -DAPP=<fault_campaign> -DPOLICY=<file.amlp> -DOUT=<dir> -P smoke_test.cmake
include(${CMAKE_CURRENT_LIST_DIR}/../smoke_checks.cmake)
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
foreach(threads 1 2)
  execute_process(COMMAND ${APP} --policy ${POLICY} --seeds 2 --faults none,nan_burst
                          --threads ${threads} --json ${OUT}/t${threads}.json
                          --csv ${OUT}/t${threads}.csv
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fault_campaign --threads ${threads} exited with ${rc}\n${out}${err}")
  endif()
endforeach()
message(STATUS "${out}")
file(READ ${OUT}/t2.json json)
smoke_require_results("${json}" 6 fault inner_loop survival_rate rmse_m recovery_s violations)
smoke_require_lines(${OUT}/t1.csv 13)  # a header and 2 faults x 3 inner loops x 2 seeds
file(READ ${OUT}/t1.csv a)
file(READ ${OUT}/t2.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "the flights differ between 1 and 2 threads")
endif()
# The controller beyond the paper's (heading frame, goal trim, calibrated arm) through the NaN
# burst: no violation (exit 0), the settings reported.
execute_process(COMMAND ${APP} --policy ${POLICY} --inner-loop tde --seeds 2
                        --faults none,nan_burst --heading-frame 150 --goal-trim --calibrated-arm
                        --json ${OUT}/frame.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fault_campaign with the heading frame exited with ${rc}\n${out}${err}")
endif()
file(READ ${OUT}/frame.json json)
smoke_require_results("${json}" 2 fault inner_loop survival_rate violations)
string(JSON h GET "${json}" heading_frame_deg)
string(JSON trim GET "${json}" goal_trim)
string(JSON arm GET "${json}" calibrated_arm)
if(NOT h EQUAL 150 OR NOT trim STREQUAL "ON" OR NOT arm STREQUAL "ON")
  message(FATAL_ERROR "fault_campaign reports heading ${h}, trim ${trim}, arm ${arm}")
endif()
