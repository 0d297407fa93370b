sphereocc_add_test(npy_test npy_test.cpp)
