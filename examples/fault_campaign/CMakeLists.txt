# fault_campaign: inner loops flying their reach policies through injected faults
# (docs/faults.md). faults.hpp and flight.hpp hold one flight; test_faults.cpp checks that every
# fault perturbs what it claims.
find_package(Threads REQUIRED)
add_executable(fault_campaign main.cpp)
target_link_libraries(fault_campaign PRIVATE aeromanip aeromanip_warnings aeromanip_app_deps
                                             Threads::Threads)

if(AEROMANIP_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)  # imported targets are visible per directory
  include(Catch)
  add_executable(test_fault_campaign test_faults.cpp)
  target_include_directories(test_fault_campaign PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_fault_campaign PRIVATE aeromanip_test_support Catch2::Catch2WithMain)
  catch_discover_tests(test_fault_campaign TEST_PREFIX "test_fault_campaign:"
                       PROPERTIES LABELS "apps" DISCOVERY_TIMEOUT 60 EXTRA_ARGS --warn NoTests)
  # Smoke run (smoke_test.cmake): 2 seeds, 2 faults, every inner loop on the development policy
  # of docs/learning.md.
  add_test(NAME apps:fault_campaign:smoke
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:fault_campaign>
                   -DPOLICY=${PROJECT_SOURCE_DIR}/docs/training/tde_cpu_run1/policy.amlp
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/smoke -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.cmake)
  set_tests_properties(apps:fault_campaign:smoke PROPERTIES LABELS "apps" TIMEOUT 120)
  # The assertion fires: with the asserted rotor limit below the hover share, exit status 3 and
  # the first violation on stderr.
  add_test(NAME apps:fault_campaign:violation
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:fault_campaign> -P
                   ${CMAKE_CURRENT_SOURCE_DIR}/violation_test.cmake)
  set_tests_properties(apps:fault_campaign:violation PROPERTIES LABELS "apps")
  add_test(NAME apps:help:fault_campaign
           COMMAND ${CMAKE_COMMAND} -DAPP=$<TARGET_FILE:fault_campaign> -P
                   ${PROJECT_SOURCE_DIR}/examples/help_test.cmake)
  set_tests_properties(apps:help:fault_campaign PROPERTIES LABELS "apps")
endif()
