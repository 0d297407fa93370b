// DCNv2 on the ResNet-101 backbone's DCN shapes at 2496 × 512 (3 × 3, pad 1,
// offsets and masks from a 3 × 3 convolution, see the peer script).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "inputs.hpp"
#include "sphereocc/sampling/deformable_conv.hpp"

namespace sphereocc::bench {

namespace {

// [C, P] → [P, C]
buffer channels_last(const buffer& v, std::int64_t c, std::int64_t p) {
  buffer out(v.size());
  for (std::int64_t k = 0; k < c; ++k)
    for (std::int64_t i = 0; i < p; ++i)
      out[static_cast<std::size_t>(i * c + k)] = v[static_cast<std::size_t>(k * p + i)];
  return out;
}

// bf16: the product in bf16 (deformable_conv_params::bf16), where the CPU
// has AVX-512 BF16.
void run_dcn(benchmark::State& state, const std::string& dir, const dcn_stage& s, bool bf16) {
  if (bf16 && !detail::bf16_supported()) {
    state.SkipWithError("no AVX-512 BF16 on this CPU");
    return;
  }
  const std::string name = "dcn" + std::to_string(s.stage);
  const std::int64_t C = s.channels, pixels = s.height * s.width;
  const auto input = channels_last(load_input(dir, name + "_input", C * pixels), C, pixels);
  const auto offset = channels_last(load_input(dir, name + "_offset", 18 * pixels), 18, pixels);
  const auto mask = channels_last(load_input(dir, name + "_mask", 9 * pixels), 9, pixels);
  const auto oihw = load_input(dir, name + "_weight", C * C * 9);
  buffer weight(oihw.size()), out(static_cast<std::size_t>(pixels * C)), bias;
  weights_oihw_to_ohwi<float>(oihw, C, C, 3, 3, weight);
  const feature_map_shape shape{1, C, s.height, s.width};
  const deformable_conv_params params{.out_channels = C, .bf16 = bf16};
  buffer workspace(
      static_cast<std::size_t>(deformable_conv_workspace_size<float>(shape, params, default_pool().size())));
  for (auto _ : state) {
    deformable_conv2d<float>(input, shape, offset, mask, weight, bias, out, params, workspace);
    benchmark::DoNotOptimize(out.data());
  }
  const auto bytes = (input.size() + offset.size() + mask.size() + weight.size() + out.size()) * sizeof(float);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.counters["GFLOP/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * 2.0 * pixels * C * C * 9,
                                                 benchmark::Counter::kIsRate, benchmark::Counter::kIs1000);
  state.counters["threads"] = static_cast<double>(default_pool().size());
}

}  // namespace

void register_deformable_conv(const std::string& dir) {
  for (const auto& s : dcn_stages)
    for (const bool bf16 : {false, true})
      benchmark::RegisterBenchmark(((bf16 ? "BM_dcn_bf16/stage:" : "BM_dcn/stage:") + std::to_string(s.stage)).c_str(),
                                   [dir, s, bf16](benchmark::State& st) { run_dcn(st, dir, s, bf16); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
}

}  // namespace sphereocc::bench
