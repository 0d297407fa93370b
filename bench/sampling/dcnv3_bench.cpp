// DCNv3 at InternImage-T's four stages of a 2496 × 512 input: the core
// (sampling/dcnv3.hpp) and the whole module (model/dcnv3.hpp) on the runtime.
// Inputs, offsets, masks and the module's weights come from
// SPHEREOCC_BENCH_INPUTS, written by bench/peers/sampling_dcnv3.py (run by
// bench/sampling/run_dcnv3.sh), so the PyTorch peers run on the same data.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "inputs.hpp"
#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/model/dcnv3.hpp"
#include "sphereocc/runtime.hpp"
#include "sphereocc/sampling/dcnv3.hpp"

namespace sphereocc::bench {

namespace {

// A stage of InternImage-T at 2496 × 512: channels, groups, map size.
struct dcnv3_stage {
  std::int64_t channels, groups, height, width;
};
constexpr dcnv3_stage dcnv3_stages[] = {{64, 4, 128, 624}, {128, 8, 64, 312}, {256, 16, 32, 156}, {512, 32, 16, 78}};

void run_core(benchmark::State& state, const std::string& dir, int i, sampling_padding padding) {
  const auto& s = dcnv3_stages[i];
  const std::string name = "dcnv3_" + std::to_string(i);
  const std::int64_t pixels = s.height * s.width, gp = s.groups * 9;
  const auto input = load_input(dir, name + "_input", pixels * s.channels);
  const auto offset = load_input(dir, name + "_offset", pixels * gp * 2);
  const auto mask = load_input(dir, name + "_mask", pixels * gp);
  buffer out(input.size());
  dcnv3_params p;
  p.groups = s.groups;
  p.padding = padding;
  const feature_map_shape shape{1, s.channels, s.height, s.width};
  for (auto _ : state) {
    dcnv3_core<float>(input, shape, offset, mask, out, p);
    benchmark::DoNotOptimize(out.data());
  }
  const auto bytes = (input.size() + offset.size() + mask.size() + out.size()) * sizeof(float);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes));
  state.SetItemsProcessed(state.iterations() * pixels);
  state.counters["threads"] = static_cast<double>(default_pool().size());
}

// The module's weights (raw files named by their state_dict names) as a
// weight store.
rt::weight_store module_weights(const std::string& dir, int i, std::vector<buffer>& storage) {
  const auto& s = dcnv3_stages[i];
  const std::int64_t C = s.channels, G = s.groups;
  const std::vector<std::pair<std::string, sphereocc::shape>> shapes = {
      {"input_proj.weight", {C, C}},  {"input_proj.bias", {C}},       {"dw_conv.0.weight", {C, 1, 3, 3}},
      {"dw_conv.0.bias", {C}},        {"dw_conv.1.1.weight", {C}},    {"dw_conv.1.1.bias", {C}},
      {"offset.weight", {G * 18, C}}, {"offset.bias", {G * 18}},      {"mask.weight", {G * 9, C}},
      {"mask.bias", {G * 9}},         {"output_proj.weight", {C, C}}, {"output_proj.bias", {C}}};
  std::vector<io::tensor_view> views;
  for (const auto& [key, shape] : shapes) {
    storage.push_back(load_input(dir, "dcnv3m_" + std::to_string(i) + "_" + key, shape.numel()));
    views.push_back({key, sphereocc::dtype::f32, shape, std::as_bytes(std::span<const float>(storage.back())), ""});
  }
  return rt::weight_store(io::parse_safetensors(io::serialize_safetensors(views), "dcnv3 module " + std::to_string(i)));
}

void run_module(benchmark::State& state, const std::string& dir, int i) {
  const auto& s = dcnv3_stages[i];
  std::vector<buffer> storage;
  auto weights = module_weights(dir, i, storage);
  const rt::shape shape{1, s.height, s.width, s.channels};
  rt::tensor x = rt::tensor::empty(rt::dtype::f32, shape, "x");
  const auto input = load_input(dir, "dcnv3m_" + std::to_string(i) + "_input", shape.numel());
  std::copy(input.begin(), input.end(), x.data<float>());
  rt::graph g;
  model::dcnv3_module_config c;
  c.channels = s.channels;
  c.groups = s.groups;
  g.output(model::dcnv3_module(g, weights, g.input("x", rt::dtype::f32, shape), "", c), "out");
  rt::executor e(g);
  const std::map<std::string, rt::tensor> feed{{"x", x}};
  for (auto _ : state) {
    auto out = e.run(feed);
    benchmark::DoNotOptimize(out.at("out").raw());
  }
  state.SetItemsProcessed(state.iterations() * s.height * s.width);
  state.counters["threads"] = static_cast<double>(default_pool().size());
}

void register_dcnv3(const std::string& dir) {
  for (int i = 0; i < 4; ++i) {
    const std::string stage = "/stage:" + std::to_string(i + 1);
    benchmark::RegisterBenchmark(("BM_dcnv3" + stage).c_str(),
                                 [dir, i](benchmark::State& st) { run_core(st, dir, i, sampling_padding::zeros()); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_dcnv3_wrap" + stage).c_str(),
                                 [dir, i](benchmark::State& st) { run_core(st, dir, i, sampling_padding::wrap_x()); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark(("BM_dcnv3_module" + stage).c_str(),
                                 [dir, i](benchmark::State& st) { run_module(st, dir, i); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

}  // namespace sphereocc::bench

int main(int argc, char** argv) {
  const char* dir = std::getenv("SPHEREOCC_BENCH_INPUTS");
  if (!dir) {
    std::fprintf(stderr,
                 "SPHEREOCC_BENCH_INPUTS is not set: run bench/sampling/run_dcnv3.sh, which writes the inputs\n");
    return 2;
  }
  try {
    sphereocc::bench::register_dcnv3(dir);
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
