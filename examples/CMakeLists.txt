# Thin example and benchmark apps, one folder each; a folder is added when it has a CMakeLists.txt.
# Optional dependencies (Google Benchmark, MuJoCo, libtorch, ONNX) are found inside each app's
# folder, and an app whose dependency is missing is skipped with a message.
# Every app parses its command line with CLI11 (--help) and writes its --json output with
# nlohmann-json (Debian libcli11-dev, nlohmann-json3-dev): required for the examples, never for
# the header-only library.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
add_library(aeromanip_app_deps INTERFACE)
target_link_libraries(aeromanip_app_deps INTERFACE CLI11::CLI11 nlohmann_json::nlohmann_json)
file(GLOB app_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS app_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Every app answers --help with exit status 0.
if(AEROMANIP_BUILD_TESTS)
  foreach(app pose_demo flight_demo bench_inner_loop bench_plant bench_policy bench_pipeline
              bench_train policy_tools mjcf_export eval_reach)
    if(TARGET ${app})
      add_test(NAME apps:help:${app}
               COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:${app}> -P
                       ${CMAKE_CURRENT_SOURCE_DIR}/help_test.cmake)
      set_tests_properties(apps:help:${app} PROPERTIES LABELS "apps")
    endif()
  endforeach()
  # A NaN number option is refused with a message (CLI11's range checks alone let it through).
  set(nan_flight_demo "--payload;nan")
  set(nan_fault_campaign "--duration;nan")
  set(nan_figure_eight "--scenario;unused.json;--preview;nan")
  foreach(app flight_demo fault_campaign figure_eight)
    if(TARGET ${app})
      add_test(NAME apps:nan:${app}
               COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:${app}> "-DARGS=${nan_${app}}" -P
                       ${CMAKE_CURRENT_SOURCE_DIR}/nan_option_test.cmake)
      set_tests_properties(apps:nan:${app} PROPERTIES LABELS "apps")
    endif()
  endforeach()
  if(TARGET figure_eight)
    add_test(NAME apps:nan:figure_eight:goal_motion_preview
             COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:figure_eight>
                     "-DARGS=--scenario;unused.json;--goal-motion-preview;nan" -P
                     ${CMAKE_CURRENT_SOURCE_DIR}/nan_option_test.cmake)
    set_tests_properties(apps:nan:figure_eight:goal_motion_preview PROPERTIES LABELS "apps")
    add_test(NAME apps:nan:figure_eight:speed_ramp
             COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:figure_eight>
                     "-DARGS=--scenario;unused.json;--speed-ramp;nan" -P
                     ${CMAKE_CURRENT_SOURCE_DIR}/nan_option_test.cmake)
    set_tests_properties(apps:nan:figure_eight:speed_ramp PROPERTIES LABELS "apps")
  endif()
  # The README's demo flies to the end (non-finite commands make it exit non-zero).
  if(TARGET flight_demo)
    add_test(NAME apps:flight_demo COMMAND flight_demo --json ${CMAKE_CURRENT_BINARY_DIR}/flight_demo.json)
    set_tests_properties(apps:flight_demo PROPERTIES LABELS "apps")
  endif()
endif()
