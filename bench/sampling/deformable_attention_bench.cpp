// Multi-scale deformable attention on SphereOcc's three lifting levels, every
// query attended (the model attends the visible ones only).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "inputs.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"

namespace sphereocc::bench {

namespace {

struct attention_inputs {
  buffer value, loc, attn;
};

void run_attention(benchmark::State& state, const std::string& dir, int level, sampling_padding padding) {
  const auto& l = lifting_levels[level];
  const std::string prefix = "msda" + std::to_string(level);
  const attention_inputs in{load_input(dir, prefix + "_value", l.height * l.width * l.dim),
                            load_input(dir, prefix + "_loc", l.queries * heads * l.points * 2),
                            load_input(dir, prefix + "_attn", l.queries * heads * l.points)};
  buffer out(static_cast<std::size_t>(l.queries * l.dim));
  const std::vector<attention_level> levels = {{l.height, l.width, 0}};
  const deformable_attention_shape shape{1, l.queries, heads, l.dim / heads, l.points, l.height * l.width};
  for (auto _ : state) {
    multi_scale_deformable_attention<float>(in.value, levels, in.loc, in.attn, out, shape, padding);
    benchmark::DoNotOptimize(out.data());
  }
  const auto bytes = (in.value.size() + in.loc.size() + in.attn.size() + out.size()) * sizeof(float);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.SetItemsProcessed(state.iterations() * l.queries);
  state.counters["threads"] = static_cast<double>(default_pool().size());
}

}  // namespace

void register_deformable_attention(const std::string& dir) {
  for (int level = 0; level < 3; ++level) {
    benchmark::RegisterBenchmark(
        ("BM_msda/level:" + std::to_string(level)).c_str(),
        [dir, level](benchmark::State& s) { run_attention(s, dir, level, sampling_padding::zeros()); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(
        ("BM_msda_wrap/level:" + std::to_string(level)).c_str(),
        [dir, level](benchmark::State& s) { run_attention(s, dir, level, sampling_padding::wrap_x()); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace sphereocc::bench
