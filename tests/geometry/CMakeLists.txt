sphereocc_add_test(spherical_test spherical_test.cpp)
sphereocc_add_test(erp_test erp_test.cpp)
sphereocc_add_test(descriptors_test descriptors_test.cpp)
sphereocc_add_test(fov_test fov_test.cpp)

# The same tests with SIMD disabled: the scalar fallback a build without any
# SIMD architecture gets.
sphereocc_add_test(erp_scalar_test erp_test.cpp)
target_compile_definitions(geometry_erp_scalar_test PRIVATE SPHEREOCC_NO_SIMD)
sphereocc_add_test(spherical_scalar_test spherical_test.cpp)
target_compile_definitions(geometry_spherical_scalar_test PRIVATE SPHEREOCC_NO_SIMD)
sphereocc_add_test(point_set_test point_set_test.cpp)
