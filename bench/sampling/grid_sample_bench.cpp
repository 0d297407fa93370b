// Bilinear grid_sample of SphereOcc's level maps (D channels) at head 0's
// deformable-attention points, in both layouts.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "inputs.hpp"
#include "sphereocc/sampling/grid_sample.hpp"

namespace sphereocc::bench {

namespace {

void run_grid_sample(benchmark::State& state, const std::string& dir, int level, channel_layout layout) {
  const auto& l = lifting_levels[level];
  const std::string name = std::to_string(level);
  const auto nchw = load_input(dir, "grid" + name + "_map", l.dim * l.height * l.width);
  const auto loc = load_input(dir, "msda" + name + "_loc", l.queries * heads * l.points * 2);
  // grid [1, Q, K, 2] = 2 s − 1 at head 0's points, as the peer builds it.
  buffer grid(static_cast<std::size_t>(l.queries * l.points * 2));
  for (std::int64_t q = 0; q < l.queries; ++q)
    for (std::int64_t k = 0; k < l.points * 2; ++k)
      grid[static_cast<std::size_t>(q * l.points * 2 + k)] =
          2 * loc[static_cast<std::size_t>(q * heads * l.points * 2 + k)] - 1;
  buffer input = nchw;
  if (layout == channel_layout::channels_last)
    for (std::int64_t c = 0; c < l.dim; ++c)
      for (std::int64_t p = 0; p < l.height * l.width; ++p)
        input[static_cast<std::size_t>(p * l.dim + c)] = nchw[static_cast<std::size_t>(c * l.height * l.width + p)];
  buffer out(static_cast<std::size_t>(l.dim * l.queries * l.points));
  const feature_map_shape shape{1, l.dim, l.height, l.width};
  const grid_sample_options options{interpolation::bilinear, sampling_padding::zeros(), false, layout};
  for (auto _ : state) {
    grid_sample<float>(input, shape, grid, l.queries, l.points, out, options);
    benchmark::DoNotOptimize(out.data());
  }
  const auto bytes = (input.size() + grid.size() + out.size()) * sizeof(float);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.counters["threads"] = static_cast<double>(default_pool().size());
}

}  // namespace

void register_grid_sample(const std::string& dir) {
  for (int level = 0; level < 3; ++level)
    for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
      const std::string name = "BM_grid_sample/level:" + std::to_string(level) +
                               (layout == channel_layout::channels_first ? "/channels_first" : "/channels_last");
      benchmark::RegisterBenchmark(
          name.c_str(), [dir, level, layout](benchmark::State& s) { run_grid_sample(s, dir, level, layout); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
}

}  // namespace sphereocc::bench
