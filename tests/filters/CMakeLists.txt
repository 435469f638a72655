aeromanip_add_test(test_filters test_filters.cpp LABELS filters)
