# train_ppo: PPO on the paper's reach task in the deployed loop (docs/learning.md). Like
# bench_train, Eigen hands its products to OpenBLAS (EIGEN_USE_BLAS) when Debian's libopenblas is
# found (every translation unit of the program agrees); Eigen's own GEMM otherwise.
find_package(Threads REQUIRED)
add_executable(train_ppo main.cpp)
target_link_libraries(train_ppo PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps
                                        Threads::Threads)
find_library(AEROMANIP_OPENBLAS NAMES openblas libopenblas.so.0)
if(AEROMANIP_OPENBLAS)
  find_package(OpenMP QUIET)
  target_compile_definitions(train_ppo PRIVATE EIGEN_USE_BLAS)
  target_link_libraries(train_ppo PRIVATE ${AEROMANIP_OPENBLAS} ${CMAKE_DL_LIBS})
  if(OpenMP_CXX_FOUND)
    target_link_libraries(train_ppo PRIVATE OpenMP::OpenMP_CXX)
  endif()
endif()

if(AEROMANIP_BUILD_TESTS)
  # Smoke test: a tiny network, 8 environments, horizon 8, 2 iterations; the log, the exported
  # policy (read back by policy_tools info, which re-checks the goldens) and the JSON must exist.
  set(train_ppo_tool "")
  if(TARGET policy_tools)
    set(train_ppo_tool $<TARGET_FILE:policy_tools>)
  endif()
  add_test(NAME train_ppo:smoke
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:train_ppo> -DTOOL=${train_ppo_tool}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.cmake)
  set_tests_properties(train_ppo:smoke PROPERTIES LABELS "learning;apps" TIMEOUT 120)
  # The paper's form of the estimator trains through the same loop (one tiny iteration).
  add_test(NAME train_ppo:literal_estimator
           COMMAND train_ppo --inner-loop tde-literal --actor-hidden 8,8 --critic-hidden 8,8
                   --envs 4 --horizon 4 --minibatch 16 --iterations 1 --eval-every 0
                   --out ${CMAKE_CURRENT_BINARY_DIR}/literal)
  set_tests_properties(train_ppo:literal_estimator PROPERTIES LABELS "learning;apps" TIMEOUT 60
                       PASS_REGULAR_EXPRESSION "estimator as the paper writes it.*1 iterations")
  # More evaluation episodes than the minibatch has columns (the evaluation is sliced).
  add_test(NAME train_ppo:wide_evaluation
           COMMAND train_ppo --actor-hidden 8,8 --critic-hidden 8,8 --envs 8 --horizon 4
                   --minibatch 32 --iterations 1 --eval-every 1 --eval-envs 100
                   --out ${CMAKE_CURRENT_BINARY_DIR}/wide_eval)
  set_tests_properties(train_ppo:wide_evaluation PROPERTIES LABELS "learning;apps" TIMEOUT 60
                       PASS_REGULAR_EXPRESSION "eval it 1: success .* of 100")
  add_test(NAME apps:help:train_ppo
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:train_ppo> -P
                   ${PROJECT_SOURCE_DIR}/examples/help_test.cmake)
  set_tests_properties(apps:help:train_ppo PROPERTIES LABELS "apps")
  # The apparent-gravity view turns the policy's view by the fed-forward acceleration: refused
  # without the goal-motion frame, before anything trains.
  add_test(NAME apps:bad:train_ppo:apparent_gravity_without_goal_motion
           COMMAND train_ppo --iterations 1 --apparent-gravity)
  set_tests_properties(apps:bad:train_ppo:apparent_gravity_without_goal_motion PROPERTIES
                       LABELS "apps" PASS_REGULAR_EXPRESSION "requires --goal-motion")
endif()
