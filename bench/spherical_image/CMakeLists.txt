sphereocc_add_benchmark(remap remap_bench.cpp)
