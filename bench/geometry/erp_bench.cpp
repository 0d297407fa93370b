// Projecting one 128-beam sweep (230,400 points) xyz → ERP (u, v, valid) at
// the Spheriverse network input size: the scalar template in a loop against
// the SIMD span entry point, on one and two threads.
#include <benchmark/benchmark.h>

#include <span>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/geometry/erp_batch.hpp"
#include "sweep.hpp"

namespace {

using namespace sphereocc;

struct fixture {
  bench::sweep points = bench::benchmark_sweep();
  std::vector<float> u = std::vector<float>(points.x.size()), v = u;
  std::vector<std::uint8_t> valid = std::vector<std::uint8_t>(points.x.size());
};

fixture& data() {
  static fixture f;
  return f;
}

template <class Kernel>
void run(benchmark::State& state, Kernel kernel) {
  auto& f = data();
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    pool.parallel_for(f.u.size(), [&](std::size_t begin, std::size_t end) { kernel(f, begin, end); });
    benchmark::DoNotOptimize(f.u.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * f.u.size()));
  state.counters["threads"] = static_cast<double>(state.range(0));
}

void BM_xyz_to_erp_scalar(benchmark::State& state) {
  const auto camera = erp_camera::spheriverse();
  run(state, [&](fixture& f, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const auto p = xyz_to_erp(camera, f.points.x[i], f.points.y[i], f.points.z[i]);
      f.u[i] = p.u;
      f.v[i] = p.v;
      f.valid[i] = p.valid;
    }
  });
}

void BM_xyz_to_erp_simd(benchmark::State& state) {
  const auto camera = erp_camera::spheriverse();
  run(state, [&](fixture& f, std::size_t begin, std::size_t end) {
    const auto n = end - begin;
    xyz_to_erp<float>(camera, std::span(f.points.x).subspan(begin, n), std::span(f.points.y).subspan(begin, n),
                      std::span(f.points.z).subspan(begin, n), std::span(f.u).subspan(begin, n),
                      std::span(f.v).subspan(begin, n), std::span(f.valid).subspan(begin, n));
  });
}

}  // namespace

BENCHMARK(BM_xyz_to_erp_scalar)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_xyz_to_erp_simd)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
