sphereocc_add_benchmark(sim sim_bench.cpp)
