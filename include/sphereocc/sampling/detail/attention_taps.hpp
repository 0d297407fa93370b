// The vectorised tap computation of deformable attention's fast path: for a
// run of sample slots, the element offsets and weights of the four bilinear
// taps (nw, ne, sw, se), under zeros padding or the horizontal wrap with zero
// rows. Lane by lane this is bilinear_corners (taps.hpp) with the attention
// weight folded in: the same floor, fraction, bounds and products in T. A tap
// that reads nothing gets offset −1 and weight 0.
#pragma once

#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include "sphereocc/detail/simd.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/taps.hpp"

namespace sphereocc::detail {

// Per-slot constants of the level a slot samples, structure of arrays. Slot
// s = (m · L + l) · P + p of a query; base is the element offset of head m's
// channels in level l's first row.
template <class T>
struct attention_slots {
  std::vector<T> half_width, half_height, width, height;
  std::vector<tap_offset_t<T>> row_step, base;
};

// Returns: the pixel coordinate of normalised location s on an axis of n
// pixels, n / 2 = half: mmcv's PyTorch path (g = 2 s − 1, then grid_sample's
// fused fma(g + 1, n / 2, −0.5)). Scalar on purpose: std::fma rounds once on
// every instruction set, where a batch fma without FMA hardware rounds twice.
template <std::floating_point T>
inline T attention_pixel(T s, T half) {
  return std::fma((2 * s - 1) + 1, half, T(-0.5));
}

#if SPHEREOCC_HAS_SIMD
// Computes the taps of slots [0, n) (n a multiple of the batch size) into
// offset[t * stride + s] and weight[t * stride + s]. px, py: the slots' pixel
// coordinates (attention_pixel), a: their attention weights; table: the
// constants of slots [first, first + n).
template <edge_rule RuleX, std::floating_point T>
void attention_taps(const T* px_in, const T* py_in, const T* a, std::size_t n, const attention_slots<T>& table,
                    std::size_t first, tap_offset_t<T>* offset, T* weight, std::size_t stride,
                    std::int64_t column_step) {
  static_assert(RuleX == edge_rule::zeros || RuleX == edge_rule::wrap);
  using batch = xsimd::batch<T>;
  using ibatch = xsimd::batch<tap_offset_t<T>>;
  using fmask = xsimd::batch_bool<T>;
  const batch zero(T(0)), one(T(1)), minus_one(T(-1));
  const ibatch none(-1), step(static_cast<tap_offset_t<T>>(column_step));
  for (std::size_t s = 0; s < n; s += batch::size) {
    const std::size_t k = first + s;
    const batch width = batch::load_unaligned(table.width.data() + k);
    const batch height = batch::load_unaligned(table.height.data() + k);
    const batch px = batch::load_unaligned(px_in + s), py = batch::load_unaligned(py_in + s);
    const batch fx = xsimd::floor(px), fy = xsimd::floor(py);
    const batch ax = px - fx, ay = py - fy;

    const fmask in_y = (py > minus_one) & (py < height);
    const fmask y0 = in_y & (fy >= zero), y1 = in_y & (fy + one < height);
    const ibatch row0 =
        xsimd::to_int(xsimd::select(in_y, fy, zero)) * ibatch::load_unaligned(table.row_step.data() + k) +
        ibatch::load_unaligned(table.base.data() + k);
    const ibatch row1 = row0 + ibatch::load_unaligned(table.row_step.data() + k);

    fmask x0, x1;
    ibatch col0, col1;
    fmask far(false);
    if constexpr (RuleX == edge_rule::zeros) {
      const fmask in_x = (px > minus_one) & (px < width);
      x0 = in_x & (fx >= zero);
      x1 = in_x & (fx + one < width);
      col0 = xsimd::to_int(xsimd::select(in_x, fx, zero)) * step;
      col1 = col0 + step;
    } else {
      // One period away at most is folded here; farther finite coordinates
      // go to the scalar wrap_index below.
      const fmask finite = xsimd::abs(px) <= batch(std::numeric_limits<T>::max());
      batch c = xsimd::select(fx < zero, fx + width, fx);
      c = xsimd::select(c >= width, c - width, c);
      const fmask folded = finite & (c >= zero) & (c < width);
      far = finite & !folded;
      x0 = x1 = folded;
      const batch next = c + one;
      col0 = xsimd::to_int(xsimd::select(folded, c, zero)) * step;
      col1 = xsimd::to_int(xsimd::select(folded & (next < width), next, zero)) * step;
    }

    const batch att = batch::load_unaligned(a + s);
    const batch wx[2] = {one - ax, ax}, wy[2] = {one - ay, ay};
    const fmask vx[2] = {x0, x1}, vy[2] = {y0, y1};
    const ibatch cols[2] = {col0, col1}, rows[2] = {row0, row1};
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) {
        const int t = 2 * r + c;
        const fmask valid = vy[r] & vx[c];
        xsimd::select(xsimd::bool_cast(valid), rows[r] + cols[c], none).store_unaligned(offset + t * stride + s);
        xsimd::select(valid, att * (wy[r] * wx[c]), zero).store_unaligned(weight + t * stride + s);
      }

    if constexpr (RuleX == edge_rule::wrap) {
      if (xsimd::any(far)) {
        bool lane_far[batch::size];
        far.store_unaligned(lane_far);
        for (std::size_t i = 0; i < batch::size; ++i) {
          if (!lane_far[i]) continue;
          const std::size_t j = s + i, kj = first + j;
          const auto taps = bilinear_corners<edge_rule::wrap, edge_rule::zeros>(
              px_in[j], py_in[j], static_cast<std::int64_t>(table.width[kj]),
              static_cast<std::int64_t>(table.height[kj]), column_step, static_cast<std::int64_t>(table.row_step[kj]),
              false);
          for (int t = 0; t < 4; ++t) {
            offset[t * stride + j] = taps.valid[t] ? static_cast<tap_offset_t<T>>(taps.offset[t] + table.base[kj]) : -1;
            weight[t * stride + j] = taps.valid[t] ? a[j] * taps.weight[t] : T(0);
          }
        }
      }
    }
  }
}

// Writes to out the sum over slots [j0, j1) of their four taps, row[t · stride
// + j] weighted by weight[t · stride + j]: one register tile per tap corner,
// the four added at the end. A tap that reads nothing points at a row of
// zeros with weight 0, so the sum has no branches.
template <std::size_t Dim, class T>
inline void sum_slot_taps(const T* const* row, const T* weight, std::size_t stride, std::size_t j0, std::size_t j1,
                          T* out) {
  lane_tile<T, Dim> acc[4];
  for (std::size_t j = j0; j < j1; ++j)
    for (std::size_t t = 0; t < 4; ++t) acc[t].add(row[t * stride + j], weight[t * stride + j]);
  acc[0].add(acc[1]);
  acc[0].add(acc[2]);
  acc[0].add(acc[3]);
  acc[0].store(out);
}
#endif

}  // namespace sphereocc::detail
