# ctest case eval_reach:smoke: a shipped policy flown to 6 goals over two inner loops must exit 0
# and write a JSON with one result per inner loop and its figures, and a CSV with one row per
# episode, with torque-limit shares in [0, 1]; the model-based reference flies the same way (on
# moving goals); a file that is not a policy must be refused with a message and a non-zero
# status, and so must --model-based with --policy and a NaN goal speed; the heading frame, goal
# trim and calibrated arm are reported in the JSON, and a heading outside [-180, 180], trim
# settings without --goal-trim and a NaN gain are refused.
#   cmake -DAPP=<eval_reach> -DPOLICY=<policy.amlp> -DOUT=<dir> -P smoke_test.cmake
include(${CMAKE_CURRENT_LIST_DIR}/../smoke_checks.cmake)
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
smoke_run(NAME eval_reach COMMAND ${APP} --policy ${POLICY} --inner-loop tde,pid --goals 6
          --threads 2 --json ${OUT}/eval.json --csv ${OUT}/episodes.csv)
message(STATUS "${SMOKE_OUT}")
file(READ ${OUT}/eval.json j)
smoke_require_results("${j}" 2 inner_loop success_rate terminations episodes position_error_m
                      orientation_error_deg mean_reward_per_step)
foreach(i 0 1)
  string(JSON ep GET "${j}" results ${i} episodes)
  if(NOT ep EQUAL 6)
    message(FATAL_ERROR "results[${i}] has ${ep} episodes, expected 6")
  endif()
  string(JSON t ERROR_VARIABLE e TYPE "${j}" results ${i} position_error_m median)
  if(e)
    message(FATAL_ERROR "results[${i}] lacks position_error_m.median")
  endif()
endforeach()
# The torque-limit shares: one for the inner loop, one per joint, each in [0, 1].
foreach(i 0 1)
  string(JSON sat GET "${j}" results ${i} inner_loop_saturated_fraction)
  string(JSON nj LENGTH "${j}" results ${i} joint_torque_limit_fraction)
  if(NOT nj EQUAL 3 OR sat LESS 0 OR sat GREATER 1)
    message(FATAL_ERROR "results[${i}]: inner loop saturated ${sat}, ${nj} joint shares")
  endif()
  foreach(k 0 1 2)
    string(JSON f GET "${j}" results ${i} joint_torque_limit_fraction ${k})
    if(f LESS 0 OR f GREATER 1)
      message(FATAL_ERROR "results[${i}]: joint ${k} at its torque limit for a share of ${f}")
    endif()
  endforeach()
endforeach()
smoke_require_lines(${OUT}/episodes.csv 13)  # a header and 2 x 6 episodes
smoke_run(NAME eval_reach-model-based COMMAND ${APP} --model-based --inner-loop tde --goals 4
          --threads 2 --goal-speed-max 0.5 --goal-turn-rate-max 2 --json ${OUT}/model_based.json)
file(READ ${OUT}/model_based.json j)
smoke_require_results("${j}" 1 inner_loop success_rate episodes mean_reward_per_step)
string(JSON who GET "${j}" policy)
string(JSON speed GET "${j}" goal_speed_max_m_s)
string(JSON turn GET "${j}" goal_turn_rate_max_rad_s)
if(NOT who STREQUAL "model-based" OR NOT speed EQUAL 0.5 OR NOT turn EQUAL 2)
  message(FATAL_ERROR "the model-based run reports policy '${who}', goal speed ${speed}, turn "
                      "rate ${turn}")
endif()
# The controller beyond the paper's: heading frame, goal trim, calibrated arm, reported.
smoke_run(NAME eval_reach-frame COMMAND ${APP} --policy ${POLICY} --inner-loop tde --goals 4
          --threads 2 --heading-frame 150 --goal-trim --goal-trim-gains 0.5,0.5 --calibrated-arm
          --yaw-range 90 --joint-slew 8 --json ${OUT}/frame.json)
file(READ ${OUT}/frame.json j)
smoke_require_results("${j}" 1 inner_loop success_rate episodes)
string(JSON h GET "${j}" heading_frame_deg)
string(JSON trim GET "${j}" goal_trim)
string(JSON kp GET "${j}" goal_trim_gains 0)
string(JSON arm GET "${j}" calibrated_arm)
string(JSON yaw GET "${j}" yaw_range_deg)
string(JSON slew GET "${j}" joint_slew_rad_s)
string(JSON ng LENGTH "${j}" results 0 mean_error_goal_yaw_frame_m)
if(NOT ng EQUAL 3)
  message(FATAL_ERROR "the frame run reports no mean error in the goal's yaw frame")
endif()
if(NOT h EQUAL 150 OR NOT trim STREQUAL "ON" OR NOT kp EQUAL 0.5 OR NOT arm STREQUAL "ON" OR
   NOT yaw EQUAL 90 OR NOT slew EQUAL 8)
  message(FATAL_ERROR "the frame run reports heading ${h}, trim ${trim} (kp ${kp}), arm ${arm}, "
                      "yaw range ${yaw}, joint slew ${slew}")
endif()
# Refused: a heading out of range, trim settings without the trim, a NaN gain, a yaw range
# without the heading frame or out of (0, 180], a negative or NaN joint slew.
foreach(bad "--heading-frame;200" "--goal-trim-gains;1,1" "--goal-trim;--goal-trim-gains;nan,1"
        "--yaw-range;90" "--heading-frame;0;--yaw-range;0" "--heading-frame;0;--yaw-range;200"
        "--joint-slew;-1" "--joint-slew;nan")
  execute_process(COMMAND ${APP} --policy ${POLICY} --goals 2 ${bad} RESULT_VARIABLE rc
                  OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "'${bad}' was accepted")
  endif()
endforeach()
execute_process(COMMAND ${APP} --model-based --policy ${POLICY} --goals 2 RESULT_VARIABLE rc
                OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "--model-based with --policy was accepted")
endif()
execute_process(COMMAND ${APP} --model-based --goals 2 --goal-speed-max nan RESULT_VARIABLE rc
                OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "expected a finite number")
  message(FATAL_ERROR "a NaN goal speed was accepted: rc ${rc}, '${err}'")
endif()
execute_process(COMMAND ${APP} --model-based --goals 2 --goal-turn-rate-max 1 RESULT_VARIABLE rc
                OUTPUT_QUIET ERROR_QUIET)
if(rc EQUAL 0)
  message(FATAL_ERROR "a turn rate without a goal speed was accepted")
endif()
execute_process(COMMAND ${APP} --policy ${OUT}/episodes.csv --goals 2 RESULT_VARIABLE rc
                ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "eval_reach: ")
  message(FATAL_ERROR "a non-policy file was accepted: rc ${rc}, '${err}'")
endif()
