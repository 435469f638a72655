aeromanip_add_test(test_kinematics test_arm_model.cpp test_forward_kinematics.cpp test_inertia.cpp
                   test_platform.cpp
                   LABELS kinematics)
