# ctest case apps:figure_eight:smoke: the quick scenario with one trial per cell (and no plots);
# the app must exit 0 and write a JSON whose every result row has the table's keys; with three
# trials per cell, 1 and 2 threads give the same results.
#   cmake -DAPP=<figure_eight> -DSCENARIO=<quick.json> -DOUT=<dir> -P smoke_test.cmake
include(${CMAKE_CURRENT_LIST_DIR}/../../smoke_checks.cmake)
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 --json ${OUT}/result.json
                        --out ${OUT}/run --no-plots
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "figure_eight exited with ${rc}\n${out}${err}")
endif()
file(READ ${OUT}/result.json j)
smoke_require_results("${j}" 0 payload_kg speed_m_s inner_loop rmse_m rmse_std_m success_rate
                      plant)
string(JSON n LENGTH "${j}" results)
math(EXPR last "${n} - 1")
foreach(i RANGE ${last})
  string(JSON rate GET "${j}" results ${i} success_rate)
  if(rate LESS 0 OR rate GREATER 1)
    message(FATAL_ERROR "results[${i}].success_rate = ${rate} outside [0, 1]")
  endif()
  # The RMSE's split along the path: per trial |lag| <= along-track RMSE <= RMSE and cross-track
  # RMSE <= RMSE, so the cell means obey the same order; every policy trails a goal that moves
  # at 0.5 m/s or more by decimetres, so a flown cell's mean lag is positive (a tangent of the
  # wrong sign or a swapped split fails here).
  string(JSON rmse GET "${j}" results ${i} rmse_m)
  if(NOT rmse STREQUAL "" AND NOT rmse STREQUAL "null")  # null: no trial flew the path
    string(JSON along GET "${j}" results ${i} along_track_rmse_m)
    string(JSON cross GET "${j}" results ${i} cross_track_rmse_m)
    string(JSON lag GET "${j}" results ${i} lag_mean_m)
    string(JSON loop GET "${j}" results ${i} inner_loop)
    if(along GREATER rmse OR cross GREATER rmse OR lag GREATER along OR NOT lag GREATER 0.05)
      message(FATAL_ERROR "results[${i}] (${loop}): rmse ${rmse}, along ${along}, cross ${cross}, "
                          "lag ${lag}")
    endif()
  endif()
endforeach()
# One trial per cell with the extra options ARGN, written to `json`: the app must exit 0 and
# print a line matching `pattern`; the JSON text goes to `out`.
function(run_quick out json pattern)
  execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 ${ARGN} --json ${json}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 0 OR NOT stdout MATCHES "${pattern}")
    list(JOIN ARGN " " options)
    message(FATAL_ERROR "figure_eight ${options}: exit ${rc}, or no line matching \"${pattern}\""
                        "\n${stdout}${stderr}")
  endif()
  file(READ ${json} text)
  set(${out} "${text}" PARENT_SCOPE)
endfunction()
# A preview of the path (the controller given the goal 0.4 s ahead) cuts the mean
# lag of every cell that tracks the path (the errors stay measured against the true goal).
run_quick(jp ${OUT}/preview.json "given the goal 0.40 s ahead" --preview 0.4)
# --policy tde overrides the tde policy, and tde-literal, which names none of its own in
# quick.json, follows it.
get_filename_component(policies ${SCENARIO} DIRECTORY)
get_filename_component(policies ${policies}/../../policies/reach_tde_moving.amlp ABSOLUTE)
execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 --json ${OUT}/override.json
                        --policy tde=${policies}
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "figure_eight --policy tde=... exited with ${rc}\n${err}")
endif()
file(READ ${OUT}/override.json jo)
string(JSON nl LENGTH "${jo}" summary)
math(EXPR nl "${nl} - 1")
foreach(i RANGE ${nl})
  string(JSON who GET "${jo}" summary ${i} inner_loop)
  string(JSON file GET "${jo}" summary ${i} policy)
  if((who STREQUAL "tde" OR who STREQUAL "tde-literal") AND NOT file STREQUAL policies)
    message(FATAL_ERROR "${who} flew ${file}, not the --policy tde override ${policies}")
  endif()
endforeach()
string(JSON pv GET "${jp}" preview_s)
string(JSON p0 GET "${j}" preview_s)
if(NOT pv EQUAL 0.4 OR NOT p0 EQUAL 0)
  message(FATAL_ERROR "preview_s reported as ${pv} (with --preview 0.4) and ${p0} (without)")
endif()
# Every cell flown in both runs trails less in `other` than in `base` (JSON texts). tde-literal
# diverges (docs/figure_eight.md): its flights do not track, so its lag is no measure of tracking.
function(require_less_lag base other what)
  foreach(i RANGE ${last})
    string(JSON rmse GET "${base}" results ${i} rmse_m)
    string(JSON rmse_o GET "${other}" results ${i} rmse_m)
    string(JSON who GET "${base}" results ${i} inner_loop)
    if(NOT who STREQUAL "tde-literal" AND NOT rmse STREQUAL "" AND NOT rmse STREQUAL "null"
       AND NOT rmse_o STREQUAL "" AND NOT rmse_o STREQUAL "null")
      string(JSON lag GET "${base}" results ${i} lag_mean_m)
      string(JSON lag_o GET "${other}" results ${i} lag_mean_m)
      if(NOT lag_o LESS lag)
        message(FATAL_ERROR "results[${i}]: mean lag ${lag_o} ${what}, ${lag} without")
      endif()
    endif()
  endforeach()
