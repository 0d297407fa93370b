// Winograd F(4×4, 3×3) for stride-1, dilation-1, ungrouped 3×3 2-D
// convolutions (Lavin and Gray 2016, interpolation points 0, ±1, ±2, ∞).
// Each 4×4 output tile is Aᵀ [U ⊙ V] A + bias, with V = Bᵀ d B of its 6×6
// input tile d and U = G g Gᵀ of the 3×3 kernel g, per channel pair; the
// sums over C_in make 36 matrix products [tiles × C_in] · [C_in × C_out] on
// the packed-panel microkernel: 36 multiplications per 16 outputs and
// channel pair where direct convolution takes 144.
//
// Layouts as conv.hpp: x [N][H][W][C_in], out [N][O_h][O_w][C_out], weight
// [3][3][C_in][C_out], transformed in double and packed once by
// pack_winograd_weights (36 blocks, one per point of the 6×6 tile, C_in
// deep, C_out wide). Zero padding of any width; tiles that overhang the
// output compute their overhang and drop it.
//
// Work: tiles (n, ty, tx) in row-major order, cut into units of at most
// max_unit tiles (unit_split), an equal run of units per thread. Per unit,
// in that thread's scratch (winograd_scratch_floats): the input transform
// V [36][tiles][C_in], the products M [36][tiles][C_out], then the output
// transform into out. The transforms run over channels in xsimd batches. No
// result depends on the number of threads.
//
// Numerics: float except the weight transform. The tile's coefficients (up
// to 8 in Aᵀ, 5 in Bᵀ) make the error larger than direct convolution's:
// tests/runtime/winograd_test.cpp bounds it against double at the network's
// layer shapes (winograd_error_bound). NaN propagates to the outputs of its
// tile; an Inf input reaches them as Inf or NaN (the transforms subtract),
// and finite inputs above ~FLT_MAX / 100 may overflow to Inf.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "sphereocc/detail/simd.hpp"
#include "sphereocc/runtime/kernels/conv.hpp"

namespace sphereocc::rt::kernels {

// Channels below which a convolution stays direct: the transforms cost per
// channel, the products per channel pair (bench/README.md, "Winograd").
inline constexpr std::int64_t winograd_min_channels = 32;

// max |winograd − exact| / max |exact| the tests allow at the network's
// shapes with inputs and weights of unit scale (direct convolution: 1e-5).
inline constexpr double winograd_error_bound = 5e-5;

// Returns: whether p runs as Winograd: 2-D, 3×3, stride 1, dilation 1, one
// group, both channel counts ≥ winograd_min_channels.
inline bool winograd_eligible(const conv_problem<2>& p) {
  return p.kernel == std::array<std::int64_t, 2>{3, 3} && p.stride == std::array<std::int64_t, 2>{1, 1} &&
         p.dilation == std::array<std::int64_t, 2>{1, 1} && p.groups == 1 && p.c_in >= winograd_min_channels &&
         p.c_out >= winograd_min_channels;
}

inline packed_weights winograd_weight_layout(const conv_problem<2>& p) { return {nullptr, 36, p.c_in, p.c_out}; }

// U = G g Gᵀ per channel pair, in double, packed into dst
// (winograd_weight_layout(p).floats() floats). Precondition: winograd_eligible(p).
inline packed_weights pack_winograd_weights(const conv_problem<2>& p, const float* w, float* dst) {
  static constexpr double g[6][3] = {{1.0 / 4, 0, 0},           {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                                     {-1.0 / 6, 1.0 / 6, -1.0 / 6}, {1.0 / 24, 1.0 / 12, 1.0 / 6},
                                     {1.0 / 24, -1.0 / 12, 1.0 / 6}, {0, 0, 1}};
  const std::int64_t pairs = p.c_in * p.c_out;  // element e = ci · C_out + co of each tap
  std::vector<float> u(static_cast<std::size_t>(36 * pairs));
  for (std::int64_t e = 0; e < pairs; ++e) {
    double gk[6][3] = {};  // G g
    for (int a = 0; a < 6; ++a)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) gk[a][j] += g[a][i] * w[(i * 3 + j) * pairs + e];
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b)
        u[static_cast<std::size_t>((a * 6 + b) * pairs + e)] =
            static_cast<float>(gk[a][0] * g[b][0] + gk[a][1] * g[b][1] + gk[a][2] * g[b][2]);
  }
  return pack_weights(u.data(), 36, pairs, p.c_out, p.c_in, p.c_out, dst);
}

