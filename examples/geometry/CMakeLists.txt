add_executable(lidar_to_erp lidar_to_erp.cpp)
target_link_libraries(lidar_to_erp PRIVATE sphereocc_dev)
add_test(NAME examples/lidar_to_erp COMMAND lidar_to_erp ${CMAKE_CURRENT_BINARY_DIR}/lidar_erp.ppm)
