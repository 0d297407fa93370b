// SphereOcc's whole forward pass from a weights file and an ERP image, as
// sphereocc-run does it, at 1 and 2 threads. Counters: time per stage (ms,
// mean over the iterations) and the process's peak resident memory (MiB).
//
//   bench_model_forward --weights=W.safetensors --image=pano.ppm [--precision=f32|bf16] [--profile] [benchmark flags]
//
// --precision=bf16 runs the network with bf16 products
// (model::options::precision) and adds, after the timing and the memory
// reading, what that costs against the float network: the logits' largest
// difference scaled by their largest magnitude (logits_error) and the share
// of voxels with the same label (labels_same_pct).
// --profile prints the runtime's per-node table (mean over the iterations)
// after each benchmark.
//
// bench/model/run.sh makes the weights and image with the PyTorch reference
// and runs its forward (tools/reference/bench_forward.py) in the same run.
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <string>

#include "sphereocc/io.hpp"
#include "sphereocc/model/sphereocc.hpp"

namespace {

using namespace sphereocc;

std::string weights_path, image_path;
bool print_profile = false;
auto precision = rt::kernels::precision::f32;

void BM_sphereocc_forward(benchmark::State& state) {
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  rt::weight_store weights(weights_path);
  model::network net(model::network::config_of(weights), weights, {.precision = precision}, pool);
  const auto im = image_path.ends_with(".png") ? io::read_png(image_path) : io::read_ppm(image_path);
  const rt::tensor input = net.preprocess(im.pixels, static_cast<std::int64_t>(im.width),
                                          static_cast<std::int64_t>(im.height), static_cast<std::int64_t>(im.channels));
  net.run(input);  // first touch of the arena
  net.executor().reset_profile();
  for (auto _ : state) benchmark::DoNotOptimize(net.run(input));
  std::map<std::string, double> stages;
  const auto& nodes = net.graph().nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto& p = net.executor().profile()[i];
    if (p.runs) stages[model::stage_of(nodes[i].name)] += p.seconds / static_cast<double>(p.runs);
  }
  for (const auto& [stage, seconds] : stages) state.counters[stage + "_ms"] = seconds * 1e3;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  state.counters["peak_rss_MiB"] = static_cast<double>(usage.ru_maxrss) / 1024.0;
  state.counters["threads"] = static_cast<double>(state.range(0));
  if (print_profile) std::printf("%s\n", net.executor().profile_table().c_str());
  if (precision == rt::kernels::precision::bf16) {
    const auto got = net.run(input);
    rt::weight_store float_weights(weights_path);
    model::network reference(net.configuration(), float_weights, {}, pool);
    const auto r = model::compare(reference.run(input), got);
    state.counters["logits_error"] = r.logits_error;
    state.counters["labels_same_pct"] = 100.0 * r.labels_same;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--weights=", 10) == 0) weights_path = argv[i] + 10;
    else if (std::strncmp(argv[i], "--image=", 8) == 0) image_path = argv[i] + 8;
    else if (std::strcmp(argv[i], "--profile") == 0) print_profile = true;
    else if (std::strcmp(argv[i], "--precision=bf16") == 0) precision = rt::kernels::precision::bf16;
    else if (std::strcmp(argv[i], "--precision=f32") == 0) precision = rt::kernels::precision::f32;
    else rest.push_back(argv[i]);
  }
  if (weights_path.empty() || image_path.empty()) {
    std::fprintf(stderr,
                 "usage: %s --weights=W.safetensors --image=pano.(png|ppm) [--precision=f32|bf16] [--profile] "
                 "[benchmark flags]\n",
                 argv[0]);
    return 2;
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RegisterBenchmark("BM_sphereocc_forward", BM_sphereocc_forward)
      ->Arg(2)
      ->Arg(1)
      ->UseRealTime()
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
