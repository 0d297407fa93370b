// Winograd F(4×4, 3×3) for stride-1, dilation-1, ungrouped 3×3 2-D
// convolutions and 3×3×3 3-D ones (Lavin and Gray 2016, interpolation
// points 0, ±1, ±2, ∞). Each 4×4 output tile of two spatial axes
// is Aᵀ [U ⊙ V] A + bias, with V = Bᵀ d B of its 6×6 input tile d and
// U = G g Gᵀ of the 3×3 kernel g, per channel pair. A 3-D convolution tiles
// two of its axes and runs the one of fewest output slices direct (a grid's
// Z): each (tile, output slice) sums three input slices' V, one per kernel
// tap along that axis. The sums over C_in (and those taps)
// make 36 matrix products [rows × taps·C_in] · [taps·C_in × C_out] on the
// packed-panel microkernel, the taps as its segments: 36 multiplications
// per 16 outputs and channel pair where direct convolution takes 144.
//
// Layouts as conv.hpp: x [N][S0][S1](2-D) or [N][S0][S1][S2](3-D), then
// [C_in]; out likewise with [C_out]; weight [3][3]([3])[C_in][C_out],
// transformed in double and packed once by pack_winograd_weights (36
// blocks, one per point of the 6×6 tile, taps·C_in deep, C_out wide). Zero
// padding of any width; tiles that overhang the output compute their
// overhang and drop it.
//
// Work: tiles (n, ty, tx) in row-major order, cut into units of whole tiles
// with at most max_unit rows (a row: a tile and an output slice; unit_split),
// an equal run of units per thread. Per unit, in that thread's scratch
// (winograd_scratch_floats): the input transform V [36][tiles][S2][C_in],
// the products M [36][tiles][O2][C_out], then the output transform into out.
// The transforms run over channels in xsimd batches. No result depends on
// the number of threads.
//
// Numerics: float except the weight transform. The tile's coefficients (up
// to 8 in Aᵀ, 5 in Bᵀ) make the error larger than direct convolution's:
// tests/runtime/conv_kernel_test.cpp bounds it against double at the
// network's layer shapes (winograd_error_bound). NaN propagates to the
// outputs of its tile; an Inf input reaches them as Inf or NaN (the
// transforms subtract), and finite inputs above ~FLT_MAX / 100 may overflow
// to Inf.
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
inline constexpr std::int64_t winograd_min_channels = 16;

// max |winograd − exact| / max |exact| the tests allow at the network's
// shapes with inputs and weights of unit scale (direct convolution: 1e-5).
inline constexpr double winograd_error_bound = 5e-5;

// Which axes a convolution tiles (y, x) and which it runs direct (z: a
// 3-D convolution's axis of fewest output slices, the last of equals; none
// for 2-D), with the strides of each in pixels of the input, the output and
// the weight's taps.
template <std::size_t R>
struct winograd_axes {
  std::size_t y = 0, x = 1, z = 0;
  std::array<std::int64_t, R> o{}, in_stride{}, out_stride{}, tap_stride{};
  std::int64_t z_in = 1, z_out = 1, z_taps = 1, z_padding = 0, z_in_stride = 0, z_out_stride = 0, z_tap_stride = 0;
  explicit winograd_axes(const conv_problem<R>& p) : o(p.out()) {
    std::int64_t si = 1, so = 1, st = 1;
    for (std::size_t d = R; d-- > 0;) {
      in_stride[d] = si, out_stride[d] = so, tap_stride[d] = st;
      si *= p.in[d], so *= o[d], st *= p.kernel[d];
    }
    if constexpr (R == 3) {
      z = 2;
      for (std::size_t d = 2; d-- > 0;)
        if (o[d] < o[z]) z = d;
      y = z == 0 ? 1 : 0;
      x = z == 2 ? 1 : 2;
      z_in = p.in[z], z_out = o[z], z_taps = p.kernel[z], z_padding = p.padding[z];
      z_in_stride = in_stride[z], z_out_stride = out_stride[z], z_tap_stride = tap_stride[z];
    }
  }
  // Whole tiles of a unit: as many as max_unit rows (tile × output slice) hold.
  std::int64_t tiles_per_unit() const { return detail::max_unit / z_out; }
};

