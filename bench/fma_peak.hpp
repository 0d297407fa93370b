// The machine's FMA peak, the reference every GFLOP/s figure is read
// against: independent FMA chains on every lane of the widest xsimd batch,
// on each of the pool's threads. Register it with an Arg per thread count:
//   BENCHMARK(sphereocc::bench::BM_fma_peak)->Arg(1)->Arg(2)->UseRealTime();
// GFLOP/s in the `GFLOPS` counter. BM_bf16_peak: the same with AVX-512
// BF16's vdpbf16ps (two multiply-adds per float lane), where the CPU has it.
#pragma once

#include <benchmark/benchmark.h>

#include <xsimd/xsimd.hpp>

#include "sphereocc/detail/bf16_gemm.hpp"
#include "sphereocc/runtime.hpp"

namespace sphereocc::bench {

inline void BM_fma_peak(benchmark::State& state) {
  using B = xsimd::batch<float>;
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  constexpr int chains = 12, steps = 1 << 20;  // ~2 ms a run: the pool's wake-up is noise
  for (auto _ : state) {
    pool.parallel_for(pool.size(), [&](std::size_t, std::size_t) {
      B acc[chains];
      for (int c = 0; c < chains; ++c) acc[c] = B(1.0f + static_cast<float>(c) * 1e-3f);
      const B a(0.999999f), b(1e-7f);
      for (int s = 0; s < steps; ++s)
        for (int c = 0; c < chains; ++c) acc[c] = xsimd::fma(acc[c], a, b);
      float sum = 0;
      for (int c = 0; c < chains; ++c) sum += xsimd::hadd(acc[c]);
      benchmark::DoNotOptimize(sum);
    });
  }
  const double flops = 2.0 * B::size * chains * steps * static_cast<double>(pool.size());
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(pool.size());
}

#if SPHEREOCC_BF16_KERNEL
SPHEREOCC_BF16_TARGET inline float bf16_chains(int steps) {
  constexpr int chains = 12;
  __m512 acc[chains];
  for (int c = 0; c < chains; ++c) acc[c] = _mm512_set1_ps(1.0f + static_cast<float>(c) * 1e-3f);
  const auto a = (__m512bh)_mm512_set1_epi32(0x3f803f80), b = (__m512bh)_mm512_set1_epi32(0x33d633d6);
  for (int s = 0; s < steps; ++s)
    for (int c = 0; c < chains; ++c) acc[c] = _mm512_dpbf16_ps(acc[c], a, b);
  float sum = 0;
  for (int c = 0; c < chains; ++c) sum += _mm512_reduce_add_ps(acc[c]);
  return sum;
}
#endif

inline void BM_bf16_peak(benchmark::State& state) {
#if SPHEREOCC_BF16_KERNEL
  if (!sphereocc::detail::bf16_supported()) {
    state.SkipWithError("no AVX-512 BF16 on this CPU");
    return;
  }
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  constexpr int chains = 12, steps = 1 << 20;
  for (auto _ : state)
    pool.parallel_for(pool.size(), [&](std::size_t, std::size_t) { benchmark::DoNotOptimize(bf16_chains(steps)); });
  const double flops = 4.0 * 16 * chains * steps * static_cast<double>(pool.size());
  state.counters["GFLOPS"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(pool.size());
#else
  state.SkipWithError("no bf16 kernel in this build");
#endif
}

}  // namespace sphereocc::bench
