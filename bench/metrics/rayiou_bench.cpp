// RayIoU of one Occ3D frame (200 × 200 × 16, 0.4 m) from 8 origins: both
// volumes cast along 8 × 14,040 rays and the frame counted, on 1 and 2
// threads, on the frame bench/peers/metrics_rayiou.py writes (run by
// bench/metrics/rayiou_run.sh; the directory is SPHEREOCC_BENCH_DATA).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "sphereocc/io/npy.hpp"
#include "sphereocc/metrics/rayiou_accumulator.hpp"

namespace {
using namespace sphereocc;

void register_frame(const std::string& dir) {
  auto gt = std::make_shared<io::npy_array>(io::read_npy(dir + "/gt.npy"));
  auto pred = std::make_shared<io::npy_array>(io::read_npy(dir + "/pred.npy"));
  const io::npy_array o = io::read_npy(dir + "/origins.npy");
  auto origins = std::make_shared<std::vector<std::array<double, 3>>>();
  const auto v = o.values<double>();
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) origins->push_back({v[i], v[i + 1], v[i + 2]});
  for (const int threads : {1, 2}) {
    benchmark::RegisterBenchmark(
        ("BM_rayiou_frame/" + std::to_string(threads)).c_str(),
        [=](benchmark::State& state) {
          rayiou_accumulator acc(occ3d_protocol(), voxel_grid<>(occ3d_grid()));
          thread_pool pool(static_cast<std::size_t>(threads));
          const rayiou_frame frame{gt->values<std::uint8_t>(), pred->values<std::uint8_t>(), *origins};
          for (auto _ : state) acc.add(frame, &pool);
          benchmark::DoNotOptimize(acc.counts().tp[0].data());
          state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(origins->size() * lidar_ray_count));
        })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}
}  // namespace

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_DATA");
  if (!dir) {
    std::fprintf(stderr,
                 "set SPHEREOCC_BENCH_DATA to a directory written by bench/peers/metrics_rayiou.py --write "
                 "(bench/metrics/rayiou_run.sh does both)\n");
    return 2;
  }
  register_frame(dir);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