// Returns: whether p runs as Winograd: 2-D 3×3 or 3-D 3×3×3, stride 1,
// dilation 1, one group, both channel counts ≥ winograd_min_channels, and
// (3-D) at most max_unit output slices along its direct axis.
template <std::size_t R>
bool winograd_eligible(const conv_problem<R>& p) {
  if constexpr (R != 2 && R != 3) {
    return false;
  } else {
    for (std::size_t d = 0; d < R; ++d)
      if (p.kernel[d] != 3 || p.stride[d] != 1 || p.dilation[d] != 1) return false;
    return p.groups == 1 && p.c_in >= winograd_min_channels && p.c_out >= winograd_min_channels &&
           winograd_axes<R>(p).tiles_per_unit() >= 1;
  }
}

template <std::size_t R>
packed_weights winograd_weight_layout(const conv_problem<R>& p) {
  return {nullptr, 36, winograd_axes<R>(p).z_taps * p.c_in, p.c_out};
}

// U = G g Gᵀ per tap of the direct axis and channel pair, in double, packed
// into dst (winograd_weight_layout(p).floats() floats).
// Precondition: winograd_eligible(p).
template <std::size_t R>
packed_weights pack_winograd_weights(const conv_problem<R>& p, const float* w, float* dst) {
  static constexpr double g[6][3] = {{1.0 / 4, 0, 0},
                                     {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                                     {-1.0 / 6, 1.0 / 6, -1.0 / 6},
                                     {1.0 / 24, 1.0 / 12, 1.0 / 6},
                                     {1.0 / 24, -1.0 / 12, 1.0 / 6},
                                     {0, 0, 1}};
  const winograd_axes<R> a(p);
  const std::int64_t taps = a.z_taps;
  const std::int64_t pairs = p.c_in * p.c_out;  // element e = ci · C_out + co of each tap
  std::vector<float> u(static_cast<std::size_t>(36 * taps * pairs));
  for (std::int64_t k = 0; k < taps; ++k)
    for (std::int64_t e = 0; e < pairs; ++e) {
      double gk[6][3] = {};  // G g
      for (int r = 0; r < 6; ++r)
        for (int j = 0; j < 3; ++j)
          for (int i = 0; i < 3; ++i)
            gk[r][j] += g[r][i] * w[(i * a.tap_stride[a.y] + j * a.tap_stride[a.x] + k * a.z_tap_stride) * pairs + e];
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 6; ++c)
          u[static_cast<std::size_t>(((r * 6 + c) * taps + k) * pairs + e)] =
              static_cast<float>(gk[r][0] * g[c][0] + gk[r][1] * g[c][1] + gk[r][2] * g[c][2]);
    }
  return pack_weights(u.data(), taps * pairs, p.c_out, winograd_weight_layout(p), dst);
}