// Floats of scratch one thread needs: V and M of a unit of max_unit tiles.
inline std::int64_t winograd_scratch_floats(const conv_problem<2>& p) {
  return 36 * detail::max_unit * (p.c_in + p.c_out);
}

namespace detail {

// Lanes of channels the transforms take at once, and their loads and stores.
#if SPHEREOCC_HAS_SIMD
using wino_batch = xsimd::batch<float>;
inline constexpr std::int64_t wino_lanes = static_cast<std::int64_t>(wino_batch::size);
#else
using wino_batch = float;
inline constexpr std::int64_t wino_lanes = 1;
#endif
template <class V>
V wino_load(const float* p) {
  if constexpr (std::is_same_v<V, float>) return *p;
  else return V::load_unaligned(p);
}
template <class V>
void wino_store(float* p, const V& v) {
  if constexpr (std::is_same_v<V, float>) *p = v;
  else v.store_unaligned(p);
}

// Bᵀ d of one column of six (d[k · s]), written to t[k · s].
template <class V>
void wino_bt(const V* d, std::int64_t s, V* t) {
  const V d0 = d[0], d1 = d[s], d2 = d[2 * s], d3 = d[3 * s], d4 = d[4 * s], d5 = d[5 * s];
  t[0] = V(4) * d0 - V(5) * d2 + d4;
  t[s] = d4 + d3 - V(4) * (d1 + d2);
  t[2 * s] = d4 - d3 + V(4) * (d1 - d2);
  t[3 * s] = d4 - d2 + V(2) * (d3 - d1);
  t[4 * s] = d4 - d2 - V(2) * (d3 - d1);
  t[5 * s] = V(4) * d1 - V(5) * d3 + d5;
}

// Aᵀ m of one column of six (m[k · s]), written to y[k · ys], k < 4.
template <class V>
void wino_at(const V* m, std::int64_t s, V* y, std::int64_t ys) {
  const V m0 = m[0], m1 = m[s], m2 = m[2 * s], m3 = m[3 * s], m4 = m[4 * s], m5 = m[5 * s];
  const V p12 = m1 + m2, d12 = m1 - m2, p34 = m3 + m4, d34 = m3 - m4;
  y[0] = m0 + p12 + p34;
  y[ys] = d12 + V(2) * d34;
  y[2 * ys] = p12 + V(4) * p34;
  y[3 * ys] = d12 + V(8) * d34 + m5;
}

// Where a tile's 6×6 input pixels and 4×4 output pixels lie.
struct wino_tile {
  std::int64_t n, y0, x0;  // the tile's first output pixel
};
inline wino_tile wino_tile_at(std::int64_t t, std::int64_t tiles_h, std::int64_t tiles_w) {
  return {t / (tiles_h * tiles_w), t / tiles_w % tiles_h * 4, t % tiles_w * 4};
}

// V[point][r][C_in] of tiles [t0, t0 + n) for channels [c, c + lanes of V).
template <class V>
void wino_input(const conv_problem<2>& p, const float* x, std::int64_t t0, std::int64_t n, std::int64_t tiles_h,
                std::int64_t tiles_w, std::int64_t c, float* v) {
  for (std::int64_t r = 0; r < n; ++r) {
    const auto tile = wino_tile_at(t0 + r, tiles_h, tiles_w);
    V d[36], t[36];
    for (std::int64_t i = 0; i < 6; ++i) {
      const std::int64_t iy = tile.y0 - p.padding[0] + i;
      for (std::int64_t j = 0; j < 6; ++j) {
        const std::int64_t ix = tile.x0 - p.padding[1] + j;
        const bool inside = iy >= 0 && iy < p.in[0] && ix >= 0 && ix < p.in[1];
        d[i * 6 + j] = inside ? wino_load<V>(x + ((tile.n * p.in[0] + iy) * p.in[1] + ix) * p.c_in + c) : V(0);
      }
    }
    for (std::int64_t j = 0; j < 6; ++j) wino_bt(d + j, 6, t + j);      // columns: Bᵀ d
    for (std::int64_t i = 0; i < 6; ++i) wino_bt(t + i * 6, 1, d + i * 6);  // rows: (Bᵀ d) B
    for (std::int64_t k = 0; k < 36; ++k) wino_store(v + (k * n + r) * p.c_in + c, d[k]);
  }
}

// out pixels of tiles [t0, t0 + n) for channels [c, c + lanes of V) from
// M[point][r][C_out], plus the bias.
template <class V>
void wino_output(const conv_problem<2>& p, const float* m, std::int64_t t0, std::int64_t n, std::int64_t tiles_h,
                 std::int64_t tiles_w, const float* bias, std::int64_t c, float* out) {
  const auto o = p.out();
  const V b = bias ? wino_load<V>(bias + c) : V(0);
  for (std::int64_t r = 0; r < n; ++r) {
    const auto tile = wino_tile_at(t0 + r, tiles_h, tiles_w);
    V q[36], t[24], y[16];
    for (std::int64_t k = 0; k < 36; ++k) q[k] = wino_load<V>(m + (k * n + r) * p.c_out + c);
    for (std::int64_t j = 0; j < 6; ++j) wino_at(q + j, 6, t + j, 6);      // columns: Aᵀ m, 4 × 6
    for (std::int64_t i = 0; i < 4; ++i) wino_at(t + i * 6, 1, y + i * 4, 1);  // rows: (Aᵀ m) A, 4 × 4
    for (std::int64_t i = 0; i < 4 && tile.y0 + i < o[0]; ++i)
      for (std::int64_t j = 0; j < 4 && tile.x0 + j < o[1]; ++j)
        wino_store(out + ((tile.n * o[0] + tile.y0 + i) * o[1] + tile.x0 + j) * p.c_out + c, y[i * 4 + j] + b);
  }
}

// f.template operator()<V>(c) over [0, channels): batches, then single
// channels for the tail.
template <class F>
void over_channels(std::int64_t channels, F&& f) {
  std::int64_t c = 0;
  for (; c + wino_lanes <= channels; c += wino_lanes) f.template operator()<wino_batch>(c);
  for (; c < channels; ++c) f.template operator()<float>(c);
}

}  // namespace detail

