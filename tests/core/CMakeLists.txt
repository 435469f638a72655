aeromanip_add_test(test_core test_config.cpp test_test_support.cpp LABELS core)
