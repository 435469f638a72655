# figure_eight: the paper's figure-eight experiment (Table III) in simulation
# (docs/figure_eight.md). The scenario parser is its own library so that the unit test and the
# libFuzzer target (tests/fuzz/fuzz_scenario.cpp) use the same code. With MuJoCo
# (examples/mujoco/mujoco.cmake) the app also flies the MuJoCo plant (--plant mujoco).
include(${PROJECT_SOURCE_DIR}/examples/mujoco/mujoco.cmake)
find_package(Threads REQUIRED)

add_library(figure_eight_scenario STATIC scenario.cpp)
target_include_directories(figure_eight_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(figure_eight_scenario PUBLIC Eigen3::Eigen PRIVATE aeromanip_warnings
                                                   nlohmann_json::nlohmann_json)

add_executable(figure_eight main.cpp)
target_link_libraries(figure_eight PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps
                                           figure_eight_scenario Threads::Threads)
if(TARGET aeromanip_mujoco)
  target_link_libraries(figure_eight PRIVATE aeromanip_mujoco)
  target_compile_definitions(figure_eight PRIVATE AEROMANIP_WITH_MUJOCO=1)
endif()

if(AEROMANIP_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_executable(test_figure_eight tests/test_scenario.cpp)
  target_link_libraries(test_figure_eight PRIVATE figure_eight_scenario aeromanip
                                                  aeromanip_warnings Catch2::Catch2WithMain)
  target_compile_definitions(test_figure_eight PRIVATE
    FIGURE_EIGHT_SCENARIOS="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")
  catch_discover_tests(test_figure_eight TEST_PREFIX "figure_eight:" PROPERTIES LABELS "apps"
                       DISCOVERY_TIMEOUT 60 EXTRA_ARGS --warn NoTests)

  add_test(NAME apps:help:figure_eight
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:figure_eight> -P
                   ${PROJECT_SOURCE_DIR}/examples/help_test.cmake)
  set_tests_properties(apps:help:figure_eight PROPERTIES LABELS "apps")
  # Smoke: the quick scenario, one trial per cell; exit status 0 and the JSON keys of every row.
  add_test(NAME apps:figure_eight:smoke
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:figure_eight>
                   -DSCENARIO=${CMAKE_CURRENT_SOURCE_DIR}/scenarios/quick.json
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/smoke_test.cmake)
  set_tests_properties(apps:figure_eight:smoke PROPERTIES LABELS "apps" TIMEOUT 300)
  # A preview of an acceleration that is not fed forward (quick.json has no goal-motion frame)
  # is refused before anything flies.
  add_test(NAME apps:bad:figure_eight:preview_without_gain
           COMMAND figure_eight --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/quick.json
                   --goal-motion-preview 0.2)
  set_tests_properties(apps:bad:figure_eight:preview_without_gain PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "needs the goal acceleration fed forward")
  add_test(NAME apps:bad:figure_eight:apparent_gravity_without_gain
           COMMAND figure_eight --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/quick.json
                   --apparent-gravity)
  set_tests_properties(apps:bad:figure_eight:apparent_gravity_without_gain PROPERTIES
                       LABELS "apps" PASS_REGULAR_EXPRESSION
                       "apparent-gravity needs the goal acceleration fed forward")
  # The model-based outer loop flies no policy: naming one is refused, and so is its gain
  # without it.
  add_test(NAME apps:bad:figure_eight:policy_with_model_based
           COMMAND figure_eight --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/model_based.json
                   --policy tde=x.amlp)
  set_tests_properties(apps:bad:figure_eight:policy_with_model_based PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "flies no policy")
  add_test(NAME apps:bad:figure_eight:model_based_wn_without_it
           COMMAND figure_eight --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/quick.json
                   --model-based-wn 3)
  set_tests_properties(apps:bad:figure_eight:model_based_wn_without_it PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "needs the model-based outer loop")
  add_test(NAME apps:bad:figure_eight:model_based_wn_nan
           COMMAND figure_eight --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/model_based.json
                   --model-based-wn nan)
  set_tests_properties(apps:bad:figure_eight:model_based_wn_nan PROPERTIES LABELS "apps"
                       PASS_REGULAR_EXPRESSION "expected a finite number")
endif()
