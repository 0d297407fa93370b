sphereocc_add_benchmark(samplers main.cpp bandwidth_bench.cpp deformable_attention_bench.cpp grid_sample_bench.cpp
                        deformable_conv_bench.cpp)
sphereocc_add_benchmark(dcnv3 dcnv3_bench.cpp)
