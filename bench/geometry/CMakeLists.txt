sphereocc_add_benchmark(erp erp_bench.cpp)
