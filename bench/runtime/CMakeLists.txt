sphereocc_add_benchmark(ops ops_bench.cpp)
