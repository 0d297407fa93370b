# Needs Google Benchmark, so it is built with the benchmarks only.
if(SPHEREOCC_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)
  sphereocc_add_example(my_kernel_bench SOURCE my_kernel_bench.cpp CHECK my_kernel_bench_check.py
                        LIBRARIES benchmark::benchmark)
  target_include_directories(my_kernel_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench)
endif()
