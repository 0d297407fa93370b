sphereocc_add_test(parity_test parity_test.cpp)
