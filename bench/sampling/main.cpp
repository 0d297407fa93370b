// The sampler benchmarks in one program, so that every kernel and the
// memory-bandwidth reference are measured in the same run. Inputs come from
// SPHEREOCC_BENCH_INPUTS (bench/sampling/run.sh writes them).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "inputs.hpp"

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_INPUTS");
  if (!dir) {
    std::fprintf(stderr, "SPHEREOCC_BENCH_INPUTS is not set: run bench/sampling/run.sh, which writes the inputs\n");
    return 2;
  }
  try {
    sphereocc::bench::register_bandwidth();
    sphereocc::bench::register_deformable_attention(dir);
    sphereocc::bench::register_grid_sample(dir);
    sphereocc::bench::register_deformable_conv(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
