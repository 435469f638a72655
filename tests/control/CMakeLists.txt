# Stateless pieces and actuators (fast), then the closed-loop evidence for the three inner loops.
aeromanip_add_test(test_control test_motor_model.cpp test_mellinger.cpp test_allocation.cpp
                   LABELS control)
aeromanip_add_test(test_inner_loops test_inner_loops.cpp test_delay_estimator_controller.cpp
                   LABELS control)