// out = conv(x, w) + bias, w packed by pack_winograd_weights(p, ...).
// Precondition: winograd_eligible(p), validate() passed, the buffers have the
// layouts above. Throws std::invalid_argument when scratch holds fewer than
// pool.size() · winograd_scratch_floats(p) floats.
inline void winograd_conv2d(const conv_problem<2>& p, const float* x, const packed_weights& w, const float* bias,
                            float* out, std::span<float> scratch, thread_pool& pool) {
  const auto o = p.out();
  const std::int64_t tiles_h = (o[0] + 3) / 4, tiles_w = (o[1] + 3) / 4, tiles = p.batch * tiles_h * tiles_w;
  const auto threads = static_cast<std::int64_t>(pool.size());
  const std::int64_t per_thread = winograd_scratch_floats(p);
  if (static_cast<std::int64_t>(scratch.size()) < threads * per_thread)
    throw std::invalid_argument("winograd_conv2d: scratch of " + std::to_string(scratch.size()) +
                                " floats, needs " + std::to_string(threads * per_thread));
  const detail::unit_split split(tiles, threads);
  const detail::chunking ch(1, p.c_in);
  pool.parallel_for(static_cast<std::size_t>(threads), [&](std::size_t first, std::size_t last) {
    for (auto slot = static_cast<std::int64_t>(first); slot < static_cast<std::int64_t>(last); ++slot) {
      float* v = scratch.data() + slot * per_thread;
      float* m = v + 36 * detail::max_unit * p.c_in;
      for (std::int64_t u = slot * split.units / threads; u < (slot + 1) * split.units / threads; ++u) {
        const std::int64_t t0 = split.first(u, tiles), n = split.first(u + 1, tiles) - t0;
        detail::over_channels(p.c_in, [&]<class V>(std::int64_t c) {
          detail::wino_input<V>(p, x, t0, n, tiles_h, tiles_w, c, v);
        });
        auto fill = [&](std::int64_t row0, std::int64_t rows, std::int64_t point, const detail::chunking::chunk& c,
                        const float** table) {
          for (std::int64_t r = 0; r < rows; ++r) table[r] = v + (point * n + row0 + r) * p.c_in + c.offset;
        };
        auto c_row = [&](std::int64_t row, std::int64_t point) { return m + (point * n + row) * p.c_out; };
        detail::gemm_unit(0, n, ch, w, nullptr, 0, fill, c_row);
        detail::over_channels(p.c_out, [&]<class V>(std::int64_t c) {
          detail::wino_output<V>(p, m, t0, n, tiles_h, tiles_w, bias, c, out);
        });
      }
    }
  });
}

}  // namespace sphereocc::rt::kernels
