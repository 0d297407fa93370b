sphereocc_add_test(ops_test ops_test.cpp)
sphereocc_add_test(graph_test graph_test.cpp)
sphereocc_add_test(weights_test weights_test.cpp)
