// The machine's memory bandwidth, measured like STREAM's triad
// (a = b + s · c over arrays far larger than the caches) on the same thread
// pool as the samplers, as the reference for their bytes/s.
#include <benchmark/benchmark.h>

#include <vector>

#include "inputs.hpp"
#include "sphereocc/core/thread_pool.hpp"

namespace sphereocc::bench {

namespace {

void stream_triad(benchmark::State& state) {
  constexpr std::size_t n = std::size_t{1} << 25;  // 128 MiB per array
  buffer a(n, 0.0f), b(n, 1.0f), c(n, 2.0f);
  auto& pool = default_pool();
  for (auto _ : state) {
    pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) a[i] = b[i] + 3.0f * c[i];
    });
    benchmark::DoNotOptimize(a.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * 3 * n * sizeof(float)));
  state.counters["threads"] = static_cast<double>(pool.size());
}

}  // namespace

void register_bandwidth() {
  benchmark::RegisterBenchmark("BM_stream_triad", stream_triad)->Unit(benchmark::kMillisecond)->UseRealTime();
}

}  // namespace sphereocc::bench
