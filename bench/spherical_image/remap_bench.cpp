// The 360° image operations at a real panorama's size, 5760 × 2880 RGB
// 8-bit, bilinear: six 1440² cube faces, a 90° 1024² perspective view, and
// the full sphere resampled to the network input 2496 × 512 of
// docs/spec.md §1 (area filter). The peer is bench/peers/spherical_image.py
// (numpy, and OpenCV's cv2.remap); bench/spherical_image/run.sh runs both.
#include <array>
#include <cstdint>
#include <random>

#include <benchmark/benchmark.h>

#include <sphereocc/spherical_image.hpp>

namespace {

using namespace sphereocc;

const io::image& panorama() {
  static const io::image im = [] {
    io::image p = make_image(5760, 2880, 3);
    std::mt19937 rng(7);
    for (auto& v : p.pixels) v = static_cast<std::uint8_t>(rng() >> 24);
    return p;
  }();
  return im;
}

void BM_erp_to_cube_1440(benchmark::State& state) {
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  io::image horizon = make_image(6 * 1440, 1440, 3);
  const auto faces = cube_face_views(view(horizon), cube_layout::horizon);
  for (auto _ : state) {
    erp_to_cube<std::uint8_t>(view(panorama()), faces, image_interpolation::bilinear, erp_range::full_sphere(), pool);
    benchmark::DoNotOptimize(horizon.pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * 6 * 1440 * 1440);
}

void BM_erp_to_perspective_1024(benchmark::State& state) {
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  io::image out = make_image(1024, 1024, 3);
  const perspective_camera camera{1024, 1024};
  for (auto _ : state) {
    erp_to_perspective<std::uint8_t>(view(panorama()), view(out), camera, image_interpolation::bilinear,
                                     erp_range::full_sphere(), pool);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * 1024 * 1024);
}

void BM_resample_to_network(benchmark::State& state) {
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  io::image out = make_image(2496, 512, 3);
  for (auto _ : state) {
    resample_erp<std::uint8_t>(view(panorama()), erp_range::full_sphere(), view(out), erp_range::spheriverse(),
                               image_interpolation::bilinear, pool);
    benchmark::DoNotOptimize(out.pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * 2496 * 512);
}

}  // namespace

BENCHMARK(BM_erp_to_cube_1440)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_erp_to_perspective_1024)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_resample_to_network)->Arg(2)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
