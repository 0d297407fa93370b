find_package(ZLIB REQUIRED)

sphereocc_add_benchmark(formats formats_bench.cpp)
target_link_libraries(bench_io_formats PRIVATE ZLIB::ZLIB)
