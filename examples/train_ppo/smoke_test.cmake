# ctest case train_ppo:smoke: two iterations of train_ppo with a tiny network must exit 0 and
# write the CSV log (a header and two rows), the JSON, the checkpoint, the generated header and
# an AEROMLP file that policy_tools info accepts (its loader re-evaluates the trainer's golden
# vectors), the evaluation log (a header and a row per iteration) and the best evaluated policy;
# a third iteration resumed from the checkpoint appends its row to the log. The first run caps
# the exploration (0.5 moving to 0.2), swaps the position reward, moves the goals and flies the
# heading frame, the goal trim, the calibrated arm, a yaw range of +-90 deg, a joint slew of
# 8 rad/s, the asymmetric critic, observation statistics frozen after one iteration and an L2
# penalty on the mean action: the JSON's action stds must respect the cap of its last iteration,
# and the settings must be reported. A resume without the asymmetric critic is refused; the
# resumed run (evaluated once more) keeps the first run's best policy unless it beats it.
#   cmake -DAPP=<train_ppo> -DTOOL=<policy_tools or empty> -DOUT=<dir> -P smoke_test.cmake
include(${CMAKE_CURRENT_LIST_DIR}/../smoke_checks.cmake)
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${APP} --preset cpu --actor-hidden 16,16 --critic-hidden 16,16 --envs 8
                        --horizon 8 --minibatch 32 --iterations 2 --seed 3 --out ${OUT}
                        --eval-every 1 --eval-envs 4 --json ${OUT}/result.json --sigma-max 0.5
                        --sigma-max-end 0.2 --sigma-anneal 2 --reward-pos 10,100,2,2
                        --goal-speed-max 0.5 --goal-turn-rate-max 2 --heading-frame -30
                        --goal-trim --calibrated-arm --yaw-range 90 --joint-slew 8
                        --privileged-critic --freeze-obs-stats 1 --soft-bound 0
                        --bounds-coef 0.01 --lr-max 1e-3 --lr-max-end 1e-5 --lr-anneal 0,1
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "train_ppo exited with ${rc}\n${out}${err}")
endif()
message(STATUS "${out}")
foreach(f train_log.csv policy.amlp policy.hpp checkpoint.bin result.json eval_log.csv
          policy_best.amlp)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "train_ppo did not write ${OUT}/${f}")
  endif()
endforeach()
smoke_require_lines(${OUT}/train_log.csv 3)  # a header and 2 rows
if(NOT out MATCHES "action std capped at 0.5, moving to 0.2 over 2 iterations" OR
   NOT out MATCHES "position reward 10 exp\\(-100 d\\^2\\)" OR
   NOT out MATCHES "training goals move at up to 0.5 m/s, turning at up to 2 rad/s" OR
   NOT out MATCHES "heading frame, goal heading -30 deg" OR NOT out MATCHES "goal trim on" OR
   NOT out MATCHES "kinematics know each episode's arm" OR
   NOT out MATCHES "yaw action in \\[-90, 90\\] deg of the heading frame" OR
   NOT out MATCHES "joint reference slewed at 8 rad/s" OR
   NOT out MATCHES "asymmetric critic: .*9 inputs" OR
   NOT out MATCHES "observation statistics frozen from iteration 2 on" OR
   NOT out MATCHES "bounds loss 0.01 sum max\\(\\|mu\\| - 0, 0\\)" OR
   NOT out MATCHES "learning rate capped at 0.001, moving to 1e-05 from iteration 0 to 1")
  message(FATAL_ERROR "train_ppo did not report the exploration cap, the position reward, "
                      "the moving goals or the controller settings")
endif()
file(READ ${OUT}/result.json j)
string(JSON cap GET "${j}" sigma_max_last)
string(JSON sigma GET "${j}" sigma_mean)
string(JSON turn GET "${j}" goal_turn_rate_max_rad_s)
string(JSON heading GET "${j}" heading_frame_deg)
string(JSON trim GET "${j}" goal_trim)
string(JSON slew GET "${j}" joint_slew_rad_s)
string(JSON priv GET "${j}" privileged_critic_inputs)
string(JSON lr GET "${j}" lr)
string(JSON lr_end GET "${j}" lr_max_end)
# The learning-rate cap of the second iteration is 1e-5, below the initial 1e-4.
if(lr GREATER 1.00001e-5 OR NOT lr_end EQUAL 1e-5)
  message(FATAL_ERROR "last learning rate ${lr} (expected <= 1e-5 under the cap), lr_max_end "
                      "${lr_end}")
endif()
if(NOT turn EQUAL 2 OR NOT heading EQUAL -30 OR NOT trim STREQUAL "ON" OR NOT slew EQUAL 8 OR
   NOT priv EQUAL 9)
  message(FATAL_ERROR "result.json reports a goal turn rate of ${turn} (expected 2), heading "
                      "${heading} (-30), goal trim ${trim} (ON), joint slew ${slew} (8), "
                      "privileged critic inputs ${priv} (9)")
endif()
# the cap of the second (last) iteration: 0.5 (0.2 / 0.5)^(1/2) = 0.316, on every action std
string(JSON nstd LENGTH "${j}" action_std)
if(NOT nstd EQUAL 10)
  message(FATAL_ERROR "result.json reports ${nstd} action standard deviations (expected 10)")
