# Policy layer tests: observation / action / reward in one executable, the MLP evaluator and its
# weight formats in tests/policy/mlp/.
set(policy_io_sources "")
foreach(f test_observation.cpp test_action.cpp test_action_scaling.cpp test_reward.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND policy_io_sources ${f})
  endif()
endforeach()
if(policy_io_sources)
  aeromanip_add_test(test_policy_io ${policy_io_sources} LABELS policy)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mlp/CMakeLists.txt)
  add_subdirectory(mlp)
endif()
