// A micro-benchmark of your own: Google Benchmark timing one of the library's
// kernels, multi-scale deformable attention, at a shape chosen on the command
// line, on 1 and 2 threads, with the machine's FMA peak measured beside it.
//
//   my_kernel_bench [--queries=N] [--map=HxW] [--heads=M] [--dim=D] [--points=P] [--benchmark_...]
//
// Defaults: SphereOcc's level-0 lifting (100 × 100 × 8 queries on the 64 × 312
// map of a 2496 × 512 image, 8 heads of 8 channels, 2 points). GFLOP/s count
// the bilinear blend, 2 flops per channel per tap, 4 taps per sample.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <sphereocc/sampling.hpp>

#include "fma_peak.hpp"  // bench/fma_peak.hpp: the FMA peak every figure is read against

namespace so = sphereocc;

namespace {
struct problem {
  std::int64_t queries = 80000, height = 64, width = 312, heads = 8, dim = 8, points = 2;
  double flops() const { return 2.0 * 4 * static_cast<double>(queries * heads * points * dim); }
};

void BM_deformable_attention(benchmark::State& state, const problem& p) {
  const so::deformable_attention_shape shape{1, p.queries, p.heads, p.dim, p.points, p.height * p.width};
  const so::attention_level level[] = {{p.height, p.width, 0}};
  std::mt19937 rng(7);  // inputs from a fixed seed: locations uniform in [0, 1]², weights in [0, 1)
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  auto random = [&](std::int64_t n) {
    std::vector<float> v(static_cast<std::size_t>(n));
    for (auto& x : v) x = unit(rng);
    return v;
  };
  const auto value = random(p.height * p.width * p.heads * p.dim);
  const auto locations = random(p.queries * p.heads * p.points * 2), weights = random(p.queries * p.heads * p.points);
  std::vector<float> out(static_cast<std::size_t>(p.queries * p.heads * p.dim));
  so::thread_pool pool(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    so::multi_scale_deformable_attention<float>(value, level, locations, weights, out, shape,
                                                so::sampling_padding::wrap_x(), pool);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["GFLOPS"] = benchmark::Counter(p.flops() * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["flops_per_run"] = p.flops();
  state.counters["threads"] = static_cast<double>(state.range(0));
}

// The console table as usual, then each kernel run as a share of the peak
// measured on as many threads.
class peak_reporter : public benchmark::ConsoleReporter {
 public:
  peak_reporter() : ConsoleReporter(OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
      (r.run_name.function_name.find("fma_peak") != std::string::npos ? peak_ : kernel_)[r.counters.at("threads")] =
          r.counters.at("GFLOPS");
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    for (const auto& [threads, gflops] : kernel_) {
      if (!peak_.count(threads)) continue;
      char line[128];
      std::snprintf(line, sizeof line, "%g threads: %.3f GFLOP/s = %.2f %% of the FMA peak %.3f GFLOP/s\n", threads,
                    gflops, 100 * gflops / peak_[threads], peak_[threads]);
      GetOutputStream() << line;
    }
  }

 private:
  std::map<double, double> kernel_, peak_;
};
}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);  // takes out the --benchmark_... flags
  problem p;
  const std::map<std::string, std::int64_t*> sizes{
      {"--queries", &p.queries}, {"--heads", &p.heads}, {"--dim", &p.dim}, {"--points", &p.points}};
  for (int i = 1; i < argc; ++i) {  // --key=N, or --map=HxW
    const std::string a = argv[i], key = a.substr(0, a.find('='));
    const char* v = argv[i] + std::min(a.size(), key.size() + 1);
    char* end = nullptr;
    const long long n = std::strtoll(v, &end, 10);
    bool ok = end != v && n > 0;
    if (ok && key == "--map" && *end == 'x') {
      p.height = n;
      p.width = std::strtoll(end + 1, &end, 10);
      ok = p.width > 0 && *end == '\0';
    } else {
      ok = ok && *end == '\0' && sizes.count(key);
      if (ok) *sizes.at(key) = n;
    }
    if (!ok) {
      std::fprintf(stderr,
                   "my_kernel_bench: bad argument %s\nusage: my_kernel_bench [--queries=N] [--map=HxW] "
                   "[--heads=M] [--dim=D] [--points=P] [--benchmark_...]\n",
                   argv[i]);
      return 2;
    }
  }
  const std::string name = "BM_deformable_attention/q" + std::to_string(p.queries) + "_" + std::to_string(p.height) +
                           "x" + std::to_string(p.width) + "_m" + std::to_string(p.heads) + "_d" +
                           std::to_string(p.dim) + "_p" + std::to_string(p.points);
  benchmark::RegisterBenchmark(name.c_str(), BM_deformable_attention, p)->Arg(1)->Arg(2)->UseRealTime();
  benchmark::RegisterBenchmark("BM_fma_peak", so::bench::BM_fma_peak)->Arg(1)->Arg(2)->UseRealTime();
  peak_reporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