// Floats of scratch one thread needs: V and M of a unit.
template <std::size_t R>
std::int64_t winograd_scratch_floats(const conv_problem<R>& p) {
  const winograd_axes<R> a(p);
  return 36 * a.tiles_per_unit() * (a.z_in * p.c_in + a.z_out * p.c_out);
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

// The geometry of one convolution's tiles.
template <std::size_t R>
struct wino_shape {
  const conv_problem<R>& p;
  winograd_axes<R> a;
  std::int64_t tiles_h, tiles_w, image_in, image_out;
  explicit wino_shape(const conv_problem<R>& p_)
      : p(p_),
        a(p_),
        tiles_h((a.o[a.y] + 3) / 4),
        tiles_w((a.o[a.x] + 3) / 4),
        image_in(a.in_stride[0] * p_.in[0]),
        image_out(a.out_stride[0] * a.o[0]) {}
  std::int64_t tiles() const { return p.batch * tiles_h * tiles_w; }
  // Tile t's image and first output pixel.
  std::array<std::int64_t, 3> tile(std::int64_t t) const {
    return {t / (tiles_h * tiles_w), t / tiles_w % tiles_h * 4, t % tiles_w * 4};
  }
};

// V[point][r][slice][C_in] of tiles [t0, t0 + n), every input slice, for
// channels [c, c + lanes of V).
template <class V, std::size_t R>
void wino_input(const wino_shape<R>& s, const float* x, std::int64_t t0, std::int64_t n, std::int64_t c, float* v) {
  const auto& p = s.p;
  const auto& a = s.a;
  for (std::int64_t r = 0; r < n; ++r) {
    const auto [image, y0, x0] = s.tile(t0 + r);
    for (std::int64_t slice = 0; slice < a.z_in; ++slice) {
      V d[36], t[36];
      const float* base = x + (image * s.image_in + slice * a.z_in_stride) * p.c_in + c;
      for (std::int64_t i = 0; i < 6; ++i) {
        const std::int64_t iy = y0 - p.padding[a.y] + i;
        for (std::int64_t j = 0; j < 6; ++j) {
          const std::int64_t ix = x0 - p.padding[a.x] + j;
          const bool inside = iy >= 0 && iy < p.in[a.y] && ix >= 0 && ix < p.in[a.x];
          d[i * 6 + j] = inside ? wino_load<V>(base + (iy * a.in_stride[a.y] + ix * a.in_stride[a.x]) * p.c_in) : V(0);
        }
      }
      for (std::int64_t j = 0; j < 6; ++j) wino_bt(d + j, 6, t + j);          // columns: Bᵀ d
      for (std::int64_t i = 0; i < 6; ++i) wino_bt(t + i * 6, 1, d + i * 6);  // rows: (Bᵀ d) B
      for (std::int64_t k = 0; k < 36; ++k) wino_store(v + ((k * n + r) * a.z_in + slice) * p.c_in + c, d[k]);
    }
  }
}

// out pixels of tiles [t0, t0 + n), every output slice, for channels
// [c, c + lanes of V) from M[point][r][slice][C_out], plus the bias, then
// the epilogue (conv.hpp).
template <class V, std::size_t R>
void wino_output(const wino_shape<R>& s, const float* m, std::int64_t t0, std::int64_t n, const float* bias,
                 std::int64_t c, float* out, const epilogue& ep) {
  const auto& p = s.p;
  const auto& a = s.a;
  const V b = bias ? wino_load<V>(bias + c) : V(0);
  for (std::int64_t r = 0; r < n; ++r) {
    const auto [image, y0, x0] = s.tile(t0 + r);
    for (std::int64_t slice = 0; slice < a.z_out; ++slice) {
      V q[36], t[24], y[16];
      for (std::int64_t k = 0; k < 36; ++k) q[k] = wino_load<V>(m + ((k * n + r) * a.z_out + slice) * p.c_out + c);
      for (std::int64_t j = 0; j < 6; ++j) wino_at(q + j, 6, t + j, 6);          // columns: Aᵀ m, 4 × 6
      for (std::int64_t i = 0; i < 4; ++i) wino_at(t + i * 6, 1, y + i * 4, 1);  // rows: (Aᵀ m) A, 4 × 4
      float* base = out + (image * s.image_out + slice * a.z_out_stride) * p.c_out + c;
      for (std::int64_t i = 0; i < 4 && y0 + i < a.o[a.y]; ++i)
        for (std::int64_t j = 0; j < 4 && x0 + j < a.o[a.x]; ++j) {
          float* at = base + ((y0 + i) * a.out_stride[a.y] + (x0 + j) * a.out_stride[a.x]) * p.c_out;
          V v = y[i * 4 + j] + b;
          if (ep.residual) v += wino_load<V>(ep.residual + (at - out));
          if (ep.relu) v = select(v < V(0), V(0), v);
          wino_store(at, v);
        }
    }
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

// out = ep(conv(x, w) + bias), w packed by pack_winograd_weights(p, ...).
// Precondition: winograd_eligible(p), validate() passed, the buffers have the
// layouts above. Throws std::invalid_argument when scratch holds fewer than
// pool.size() · winograd_scratch_floats(p) floats.
template <std::size_t R>
void winograd_conv(const conv_problem<R>& p, const float* x, const packed_weights& w, const float* bias, float* out,
                   std::span<float> scratch, thread_pool& pool, const epilogue& ep = {}) {
  const detail::wino_shape<R> s(p);
  const auto threads = static_cast<std::int64_t>(pool.size());
  const std::int64_t per_thread = winograd_scratch_floats(p), per_unit = s.a.tiles_per_unit();
  if (static_cast<std::int64_t>(scratch.size()) < threads * per_thread)
    throw std::invalid_argument("winograd_conv: scratch of " + std::to_string(scratch.size()) + " floats, needs " +
                                std::to_string(threads * per_thread));
  const detail::unit_split split(s.tiles(), threads, per_unit);
  const detail::chunking ch(s.a.z_taps, p.c_in);
  pool.parallel_for(static_cast<std::size_t>(threads), [&](std::size_t first, std::size_t last) {
    for (auto slot = static_cast<std::int64_t>(first); slot < static_cast<std::int64_t>(last); ++slot) {
      float* v = scratch.data() + slot * per_thread;
      float* m = v + 36 * per_unit * s.a.z_in * p.c_in;
      for (std::int64_t u = slot * split.units / threads; u < (slot + 1) * split.units / threads; ++u) {
        const std::int64_t t0 = split.first(u), n = split.first(u + 1) - t0, rows = n * s.a.z_out;
        detail::over_channels(p.c_in, [&]<class V>(std::int64_t c) { detail::wino_input<V>(s, x, t0, n, c, v); });
        // Row (r, slice) meets, per tap k along the direct axis, V of input
        // slice slice + k − padding (offset within one point's V, the same
        // for every point), or zeros outside the input (-1).
        std::array<std::int64_t, detail::max_unit * 3> offset;
        for (std::int64_t r = 0; r < n; ++r)
          for (std::int64_t slice = 0; slice < s.a.z_out; ++slice)
            for (std::int64_t k = 0; k < s.a.z_taps; ++k) {
              const std::int64_t in = slice + k - s.a.z_padding;
              offset[static_cast<std::size_t>((r * s.a.z_out + slice) * s.a.z_taps + k)] =
                  in >= 0 && in < s.a.z_in ? (r * s.a.z_in + in) * p.c_in : -1;
            }
        const std::int64_t point_floats = n * s.a.z_in * p.c_in;
        auto fill = [&](std::int64_t row0, std::int64_t count, std::int64_t point, const detail::chunking::chunk& c,
                        const float** table) {
          const float* vp = v + point * point_floats + c.offset;
          for (std::int64_t i = 0; i < count; ++i)
            for (std::int64_t k = 0; k < c.count; ++k) {
              const std::int64_t at = offset[static_cast<std::size_t>((row0 + i) * s.a.z_taps + c.first + k)];
              table[k * detail::mr + i] = at >= 0 ? vp + at : detail::zero_row;
            }
        };
        auto c_row = [&](std::int64_t row, std::int64_t point) { return m + (point * rows + row) * p.c_out; };
        detail::gemm_unit(0, rows, ch, w, nullptr, 0, fill, c_row);
        detail::over_channels(p.c_out,
                              [&]<class V>(std::int64_t c) { detail::wino_output<V>(s, m, t0, n, bias, c, out, ep); });
      }
    }
  });
}

}  // namespace sphereocc::rt::kernels
