sphereocc_add_test(spherical_test spherical_test.cpp)
sphereocc_add_test(erp_test erp_test.cpp)
sphereocc_add_test(descriptors_test descriptors_test.cpp)
sphereocc_add_test(fov_test fov_test.cpp)
