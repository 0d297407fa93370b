# Compile-time checks: the program only has to compile; running it checks
# nothing more (every assertion is a static_assert).
sphereocc_add_test(voxel_grid_static voxel_grid_static.cpp)
