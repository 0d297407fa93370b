find_package(ZLIB REQUIRED)

sphereocc_add_test(npy_test npy_test.cpp)
sphereocc_add_test(npz_test npz_test.cpp)
target_link_libraries(io_npz_test PRIVATE ZLIB::ZLIB)
sphereocc_add_test(occ3d_test occ3d_test.cpp)
target_link_libraries(io_occ3d_test PRIVATE ZLIB::ZLIB)
sphereocc_add_test(point_cloud_test point_cloud_test.cpp)
sphereocc_add_test(safetensors_test safetensors_test.cpp)
