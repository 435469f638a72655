# Closed-loop flights of the composed flight controller on the coupled multibody plant, and the
# coupled inertia the inner loops see, checked against the plant's CRBA.
aeromanip_add_test(test_closed_loop test_closed_loop.cpp test_coupled_inertia.cpp
                   LABELS integration)
