# eval_reach: deterministic evaluation of a reach policy in the deployed loop (docs/learning.md).
find_package(Threads REQUIRED)
add_executable(eval_reach main.cpp)
target_link_libraries(eval_reach PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps
                                         Threads::Threads)

if(AEROMANIP_BUILD_TESTS)
  # Smoke test on the shipped estimator-loop policy (6 goals, two inner loops, the JSON and CSV).
  add_test(NAME eval_reach:smoke
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:eval_reach>
                   -DPOLICY=${PROJECT_SOURCE_DIR}/examples/policies/reach_tde.amlp
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.cmake)
  set_tests_properties(eval_reach:smoke PROPERTIES LABELS "learning;apps" TIMEOUT 120)
endif()