endfunction()
require_less_lag("${j}" "${jp}" "with the preview")
# The goal-motion frame (every policy sees the flight from a frame moving with the goal, whose
# acceleration is fed forward): the loops that fly the path trail less than without it.
run_quick(jg ${OUT}/goal_motion.json
          "goal motion \\(relative velocity, acceleration gain 1.00\\)" --goal-motion 1)
string(JSON gv GET "${jg}" controller goal_relative_velocity)
string(JSON gk GET "${jg}" controller goal_acceleration_gain)
if(NOT gv STREQUAL "ON" OR NOT gk EQUAL 1)
  message(FATAL_ERROR "goal motion reported as ${gv}, gain ${gk}")
endif()
require_less_lag("${j}" "${jg}" "with goal motion")
# The results do not depend on the thread count (nor on which worker flew which trial before).
execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 3 --threads 1 --json ${OUT}/t1.json
                RESULT_VARIABLE rc1 OUTPUT_QUIET ERROR_QUIET)
execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 3 --threads 2 --json ${OUT}/t2.json
                RESULT_VARIABLE rc2 OUTPUT_QUIET ERROR_QUIET)
if(NOT rc1 EQUAL 0 OR NOT rc2 EQUAL 0)
  message(FATAL_ERROR "figure_eight --threads 1 / 2 exited with ${rc1} / ${rc2}")
endif()
file(READ ${OUT}/t1.json j1)
file(READ ${OUT}/t2.json j2)
string(JSON r1 GET "${j1}" results)
string(JSON r2 GET "${j2}" results)
if(NOT r1 STREQUAL r2)
  message(FATAL_ERROR "results differ between 1 and 2 threads\n${r1}\n${r2}")
endif()
# The controller settings beyond the paper's, from the command line, are used and reported; a
# heading without a number, or for an inner loop the scenario does not fly, is refused, and so
# is a negative, NaN or missing joint slew.
execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 --json ${OUT}/frame.json
                        --goal-trim --calibrated-arm --heading-frame tde=150 --yaw-range tde=90
                        --joint-slew tde=8
                RESULT_VARIABLE rc OUTPUT_VARIABLE fout ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT fout MATCHES "controllers beyond the paper's: goal trim; heading frame" OR
   NOT fout MATCHES "tde 150 \\(yaw \\+-90\\)" OR
   NOT fout MATCHES "joint slew \\[rad/s\\] tde 8.0")
  message(FATAL_ERROR "figure_eight with the controller overrides exited with ${rc}\n${fout}${err}")
endif()
file(READ ${OUT}/frame.json jf)
string(JSON trim GET "${jf}" controller goal_trim)
string(JSON arm GET "${jf}" controller calibrated_arm)
string(JSON sn LENGTH "${jf}" summary)
set(found OFF)
math(EXPR slast "${sn} - 1")
foreach(i RANGE ${slast})
  string(JSON name GET "${jf}" summary ${i} inner_loop)
  string(JSON h GET "${jf}" summary ${i} heading_frame_deg)
  string(JSON yaw GET "${jf}" summary ${i} yaw_range_deg)
  string(JSON slew GET "${jf}" summary ${i} joint_slew_rad_s)
  if(name STREQUAL "tde" AND h EQUAL 150 AND yaw EQUAL 90 AND slew EQUAL 8)
    set(found ON)
  endif()
  # tde-literal flies tde's policy and follows tde's overrides.
  if(name STREQUAL "tde-literal" AND (NOT h EQUAL 150 OR NOT yaw EQUAL 90 OR NOT slew EQUAL 8))
    message(FATAL_ERROR "tde-literal did not follow tde's overrides: heading ${h}, yaw ${yaw}, "
                        "joint slew ${slew}")
  endif()
endforeach()
if(NOT trim STREQUAL "ON" OR NOT arm STREQUAL "ON" OR NOT found)
  message(FATAL_ERROR "frame.json reports trim ${trim}, arm ${arm}, tde heading found ${found}")
endif()
# Malformed or out-of-range per-loop overrides (option|value|expected form).
foreach(bad "--heading-frame|tde=|NAME=DEG" "--heading-frame|tde=abc|NAME=DEG"
        "--heading-frame|tde=181|NAME=DEG" "--heading-frame|xyz=10|NAME=DEG"
        "--joint-slew|tde=-1|NAME=RAD_S" "--joint-slew|tde=nan|NAME=RAD_S"
        "--joint-slew|tde=|NAME=RAD_S")
  string(REPLACE "|" ";" parts "${bad}")
  list(GET parts 0 opt)
  list(GET parts 1 val)
  list(GET parts 2 form)
  execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 ${opt} ${val}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT err MATCHES "expected ${form}")
    message(FATAL_ERROR "${opt} ${val} was accepted: rc ${rc}, '${err}'")
  endif()
endforeach()
# A yaw range out of [1, 180], or narrower than 180 for a loop without its heading frame.
foreach(bad "tde=0" "tde=200" "pid=90")
  execute_process(COMMAND ${APP} --scenario ${SCENARIO} --trials 1 --heading-frame tde=150
                          --yaw-range ${bad} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT err MATCHES "expected NAME=DEG|needs its heading frame")
    message(FATAL_ERROR "--yaw-range ${bad} was accepted: rc ${rc}, '${err}'")
  endif()
endforeach()
if(NOT EXISTS ${OUT}/run/trials.csv OR NOT EXISTS ${OUT}/run/plots/plots.gp)
  message(FATAL_ERROR "figure_eight --out wrote no trials.csv or plots/plots.gp")
endif()
message(STATUS "figure_eight smoke: ${n} result rows\n${out}")
