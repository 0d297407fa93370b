// Throughput of the simulator on the shapes the demo uses: rendering the
// 2496 × 512 ERP image and sweeping the default 128-beam pattern (230,400
// rays) through a generated scene, at 1 and 2 threads, for each category
// (seed 1); the complete ground truth of the scene and the camera's
// visibility mask on the 200 × 200 × 16 grid; and the whole frame (scene,
// image, sweep, both ground truths, mask). Items are pixels, rays or voxels.
#include <benchmark/benchmark.h>

#include <string>

#include "sphereocc/sim/frame.hpp"

namespace {
using namespace sphereocc;

void register_all() {
  for (const sim::scene_kind kind : sim::scene_kinds) {
    const std::string name(name_of(kind));
    for (const std::size_t threads : {1, 2}) {
      benchmark::RegisterBenchmark(("BM_render_2496x512/" + name + "/" + std::to_string(threads)).c_str(),
                                   [kind, threads](benchmark::State& state) {
                                     thread_pool pool(threads);
                                     const sim::raycaster rc(sim::generate_scene(1, kind));
                                     const erp_camera camera = erp_camera::spheriverse();
                                     for (auto _ : state) {
                                       auto r = sim::render_erp(rc, camera, {}, pool);
                                       benchmark::DoNotOptimize(r.classes.data());
                                     }
                                     state.SetItemsProcessed(state.iterations() * camera.width * camera.height);
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("BM_sweep_230400/" + name + "/" + std::to_string(threads)).c_str(),
                                   [kind, threads](benchmark::State& state) {
                                     thread_pool pool(threads);
                                     const sim::raycaster rc(sim::generate_scene(1, kind));
                                     for (auto _ : state) {
                                       auto s = sim::simulate_lidar(rc, {}, pool);
                                       benchmark::DoNotOptimize(s.points.data());
                                     }
                                     state.SetItemsProcessed(state.iterations() * 230400);
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("BM_complete_gt/" + name + "/" + std::to_string(threads)).c_str(),
                                   [kind, threads](benchmark::State& state) {
                                     thread_pool pool(threads);
                                     const auto scene = sim::generate_scene(1, kind);
                                     const occupancy_grid grid;
                                     for (auto _ : state) {
                                       auto labels = sim::voxelize_scene(scene, grid, {}, pool);
                                       benchmark::DoNotOptimize(labels.data());
                                     }
                                     state.SetItemsProcessed(state.iterations() * grid.size());
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("BM_camera_mask_2496x512/" + name + "/" + std::to_string(threads)).c_str(),
                                   [kind, threads](benchmark::State& state) {
                                     thread_pool pool(threads);
                                     const occupancy_grid grid;
                                     const auto labels = sim::voxelize_scene(sim::generate_scene(1, kind), grid);
                                     const erp_camera camera = erp_camera::spheriverse();
                                     for (auto _ : state) {
                                       auto mask = sim::camera_visibility(grid, std::span<const std::uint8_t>(labels),
                                                                          camera, pose3<double>::Identity(), pool);
                                       benchmark::DoNotOptimize(mask.data());
                                     }
                                     state.SetItemsProcessed(state.iterations() * camera.width * camera.height);
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  for (const std::size_t threads : {1, 2})
    benchmark::RegisterBenchmark(("BM_frame_urban/" + std::to_string(threads)).c_str(),
                                 [threads](benchmark::State& state) {
                                   thread_pool pool(threads);
                                   sim::frame_options o;
                                   o.seed = 1;
                                   for (auto _ : state) {
                                     auto f = sim::simulate_frame(o, pool);
                                     benchmark::DoNotOptimize(f.gt_rows.data());
                                   }
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}
}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
