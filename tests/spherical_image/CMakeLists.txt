sphereocc_add_test(cubemap_test cubemap_test.cpp)
sphereocc_add_test(perspective_test perspective_test.cpp)
sphereocc_add_test(rotation_test rotation_test.cpp)
sphereocc_add_test(resample_test resample_test.cpp)

# The scalar fallback a build without any SIMD architecture gets.
sphereocc_add_test(rotation_scalar_test rotation_test.cpp)
target_compile_definitions(spherical_image_rotation_scalar_test PRIVATE SPHEREOCC_NO_SIMD)