endif()
foreach(a RANGE 9)
  string(JSON sd GET "${j}" action_std ${a})
  if(sd GREATER 0.3163)
    message(FATAL_ERROR "action_std[${a}] = ${sd} exceeds the exploration cap")
  endif()
endforeach()
if(cap LESS 0.3162 OR cap GREATER 0.3163 OR sigma GREATER 0.3163)
  message(FATAL_ERROR "exploration cap ${cap}, mean std ${sigma}: expected 0.3162 and below")
endif()
smoke_require_lines(${OUT}/eval_log.csv 3)   # a header and an evaluation per iteration
if(NOT out MATCHES "probe: .* expected")
  message(FATAL_ERROR "train_ppo printed no expected wall time")
endif()
execute_process(COMMAND ${APP} --preset cpu --actor-hidden 16,16 --critic-hidden 16,16 --envs 8
                        --horizon 8 --minibatch 32 --iterations 1 --seed 3 --out ${OUT}/blind
                        --eval-envs 4 --resume ${OUT}/checkpoint.bin
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "asymmetric critic")
  message(FATAL_ERROR "train_ppo resumed an asymmetric-critic checkpoint without the "
                      "asymmetric critic (exit ${rc})\n${out}${err}")
endif()
string(JSON best1 GET "${j}" best_eval_iteration)
file(READ ${OUT}/policy_best.amlp best_before HEX)
execute_process(COMMAND ${APP} --preset cpu --actor-hidden 16,16 --critic-hidden 16,16 --envs 8
                        --horizon 8 --minibatch 32 --iterations 1 --seed 3 --out ${OUT}
                        --eval-every 1 --eval-envs 4 --resume ${OUT}/checkpoint.bin
                        --privileged-critic --json ${OUT}/resumed.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "resumed from .* at iteration 2")
  message(FATAL_ERROR "train_ppo --resume exited with ${rc}\n${out}${err}")
endif()
if(NOT out MATCHES "best evaluation so far [0-9.]+% at iteration ${best1} ")
  message(FATAL_ERROR "the resumed run did not take over the best evaluation (iteration "
                      "${best1})\n${out}")
endif()
file(READ ${OUT}/resumed.json jr)
string(JSON best2 GET "${jr}" best_eval_iteration)
file(READ ${OUT}/policy_best.amlp best_after HEX)
# Did iteration 3 beat the first run's best by the rule (success, then lower median error)?
file(STRINGS ${OUT}/eval_log.csv erows)
list(GET erows ${best1} row_best)  # row k of the file (after the header) is iteration k
list(GET erows 3 row_new)
string(REPLACE "," ";" row_best "${row_best}")
string(REPLACE "," ";" row_new "${row_new}")
list(GET row_best 4 s_best)
list(GET row_best 6 q_best)
list(GET row_new 4 s_new)
list(GET row_new 6 q_new)
set(beaten OFF)
if(s_new GREATER s_best OR (s_new EQUAL s_best AND q_new LESS q_best))
  set(beaten ON)
endif()
if(beaten AND (NOT best2 EQUAL 3 OR best_after STREQUAL best_before))
  message(FATAL_ERROR "the resumed evaluation beat iteration ${best1} but policy_best.amlp is "
                      "from ${best2}")
endif()
if(NOT beaten AND (NOT best2 EQUAL best1 OR NOT best_after STREQUAL best_before))
  message(FATAL_ERROR "the resumed run replaced the best policy (iteration ${best1}) by "
                      "iteration ${best2}, which does not beat it")
endif()
file(STRINGS ${OUT}/train_log.csv lines)
list(LENGTH lines n)
list(GET lines 3 row)
if(NOT n EQUAL 4 OR NOT row MATCHES "^3,")
  message(FATAL_ERROR "the resumed run did not append iteration 3 to train_log.csv")
endif()
if(TOOL)
  execute_process(COMMAND ${TOOL} info ${OUT}/policy.amlp RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "policy_tools info rejected the exported policy (${rc})\n${out}${err}")
  endif()
  message(STATUS "${out}")
endif()
# A NaN exploration cap, an anneal without its end, a turn rate without a goal speed, a
# negative or NaN joint slew, a NaN learning-rate bound, an initial rate above it, a negative soft
# bound, a NaN bounds coefficient, a negative freeze iteration, a learning-rate cap schedule
# without its iterations, one ending above the bound and one over an empty range are refused
# before anything runs.
foreach(bad "--sigma-max;nan" "--sigma-max;0.3;--sigma-anneal;2" "--goal-turn-rate-max;1"
        "--joint-slew;-1" "--joint-slew;nan" "--lr-max;nan" "--lr;1e-3;--lr-max;1e-4"
        "--soft-bound;-1" "--bounds-coef;nan" "--freeze-obs-stats;-1" "--lr-max-end;1e-4"
        "--lr-max-end;0.5;--lr-anneal;0,5" "--lr-max-end;1e-4;--lr-anneal;5,5")
  execute_process(COMMAND ${APP} --preset cpu --actor-hidden 8 --critic-hidden 8 --envs 4
                          --horizon 4 --minibatch 16 --iterations 1 --out ${OUT}/bad ${bad}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(rc EQUAL 0)
    message(FATAL_ERROR "train_ppo accepted ${bad}")
  endif()
endforeach()
