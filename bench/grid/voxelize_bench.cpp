// Voxelising one labelled 230,400-point sweep into the 200 × 200 × 16 grid,
// on the inputs bench/peers/grid_voxelize.py writes (run by bench/grid/run.sh;
// the directory is SPHEREOCC_BENCH_DATA), at 1 and 2 threads.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "sphereocc/grid/voxelize.hpp"
#include "sphereocc/io/npy.hpp"

namespace {
using namespace sphereocc;

void register_sweep(const std::string& dir) {
  const auto points = std::make_shared<io::npy_array>(io::read_npy(dir + "/sweep_points.npy"));
  const auto labels = std::make_shared<io::npy_array>(io::read_npy(dir + "/sweep_labels.npy"));
  for (const std::size_t threads : {1, 2}) {
    auto run = [points, labels, threads](benchmark::State& state) {
      thread_pool pool(threads);
      const occupancy_grid grid;
      const std::span<const float> xyzi = points->values<float>();
      const std::span<const std::uint8_t> label = labels->values<std::uint8_t>();
      for (auto _ : state) {
        auto v = voxelize(grid, xyzi, 4, label, {}, pool);
        benchmark::DoNotOptimize(v.labels.data());
      }
      state.SetItemsProcessed(state.iterations() * labels->size());
    };
    benchmark::RegisterBenchmark(("BM_voxelize_sweep/" + std::to_string(threads)).c_str(), run)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}
}  // namespace

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_DATA");
  if (!dir) {
    std::fprintf(stderr,
                 "set SPHEREOCC_BENCH_DATA to a directory written by bench/peers/grid_voxelize.py --write "
                 "(bench/grid/run.sh does both)\n");
    return 2;
  }
  register_sweep(dir);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
