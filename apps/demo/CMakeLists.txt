add_executable(sphereocc-demo sphereocc_demo.cpp)
target_link_libraries(sphereocc-demo PRIVATE sphereocc_dev ZLIB::ZLIB)
install(TARGETS sphereocc-demo)
