# Learning core (include/aeromanip/learning/): exactness against PyTorch and hand-computed cases
# in test_learning; the PPO learning test (a small reach task solved within a bounded budget,
# and the broken variants that must not solve it) and the asymmetric critic in test_learning_ppo.
set(learning_data_dir ${PROJECT_SOURCE_DIR}/tests/data/learning)
set(policy_data_dir ${PROJECT_SOURCE_DIR}/tests/data/policy)
aeromanip_add_test(test_learning test_ppo_loss.cpp test_optim.cpp test_statistics.cpp
                   test_export.cpp test_elu_kernel.cpp LABELS learning)
target_compile_definitions(test_learning PRIVATE AEROMANIP_LEARNING_DATA_DIR="${learning_data_dir}")
aeromanip_add_test(test_learning_ppo test_ppo_reach.cpp test_ppo_privileged.cpp LABELS learning)
# The paper's reach task in the deployed loop (learning/reach_task.hpp) against a replica flown
# through FlightController::step.
find_package(Threads REQUIRED)
aeromanip_add_test(test_learning_reach test_reach_task.cpp LABELS learning LIBS Threads::Threads)
