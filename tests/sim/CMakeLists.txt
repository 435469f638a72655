# Simulation tests: multibody algorithms, plant, sensors, batch (test_sim) and the MuJoCo
# cross-checks (test_sim_mujoco, only when MuJoCo is installed; CI installs libmujoco-dev).
include(${PROJECT_SOURCE_DIR}/examples/mujoco/mujoco.cmake)
find_package(Threads REQUIRED)

aeromanip_add_test(test_sim test_multibody.cpp test_plant.cpp test_sensors.cpp test_batch.cpp
                   LABELS sim LIBS Threads::Threads)

if(TARGET aeromanip_mujoco)
  aeromanip_add_test(test_sim_mujoco test_mujoco.cpp LABELS sim mujoco LIBS aeromanip_mujoco)
else()
  message(STATUS "aeromanip: MuJoCo absent, test_sim_mujoco skipped")
endif()
