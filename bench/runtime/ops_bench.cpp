// The runtime's heavy ops at SphereOcc's shapes (docs/spec.md §4), each a one-op
// graph run by the executor, channels-last, on 1 and 2 threads; the 1×1
// convolutions and the linear layer also in bf16 (`_bf16`, where the CPU has
// AVX-512 BF16); plus the machine's FMA and bf16 peaks for reference. GFLOP/s in the `GFLOPS` counter, the
// bytes the op reads and writes (inputs, weights, output) per second in
// `GBps`.
#include <benchmark/benchmark.h>

#include <limits>
#include <random>

#include "../fma_peak.hpp"
#include "sphereocc/runtime.hpp"

namespace {

using namespace sphereocc;
using namespace sphereocc::rt;

tensor random_tensor(const shape& s, std::uint32_t seed) {
  tensor t = tensor::empty(dtype::f32, s);
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, 1.0f);
  for (auto& v : t.values<float>()) v = d(rng);
  return t;
}

struct one_op {
  graph g;
  tensor x;
};

void run(benchmark::State& state, one_op& op, kernels::precision pr = kernels::precision::f32) {
  if (pr == kernels::precision::bf16 && !kernels::bf16_supported()) {
    state.SkipWithError("no AVX-512 BF16 on this CPU");
    return;
  }
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  executor e(op.g, pool, std::numeric_limits<std::uint64_t>::max(), pr);
  std::map<std::string, tensor> in{{"x", op.x}};
  e.run(in);  // first touch of the arena
  e.reset_profile();
  for (auto _ : state) benchmark::DoNotOptimize(e.run(in));
  std::int64_t flops = 0, bytes = 0;
  for (const auto& p : e.profile()) flops += p.flops, bytes += p.bytes;
  state.counters["GFLOPS"] =
      benchmark::Counter(static_cast<double>(flops) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GBps"] =
      benchmark::Counter(static_cast<double>(bytes) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

void BM_conv3d(benchmark::State& state, std::int64_t c_in, std::int64_t c_out, std::int64_t d0, std::int64_t d1,
               std::int64_t d2) {
  one_op op;
  op.x = random_tensor({1, d0, d1, d2, c_in}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  const node_id w = op.g.constant(random_tensor({3, 3, 3, c_in, c_out}, 2));
  op.g.output(op.g.conv(x, w, no_node, {{}, {1, 1, 1}, {}, 1}, "conv3d"), "y");
  run(state, op);
}

void BM_conv_transpose3d(benchmark::State& state, std::int64_t c, std::int64_t d0, std::int64_t d1, std::int64_t d2) {
  one_op op;
  op.x = random_tensor({1, d0, d1, d2, c}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  op.g.output(op.g.conv_transpose3d(x, op.g.constant(random_tensor({c, 2, 2, 2, c}, 2)), no_node, "deconv"), "y");
  run(state, op);
}

void BM_conv2d(benchmark::State& state, std::int64_t c, std::int64_t h, std::int64_t w) {
  one_op op;
  op.x = random_tensor({1, h, w, c}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  op.g.output(op.g.conv(x, op.g.constant(random_tensor({3, 3, c, c}, 2)), op.g.constant(random_tensor({c}, 3)),
                        {{1, 1}, {1, 1}, {1, 1}, 1}, "conv2d"),
              "y");
  run(state, op);
}

// The same convolution run direct (kernels::conv on its packed weight), as
// the executor runs 3×3 convolutions too narrow for Winograd: the
// comparison of the "Winograd" table in bench/README.md.
template <std::size_t R>
void conv_direct(benchmark::State& state, const kernels::conv_problem<R>& p) {
  std::vector<std::int64_t> in{p.batch};
  in.insert(in.end(), p.in.begin(), p.in.end());
  in.push_back(p.c_in);
  const tensor x = random_tensor(shape(in), 1);
  const tensor weight = random_tensor(shape{p.taps(), p.c_in, p.c_out}, 2);
  std::vector<float> packed(static_cast<std::size_t>(kernels::conv_weight_layout(p).floats()));
  std::vector<float> y(static_cast<std::size_t>(p.out_pixels() * p.c_out));
  const auto pw = kernels::pack_conv_weights(p, weight.data<float>(), packed.data());
  thread_pool pool(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    kernels::conv(p, x.data<float>(), pw, nullptr, y.data(), pool);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["GFLOPS"] =
      benchmark::Counter(2e-9 * static_cast<double>(p.out_pixels() * p.taps() * p.c_in * p.c_out),
                         benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}

void BM_conv2d_direct(benchmark::State& state, std::int64_t c, std::int64_t h, std::int64_t w) {
  kernels::conv_problem<2> p;
  p.in = {h, w};
  p.kernel = {3, 3};
  p.stride = p.padding = p.dilation = {1, 1};
  p.c_in = p.c_out = c;
  conv_direct(state, p);
}

void BM_conv3d_direct(benchmark::State& state, std::int64_t c_in, std::int64_t c_out, std::int64_t d0, std::int64_t d1,
                      std::int64_t d2) {
  kernels::conv_problem<3> p;
  p.in = {d0, d1, d2};
  p.kernel = {3, 3, 3};
  p.stride = p.padding = p.dilation = {1, 1, 1};
  p.c_in = c_in;
  p.c_out = c_out;
  conv_direct(state, p);
}

void BM_linear(benchmark::State& state, std::int64_t rows, std::int64_t k, std::int64_t n,
               kernels::precision pr = kernels::precision::f32) {
  one_op op;
  op.x = random_tensor({rows, k}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  op.g.output(op.g.linear(x, op.g.constant(random_tensor({k, n}, 2)), op.g.constant(random_tensor({n}, 3)), "fc"), "y");
  run(state, op, pr);
}

// A bottleneck's 1×1 convolution (ResNet's most multiply-adds).
void BM_conv1x1(benchmark::State& state, std::int64_t c_in, std::int64_t c_out, std::int64_t h, std::int64_t w,
                kernels::precision pr = kernels::precision::f32) {
  one_op op;
  op.x = random_tensor({1, h, w, c_in}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  op.g.output(op.g.conv(x, op.g.constant(random_tensor({1, 1, c_in, c_out}, 2)),
                        op.g.constant(random_tensor({c_out}, 3)), {{1, 1}, {0, 0}, {1, 1}, 1}, "conv1x1"),
              "y");
  run(state, op, pr);
}

void BM_layer_norm(benchmark::State& state, std::int64_t rows, std::int64_t c) {
  one_op op;
  op.x = random_tensor({rows, c}, 1);
  const node_id x = op.g.input("x", dtype::f32, op.x.shape());
  op.g.output(
      op.g.layer_norm(x, op.g.constant(random_tensor({c}, 2)), op.g.constant(random_tensor({c}, 3)), 1e-5f, "ln"), "y");
  run(state, op);
}

}  // namespace

using sphereocc::bench::BM_bf16_peak;
using sphereocc::bench::BM_fma_peak;
BENCHMARK(BM_fma_peak)->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(BM_bf16_peak)->Arg(1)->Arg(2)->UseRealTime();
// 3×3×3 convolutions, Winograd through the executor and direct: the
// lifting encoders' levels, the decoder's 64 → 32 and the demo's (16 base
// channels) narrow decoder convs.
#define SPHEREOCC_CONV3D_SHAPE(name, ci, co, d0, d1, d2)        \
  BENCHMARK_CAPTURE(BM_conv3d, name, ci, co, d0, d1, d2)        \
      ->Arg(1)                                                  \
      ->Arg(2)                                                  \
      ->UseRealTime()                                           \
      ->Unit(benchmark::kMillisecond);                          \
  BENCHMARK_CAPTURE(BM_conv3d_direct, name, ci, co, d0, d1, d2) \
      ->Arg(1)                                                  \
      ->Arg(2)                                                  \
      ->UseRealTime()                                           \
      ->Unit(benchmark::kMillisecond)
SPHEREOCC_CONV3D_SHAPE(enc_l0_64ch_100x100x8, 64, 64, 100, 100, 8);
SPHEREOCC_CONV3D_SHAPE(enc_l1_128ch_50x50x4, 128, 128, 50, 50, 4);
SPHEREOCC_CONV3D_SHAPE(enc_l2_256ch_25x25x2, 256, 256, 25, 25, 2);
SPHEREOCC_CONV3D_SHAPE(dec_64to32_200x200x16, 64, 32, 200, 200, 16);
SPHEREOCC_CONV3D_SHAPE(demo_dec_16ch_200x200x16, 16, 16, 200, 200, 16);
SPHEREOCC_CONV3D_SHAPE(demo_dec_32to16_200x200x16, 32, 16, 200, 200, 16);
BENCHMARK_CAPTURE(BM_conv_transpose3d, dec_64ch_100x100x8, 64, 100, 100, 8)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// 3×3 stride-1 convolutions, Winograd through the executor and direct: the
// FPN's output convs at strides 8, 16 and 32 of 2496 × 512, ResNet's stages
// 1 and 2, the demo's (1248 × 256, 16 base channels) stage 2 and FPN.
#define SPHEREOCC_CONV2D_SHAPE(name, c, h, w)                                                                \
  BENCHMARK_CAPTURE(BM_conv2d, name, c, h, w)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(BM_conv2d_direct, name, c, h, w)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)
SPHEREOCC_CONV2D_SHAPE(fpn_512ch_64x312, 512, 64, 312);
SPHEREOCC_CONV2D_SHAPE(fpn_512ch_32x156, 512, 32, 156);
SPHEREOCC_CONV2D_SHAPE(fpn_512ch_16x78, 512, 16, 78);
SPHEREOCC_CONV2D_SHAPE(resnet_s1_64ch_128x624, 64, 128, 624);
SPHEREOCC_CONV2D_SHAPE(resnet_s2_128ch_64x312, 128, 64, 312);
SPHEREOCC_CONV2D_SHAPE(demo_s2_32ch_32x156, 32, 32, 156);
SPHEREOCC_CONV2D_SHAPE(demo_fpn_64ch_32x156, 64, 32, 156);
#define SPHEREOCC_BF16_SHAPE(bm, name, ...)                                                               \
  BENCHMARK_CAPTURE(bm, name, __VA_ARGS__)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond); \
  BENCHMARK_CAPTURE(bm, name##_bf16, __VA_ARGS__, kernels::precision::bf16)                               \
      ->Arg(1)                                                                                            \
      ->Arg(2)                                                                                            \
      ->UseRealTime()                                                                                     \
      ->Unit(benchmark::kMillisecond)
SPHEREOCC_BF16_SHAPE(BM_linear, lift_80000x64, 80000, 64, 64);
SPHEREOCC_BF16_SHAPE(BM_conv1x1, resnet_s1_256to64_128x624, 256, 64, 128, 624);
SPHEREOCC_BF16_SHAPE(BM_conv1x1, resnet_s1_64to256_128x624, 64, 256, 128, 624);
SPHEREOCC_BF16_SHAPE(BM_conv1x1, resnet_s3_1024to256_32x156, 1024, 256, 32, 156);
BENCHMARK_CAPTURE(BM_layer_norm, lift_80000x64, 80000, 64)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
