sphereocc_add_test(ops_test ops_test.cpp)
sphereocc_add_test(graph_test graph_test.cpp)
sphereocc_add_test(weights_test weights_test.cpp)
sphereocc_add_test(conv_kernel_test conv_kernel_test.cpp)

# The same kernel tests with SIMD disabled: the scalar fallback a build
# without any SIMD architecture gets.
sphereocc_add_test(conv_kernel_scalar_test conv_kernel_test.cpp)
target_compile_definitions(runtime_conv_kernel_scalar_test PRIVATE SPHEREOCC_NO_SIMD)
sphereocc_add_test(sampler_ops_test sampler_ops_test.cpp)
