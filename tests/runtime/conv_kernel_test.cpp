// The packed-panel convolution kernels (runtime/kernels/conv.hpp) against a
// naive loop in double, on shapes chosen to hit every edge of the tiling:
// output channels that fill no panel or leave a tail, pixel counts that leave
// a partial register tile, depth chunks that split a tap's channels (C_in/g >
// 256) or group several taps, groups, stride 2, dilation, padding wider than
// the kernel's reach, and inputs of 1 pixel; and Winograd F(4×4, 3×3)
// (runtime/kernels/winograd.hpp) at the network's 3×3 layer shapes and at
// the edges of its tiles. Built twice: with SIMD and with SPHEREOCC_NO_SIMD
// (the scalar fallback), each against the same oracle. Where the CPU has
// AVX-512 BF16, every direct product also runs in bf16 against the same
// definition on bf16-rounded operands, and to_bf16 is checked against the
// nearest bf16 found by search.
#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "sphereocc/runtime/kernels/conv.hpp"
#include "sphereocc/runtime/kernels/winograd.hpp"

using namespace sphereocc;
using namespace sphereocc::rt::kernels;

namespace {

constexpr std::uint32_t seed = 20261216;

std::vector<float> random_values(std::size_t n, std::mt19937& rng) {
  std::normal_distribution<float> d(0.0f, 1.0f);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// The precisions this CPU runs: float, and bf16 where it has the instructions.
std::vector<precision> precisions() {
  if (bf16_supported()) return {precision::f32, precision::bf16};
  WARN("no AVX-512 BF16 here: the bf16 kernels are not tested");
  return {precision::f32};
}

// v, or v with every element rounded to bf16 where layout l multiplies in
// bf16 (asked for bf16, with segments of at least bf16_min_segment).
std::vector<float> operands(std::vector<float> v, const packed_weights& l) {
  if (l.bf16())
    for (auto& x : v) x = sphereocc::detail::from_bf16(sphereocc::detail::to_bf16(x));
  return v;
}

// max |got − want| / max(1, max |want|).
double scaled_error(const std::vector<float>& got, const std::vector<double>& want) {
  REQUIRE(got.size() == want.size());
  double scale = 1, worst = 0;
  for (double w : want) scale = std::max(scale, std::abs(w));
  for (std::size_t i = 0; i < want.size(); ++i) worst = std::max(worst, std::abs(got[i] - want[i]));
  return worst / scale;
}

// The convolution by its definition (layouts of conv.hpp), in double.
template <std::size_t R>
std::vector<double> naive_conv(const conv_problem<R>& p, const std::vector<float>& x, const std::vector<float>& w,
                               const std::vector<float>& bias) {
  const auto o = p.out();
  const std::int64_t cig = p.c_in / p.groups, cog = p.c_out / p.groups, taps = p.taps();
  std::vector<double> y(static_cast<std::size_t>(p.out_pixels() * p.c_out));
  for (std::int64_t pix = 0; pix < p.out_pixels(); ++pix) {
    std::array<std::int64_t, R> at{};
    std::int64_t rest = pix;
    for (std::size_t d = R; d-- > 0;) {
      at[d] = rest % o[d];
      rest /= o[d];
    }
    const std::int64_t n = rest;
    for (std::int64_t co = 0; co < p.c_out; ++co) {
      const std::int64_t g = co / cog;
      double sum = bias.empty() ? 0.0 : bias[static_cast<std::size_t>(co)];
      for (std::int64_t t = 0; t < taps; ++t) {
        std::int64_t k = t, offset = n, inside = 1;
        std::array<std::int64_t, R> kd{};
        for (std::size_t d = R; d-- > 0;) {
          kd[d] = k % p.kernel[d];
          k /= p.kernel[d];
        }
        for (std::size_t d = 0; d < R; ++d) {
          const std::int64_t id = at[d] * p.stride[d] - p.padding[d] + kd[d] * p.dilation[d];
          inside &= id >= 0 && id < p.in[d];
          offset = offset * p.in[d] + id;
        }
        if (!inside) continue;
        for (std::int64_t c = 0; c < cig; ++c)
          sum += static_cast<double>(x[static_cast<std::size_t>(offset * p.c_in + g * cig + c)]) *
                 w[static_cast<std::size_t>((t * cig + c) * p.c_out + co)];
      }
      y[static_cast<std::size_t>(pix * p.c_out + co)] = sum;
    }
  }
  return y;
}

// Runs p direct (in precision pr), or as Winograd when `winograd`, on 1 and
// 2 threads against naive_conv of the operands pr multiplies: scaled error
// within the bound, both runs bit-identical. With `fused`, the epilogue adds
// a random residual and applies ReLU, and the definition does the same.
template <std::size_t R>
void check_conv(const conv_problem<R>& p, bool with_bias, std::mt19937& rng, bool winograd = false,
                precision pr = precision::f32, bool fused = false) {
  p.validate("test");
  const auto x = random_values(static_cast<std::size_t>(p.batch * p.c_in *
                                                        [&] {
                                                          std::int64_t s = 1;
                                                          for (auto v : p.in) s *= v;
                                                          return s;
                                                        }()),
                               rng);
  const auto w = random_values(static_cast<std::size_t>(p.taps() * (p.c_in / p.groups) * p.c_out), rng);
  const auto bias = with_bias ? random_values(static_cast<std::size_t>(p.c_out), rng) : std::vector<float>{};
  const auto layout = winograd ? winograd_weight_layout(p) : conv_weight_layout(p, pr);
  CHECK(layout.bf16() == (!winograd && pr == precision::bf16 && p.c_in / p.groups >= bf16_min_segment));
  std::vector<float> packed(static_cast<std::size_t>(layout.floats()));
  const packed_weights pw =
      winograd ? pack_winograd_weights(p, w.data(), packed.data()) : pack_conv_weights(p, w.data(), packed.data(), pr);
  auto want = naive_conv(p, operands(x, layout), operands(w, layout), bias);
  const auto residual = fused ? random_values(want.size(), rng) : std::vector<float>{};
  for (std::size_t i = 0; fused && i < want.size(); ++i) want[i] = std::max(0.0, want[i] + residual[i]);
  const epilogue ep{fused ? residual.data() : nullptr, fused};
  std::vector<float> first;
  for (std::size_t threads : {1u, 2u}) {
    thread_pool pool(threads);
    std::vector<float> y(want.size(), NAN);
    const float* b = with_bias ? bias.data() : nullptr;
    std::vector<float> scratch(winograd ? threads * static_cast<std::size_t>(winograd_scratch_floats(p)) : 0);
    if (winograd) winograd_conv(p, x.data(), pw, b, y.data(), scratch, pool, ep);
    else conv(p, x.data(), pw, b, y.data(), pool, ep);
    INFO(threads << " threads"
                 << (winograd        ? ", Winograd"
                     : layout.bf16() ? ", bf16"
                                     : "")
                 << (fused ? ", residual and ReLU" : ""));
    CHECK(scaled_error(y, want) <= (winograd ? winograd_error_bound : 1e-5));
    if (threads == 1) first = y;
    else CHECK(std::memcmp(first.data(), y.data(), y.size() * sizeof(float)) == 0);
  }
}

}  // namespace

TEST_CASE("conv2d kernel matches the definition at every tiling edge", "[runtime][kernels]") {
  std::mt19937 rng(seed);
  // batch, {H, W}, {kH, kW}, stride, padding, dilation, C_in, C_out, groups
  struct shape2 {
    std::int64_t batch, h, w, kh, kw, stride, pad, dil, c_in, c_out, groups;
  };
  const shape2 shapes[] = {
      {1, 7, 9, 3, 3, 1, 1, 1, 5, 1, 1},     // one output channel, rows not a multiple of the tile
      {2, 6, 5, 3, 3, 2, 1, 1, 8, 33, 1},    // a panel and a 1-column tail, stride 2, batch 2
      {1, 5, 6, 3, 3, 1, 2, 2, 6, 64, 1},    // dilation 2, two full panels
      {1, 9, 8, 3, 3, 1, 1, 1, 300, 40, 1},  // C_in > 256: a tap's channels split into two chunks
      {1, 6, 7, 3, 3, 2, 1, 1, 33, 45, 3},   // groups of 11 → 15, stride 2
      {1, 11, 13, 7, 7, 2, 3, 1, 3, 19, 1},  // the stem's shape: 3 channels per tap, many taps per chunk
      {1, 4, 5, 1, 1, 1, 0, 1, 70, 300, 1},  // 1×1, more than 8 panels (two panel blocks)
      {1, 1, 1, 3, 3, 1, 1, 1, 4, 5, 1},     // one pixel: every tap but the centre in the padding
      {1, 3, 4, 3, 3, 1, 4, 1, 2, 3, 1},     // padding wider than the reach: rows of only zeros
      {1, 5, 5, 2, 3, 1, 0, 1, 128, 37, 1},  // taps × C_in = 768: three whole-tap chunks
  };
  for (const auto& s : shapes) {
    conv_problem<2> p;
    p.batch = s.batch;
    p.in = {s.h, s.w};
    p.kernel = {s.kh, s.kw};
    p.stride = {s.stride, s.stride};
    p.padding = {s.pad, s.pad};
    p.dilation = {s.dil, s.dil};
    p.c_in = s.c_in;
    p.c_out = s.c_out;
    p.groups = s.groups;
    for (const auto pr : precisions())
      for (bool bias : {false, true}) {
        INFO("seed " << seed << ", " << s.batch << "x" << s.h << "x" << s.w << " k" << s.kh << "x" << s.kw << " s"
                     << s.stride << " p" << s.pad << " d" << s.dil << " " << s.c_in << "->" << s.c_out << " g"
                     << s.groups << (bias ? " bias" : ""));
        check_conv(p, bias, rng, false, pr);
      }
  }
}

TEST_CASE("conv3d kernel matches the definition", "[runtime][kernels]") {
  std::mt19937 rng(seed + 1);
  conv_problem<3> p;
  p.in = {3, 5, 7};
  p.kernel = {3, 3, 3};
  p.stride = {1, 2, 1};
  p.padding = {1, 1, 1};
  p.dilation = {1, 1, 2};
  p.c_in = 21;  // odd: in bf16 every tap's channels end in a padded pair
  p.c_out = 37;
  INFO("seed " << seed + 1);
  for (const auto pr : precisions()) check_conv(p, true, rng, false, pr);
}

TEST_CASE("conv-transpose3d k2 s2 kernel matches the definition", "[runtime][kernels]") {
  std::mt19937 rng(seed + 2);
  for (const auto pr : precisions())
    for (auto [c_in, c_out] : {std::pair<std::int64_t, std::int64_t>{70, 37}, {5, 64}, {301, 3}}) {
      const std::array<std::int64_t, 3> in{2, 3, 5};
      const std::int64_t voxels = in[0] * in[1] * in[2];
      const auto x_in = random_values(static_cast<std::size_t>(voxels * c_in), rng);
      const auto w_in = random_values(static_cast<std::size_t>(c_in * 8 * c_out), rng);
      const auto layout = conv_transpose_weight_layout(c_in, c_out, pr);
      const auto x = operands(x_in, layout), w = operands(w_in, layout);
      const auto bias = random_values(static_cast<std::size_t>(c_out), rng);
      std::vector<double> want(static_cast<std::size_t>(8 * voxels * c_out));
      for (std::int64_t i = 0; i < 2 * in[0]; ++i)
        for (std::int64_t j = 0; j < 2 * in[1]; ++j)
          for (std::int64_t k = 0; k < 2 * in[2]; ++k)
            for (std::int64_t co = 0; co < c_out; ++co) {
              const std::int64_t v = (i / 2 * in[1] + j / 2) * in[2] + k / 2, tap = (i % 2 * 2 + j % 2) * 2 + k % 2;
              double sum = bias[static_cast<std::size_t>(co)];
              for (std::int64_t ci = 0; ci < c_in; ++ci)
                sum += static_cast<double>(x[static_cast<std::size_t>(v * c_in + ci)]) *
                       w[static_cast<std::size_t>((ci * 8 + tap) * c_out + co)];
              want[static_cast<std::size_t>(((i * 2 * in[1] + j) * 2 * in[2] + k) * c_out + co)] = sum;
            }
      std::vector<float> packed(static_cast<std::size_t>(layout.floats()));
      const auto pw = pack_conv_transpose_weights(c_in, c_out, w_in.data(), packed.data(), pr);
      std::vector<float> y(want.size(), NAN);
      conv_transpose3d_k2s2(1, in, c_in, c_out, x_in.data(), pw, bias.data(), y.data(), default_pool());
      INFO("seed " << seed + 2 << ", " << c_in << " -> " << c_out << (layout.bf16() ? ", bf16" : ""));
      CHECK(scaled_error(y, want) <= 1e-5);
    }
}

TEST_CASE("linear kernel matches the definition; empty shapes write what they should", "[runtime][kernels]") {
  std::mt19937 rng(seed + 3);
  for (const auto pr : precisions())
    for (auto [rows, k, n] :
         {std::tuple<std::int64_t, std::int64_t, std::int64_t>{100, 300, 45}, {13, 1, 1}, {7, 0, 5}, {0, 4, 3}}) {
      const auto x_in = random_values(static_cast<std::size_t>(rows * k), rng);
      const auto w_in = random_values(static_cast<std::size_t>(k * n), rng);
      const auto layout = weight_layout(1, k, n, k, pr);
      const auto x = operands(x_in, layout), w = operands(w_in, layout);
      const auto bias = random_values(static_cast<std::size_t>(n), rng);
      std::vector<double> want(static_cast<std::size_t>(rows * n));
      for (std::int64_t r = 0; r < rows; ++r)
        for (std::int64_t j = 0; j < n; ++j) {
          double sum = bias[static_cast<std::size_t>(j)];
          for (std::int64_t i = 0; i < k; ++i)
            sum += static_cast<double>(x[static_cast<std::size_t>(r * k + i)]) * w[static_cast<std::size_t>(i * n + j)];
          want[static_cast<std::size_t>(r * n + j)] = sum;
        }
      std::vector<float> packed(static_cast<std::size_t>(layout.floats()));
      const auto pw = pack_weights(w_in.data(), 0, n, layout, packed.data());
      std::vector<float> y(want.size(), NAN);
      linear(rows, k, n, x_in.data(), pw, bias.data(), y.data(), default_pool());
      INFO("seed " << seed + 3 << ", " << rows << " x " << k << " -> " << n << (layout.bf16() ? ", bf16" : ""));
      CHECK(scaled_error(y, want) <= 1e-5);  // K = 0: the bias alone
    }
}

TEST_CASE("the epilogue adds the residual and applies ReLU in the write-back", "[runtime][kernels]") {
  std::mt19937 rng(seed + 5);
  conv_problem<2> p;
  p.in = {9, 8};
  p.kernel = {1, 1};
  p.stride = p.dilation = {1, 1};
  p.padding = {0, 0};
  p.c_in = 300;  // two depth chunks: the epilogue must wait for the last
  p.c_out = 45;
  for (const auto pr : precisions()) check_conv(p, true, rng, false, pr, true);
  p.kernel = {3, 3};
  p.stride = {2, 2};
  p.padding = {1, 1};
  p.c_in = 33;
  check_conv(p, false, rng, false, precision::f32, true);
  p.stride = {1, 1};
  p.c_in = 40;
  p.c_out = 37;
  check_conv(p, true, rng, true, precision::f32, true);  // Winograd's output transform
  conv_problem<3> q;
  q.in = {3, 9, 6};
  q.kernel = {3, 3, 3};
  q.stride = q.padding = q.dilation = {1, 1, 1};
  q.c_in = q.c_out = 16;
  check_conv(q, true, rng, true, precision::f32, true);
}

TEST_CASE("to_bf16 rounds to the nearest bf16, ties to even", "[runtime][kernels]") {
  using sphereocc::detail::from_bf16;
  using sphereocc::detail::to_bf16;
  std::mt19937 rng(seed + 4);
  std::uniform_int_distribution<std::uint32_t> bits;
  std::vector<float> values{0.0f, -0.0f, 1.0f, -1.5f, 1e-40f, 3.0e38f, 3.4e38f, INFINITY, -INFINITY};
  for (int i = 0; i < 200000; ++i) values.push_back(std::bit_cast<float>(bits(rng)));
  // Ties: halfway between two bf16 neighbours, with an even and an odd low bit.
  values.push_back(std::bit_cast<float>(0x3f808000u));
  values.push_back(std::bit_cast<float>(0x3f818000u));
  for (const float f : values) {
    const std::uint16_t got = to_bf16(f);
    INFO("float bits " << std::bit_cast<std::uint32_t>(f));
    if (std::isnan(f) || std::isinf(f)) {
      CHECK((std::isnan(f) ? std::isnan(from_bf16(got)) : from_bf16(got) == f));
      continue;
    }
    // The two bf16 either side of f (by truncation and its successor in
    // magnitude), and the nearest of them in exact (long double) arithmetic;
    // past the largest finite bf16, f rounds to the infinity of its sign
    // when it is at least halfway to 2^128.
    const auto down = static_cast<std::uint16_t>(std::bit_cast<std::uint32_t>(f) >> 16);
    const auto up = static_cast<std::uint16_t>(down + 1);
    const long double x = f, d = std::abs(x - from_bf16(down));
    const long double u =
        (down & 0x7fffu) == 0x7f7fu ? std::abs(std::ldexp(1.0L, 128) - std::abs(x)) : std::abs(from_bf16(up) - x);
    const std::uint16_t want = d < u ? down : u < d ? up : (down & 1u) ? up : down;
    CHECK(got == want);
  }
}

TEST_CASE("NaN and Inf propagate through the convolution", "[runtime][kernels]") {
  conv_problem<2> p;
  p.in = {4, 4};
  p.kernel = {3, 3};
  p.stride = {1, 1};
  p.padding = {1, 1};
  p.dilation = {1, 1};
  p.c_in = 16;  // wide enough for bf16 (bf16_min_segment)
  p.c_out = 3;
  for (const auto pr : precisions()) {
    std::vector<float> x(16 * 16, 1.0f), w(9 * 16 * 3, 0.5f),
        packed(static_cast<std::size_t>(conv_weight_layout(p, pr).floats()));
    x[0] = NAN;                      // pixel (0, 0), channel 0
    x[16 * (3 * 4 + 3)] = INFINITY;  // pixel (3, 3), channel 0
    const auto pw = pack_conv_weights(p, w.data(), packed.data(), pr);
    std::vector<float> y(48);
    conv(p, x.data(), pw, nullptr, y.data(), default_pool());
    for (std::int64_t i = 0; i < 4; ++i)
      for (std::int64_t j = 0; j < 4; ++j) {
        const bool nan = i <= 1 && j <= 1, inf = i >= 2 && j >= 2;
        for (std::int64_t c = 0; c < 3; ++c) {
          const float v = y[static_cast<std::size_t>((i * 4 + j) * 3 + c)];
          INFO("pixel " << i << ", " << j << (pr == precision::bf16 ? ", bf16" : ""));
          CHECK(std::isnan(v) == nan);
          CHECK(std::isinf(v) == inf);
          if (!nan && !inf) CHECK(std::isfinite(v));
        }
      }
  }
}

namespace {

conv_problem<2> conv3x3(std::int64_t batch, std::int64_t h, std::int64_t w, std::int64_t pad, std::int64_t c_in,
                        std::int64_t c_out) {
  conv_problem<2> p;
  p.batch = batch;
  p.in = {h, w};
  p.kernel = {3, 3};
  p.stride = {1, 1};
  p.padding = {pad, pad};
  p.dilation = {1, 1};
  p.c_in = c_in;
  p.c_out = c_out;
  return p;
}

}  // namespace

TEST_CASE("Winograd F(4x4, 3x3) matches the definition at the network's shapes and its tile edges",
          "[runtime][kernels]") {
  std::mt19937 rng(seed + 4);
  // batch, H, W, padding, C_in, C_out
  const std::array<std::int64_t, 6> shapes[] = {
      {1, 8, 13, 1, 512, 512},  // the FPN's output convs (ResNet and InternImage)
      {1, 13, 11, 1, 64, 64},   // ResNet stage 1
      {1, 9, 10, 1, 128, 128},  // ResNet stage 2
      {1, 6, 7, 1, 256, 256},   // ResNet stage 3 without DCN
      {1, 14, 9, 1, 32, 32},    // the demo's stage 2
      {2, 5, 6, 1, 33, 40},     // channel tails of both transforms and the panels, batch 2
      {1, 7, 5, 0, 300, 37},    // C_in > 256: two depth slices; no padding
      {1, 4, 4, 2, 32, 33},     // padding 2: the output (6 × 6) overhangs no input
      {1, 3, 5, 3, 40, 32},     // padding wider than the reach: tiles of only zeros
      {1, 1, 1, 1, 32, 48},     // one pixel: one tile, every tap but the centre in the padding
      {1, 3, 3, 0, 48, 32},     // one output pixel from a 6 × 6 tile overhanging the input
  };
  for (const auto& [batch, h, w, pad, c_in, c_out] : shapes) {
    const auto p = conv3x3(batch, h, w, pad, c_in, c_out);
    REQUIRE(winograd_eligible(p));
    for (bool bias : {false, true}) {
      INFO("seed " << seed + 4 << ", " << batch << "x" << h << "x" << w << " p" << pad << " " << c_in << "->" << c_out
                   << (bias ? " bias" : ""));
      check_conv(p, bias, rng, true);
    }
  }
}

TEST_CASE("Winograd F(4x4, 3x3) with a direct third axis matches the 3-D definition", "[runtime][kernels]") {
  std::mt19937 rng(seed + 5);
  // batch, S0, S1, S2, padding (all axes), C_in, C_out
  const std::array<std::int64_t, 7> shapes[] = {
      {1, 6, 7, 4, 1, 64, 64},   // the lifting encoders' shape (a 100 × 100 × 8 grid, scaled down)
      {1, 5, 6, 2, 1, 256, 32},  // C_in > 256 / 3: one tap per depth chunk; two slices
      {1, 9, 5, 3, 1, 32, 40},   // a panel tail; partial tiles
      {2, 4, 5, 1, 1, 33, 32},   // one slice: the outer taps in the padding; batch 2, a channel tail
      {1, 5, 4, 6, 0, 32, 32},   // no padding: fewer output slices than input ones
      {1, 3, 3, 3, 2, 40, 33},   // padding 2 on every axis
      {1, 2, 7, 6, 1, 16, 16},   // the direct axis first (the grid [Z][X][Y]), 16 channels
      {1, 6, 3, 7, 1, 24, 16},   // the direct axis in the middle
  };
  for (const auto& [batch, s0, s1, s2, pad, c_in, c_out] : shapes) {
    conv_problem<3> p;
    p.batch = batch;
    p.in = {s0, s1, s2};
    p.kernel = {3, 3, 3};
    p.stride = {1, 1, 1};
    p.padding = {pad, pad, pad};
    p.dilation = {1, 1, 1};
    p.c_in = c_in;
    p.c_out = c_out;
    REQUIRE(winograd_eligible(p));
    INFO("seed " << seed + 5 << ", " << batch << "x" << s0 << "x" << s1 << "x" << s2 << " p" << pad << " " << c_in
                 << "->" << c_out);
    check_conv(p, true, rng, true);
  }
  conv_problem<3> deep;  // more output slices than a unit holds rows along every axis: direct
  const std::int64_t slices = rt::kernels::detail::max_unit + 1;
  deep.in = {slices, slices, slices};
  deep.kernel = {3, 3, 3};
  deep.stride = deep.padding = deep.dilation = {1, 1, 1};
  deep.c_in = deep.c_out = 64;
  CHECK_FALSE(winograd_eligible(deep));
}

TEST_CASE("Winograd runs only where it applies", "[runtime][kernels]") {
  auto p = conv3x3(1, 8, 8, 1, 64, 64);
  CHECK(winograd_eligible(p));
  for (auto change : {+[](conv_problem<2>& q) {
                        q.stride = {2, 2};
                      },
                      +[](conv_problem<2>& q) {
                        q.dilation = {1, 2};
                      },
                      +[](conv_problem<2>& q) { q.groups = 2; },
                      +[](conv_problem<2>& q) {
                        q.kernel = {3, 1};
                      },
                      +[](conv_problem<2>& q) { q.c_in = winograd_min_channels - 1; },
                      +[](conv_problem<2>& q) { q.c_out = winograd_min_channels - 1; }}) {
    auto q = p;
    change(q);
    CHECK_FALSE(winograd_eligible(q));
  }
  std::vector<float> x(8 * 8 * 64), y(8 * 8 * 64), packed(static_cast<std::size_t>(winograd_weight_layout(p).floats()));
  std::vector<float> scratch(static_cast<std::size_t>(winograd_scratch_floats(p)) - 1);
  CHECK_THROWS_WITH(winograd_conv(p, x.data(), winograd_weight_layout(p), nullptr, y.data(), scratch, default_pool()),
                    Catch::Contains("scratch"));
}

TEST_CASE("NaN and Inf reach the outputs of their Winograd tile and no other", "[runtime][kernels]") {
  const auto p = conv3x3(1, 8, 8, 1, 32, 32);
  std::vector<float> x(8 * 8 * 32, 1.0f), w(9 * 32 * 32, 0.01f), y(8 * 8 * 32);
  std::vector<float> packed(static_cast<std::size_t>(winograd_weight_layout(p).floats()));
  x[0] = NAN;                          // pixel (0, 0): in the input window of tile (0, 0) only
  x[32 * (7 * 8 + 7) + 5] = INFINITY;  // pixel (7, 7): tile (4, 4) only
  const auto pw = pack_winograd_weights(p, w.data(), packed.data());
  std::vector<float> scratch(static_cast<std::size_t>(winograd_scratch_floats(p)) * default_pool().size());
  winograd_conv(p, x.data(), pw, nullptr, y.data(), scratch, default_pool());
  for (std::int64_t i = 0; i < 8; ++i)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t c = 0; c < 32; ++c) {
        const float v = y[static_cast<std::size_t>((i * 8 + j) * 32 + c)];
        INFO("pixel " << i << ", " << j << ", channel " << c);
        if (i <= 1 && j <= 1) CHECK(std::isnan(v));           // the NaN is in its 3×3 window
        if (i >= 6 && j >= 6) CHECK_FALSE(std::isfinite(v));  // the Inf is: Inf or NaN
        if ((i >= 4) != (j >= 4)) CHECK(std::isfinite(v));    // tiles (0, 4) and (4, 0) see neither
      }
}
