add_executable(sphereocc-run sphereocc_run.cpp)
target_link_libraries(sphereocc-run PRIVATE sphereocc_dev ZLIB::ZLIB)
install(TARGETS sphereocc-run)
