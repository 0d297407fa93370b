// Accumulating one 200 × 200 × 16 frame into an occupancy_accumulator (every
// default partition: 8 azimuth sectors × 4 layer groups), per protocol, on
// the frames bench/peers/metrics_bincount.py writes (run by bench/metrics/run.sh;
// the directory is SPHEREOCC_BENCH_DATA). One thread: the accumulator is
// single-threaded by design (shards run in parallel instead).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "sphereocc/io/npy.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"

namespace {
using namespace sphereocc;

void register_case(const std::string& dir, const std::string& protocol, const std::string& kind) {
  const std::string stem = dir + "/" + protocol + "_" + kind + "_";
  auto gt = std::make_shared<io::npy_array>(io::read_npy(stem + "gt.npy"));
  auto pred = std::make_shared<io::npy_array>(io::read_npy(stem + "pred.npy"));
  auto mask = std::make_shared<io::npy_array>();
  if (protocol == "occ3d") *mask = io::read_npy(stem + "mask.npy");
  benchmark::RegisterBenchmark(("BM_accumulate/" + protocol + "/" + kind).c_str(), [=](benchmark::State& state) {
    occupancy_accumulator acc(protocol_by_name(protocol), voxel_grid<>(occupancy_grid{}));
    const occupancy_frame frame{gt->values<std::uint8_t>(), pred->values<std::uint8_t>(),
                                protocol == "occ3d" ? mask->values<std::uint8_t>() : std::span<const std::uint8_t>{}};
    for (auto _ : state) acc.add(frame);
    benchmark::DoNotOptimize(acc.counts().overall.counts().data());
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(frame.gt.size()));
  })->Unit(benchmark::kMicrosecond);
}
}  // namespace

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_DATA");
  if (!dir) {
    std::fprintf(stderr,
                 "set SPHEREOCC_BENCH_DATA to a directory written by bench/peers/metrics_bincount.py --write "
                 "(bench/metrics/run.sh does both)\n");
    return 2;
  }
  for (const char* protocol : {"surroundocc", "occ3d"})
    for (const char* kind : {"structured", "uniform"}) register_case(dir, protocol, kind);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
