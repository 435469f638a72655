aeromanip_add_test(test_geometry test_so3.cpp test_rotation.cpp test_euler.cpp test_se3.cpp
                   test_symmetric_eigen.cpp
                   LABELS geometry)
