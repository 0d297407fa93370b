// Grid sampling of 2-D feature maps: PyTorch's grid_sample (bilinear or
// nearest, align_corners, zeros / border / reflection padding) plus the
// horizontal 360° wrap of ERP maps, in both channel layouts.
//
// Grid: [N, H_out, W_out, 2], each entry (x, y) in PyTorch's normalised
// coordinates: x = −1 and x = +1 are the left and right edges of the map
// (align_corners = false) or the centres of its first and last columns
// (align_corners = true); likewise y for the top and bottom rows. The docs/spec.md §1
// sampling coordinate s ∈ [0, 1] is x = 2s − 1. They become pixel-index
// coordinates (sampling/padding.hpp) by PyTorch's CPU arithmetic, in T:
//   align_corners = false:  x_pix = fma(x + 1, W / 2, −0.5)
//   align_corners = true:   x_pix = (x + 1) · ((W − 1) / 2)
// (Debian's PyTorch kernel is compiled with FMA contraction, so the fused form
// is what it computes; matching it bit for bit makes nearest sampling agree
// even at exact half-pixel coordinates.)
// Bilinear output: the four taps in PyTorch's order and association; a tap
// outside the map contributes exactly 0 (its value is never read).
// Nearest: round half to even, as PyTorch.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/schedule.hpp"
#include "sphereocc/sampling/detail/taps.hpp"
#include "sphereocc/sampling/feature_map.hpp"
#include "sphereocc/sampling/padding.hpp"

namespace sphereocc {

enum class interpolation { bilinear, nearest };

struct grid_sample_options {
  interpolation mode = interpolation::bilinear;
  sampling_padding padding = sampling_padding::zeros();
  bool align_corners = false;
  channel_layout layout = channel_layout::channels_first;  // of input and output alike
};

namespace detail {

// PyTorch's unnormalisation of a grid coordinate on an axis of n pixels.
template <std::floating_point T>
struct grid_axis {
  T scale;
  bool align_corners;

  grid_axis(std::int64_t n, bool align) : scale(static_cast<T>(align ? n - 1 : n) / 2), align_corners(align) {}

  T pixel(T g) const { return align_corners ? (g + 1) * scale : std::fma(g + 1, scale, T(-0.5)); }
};

// Points per block of the channels-first kernel: its taps (8–16 KiB) stay on
// the stack and in L1 while every channel plane is swept.
inline constexpr std::int64_t grid_block = 256;

// Offset is the tap offset type: tap_offset_t<T> (as many lanes as a batch of
// T, so the sweep gathers) when the plane fits it, else std::int64_t.
template <edge_rule RX, edge_rule RY, class Offset, std::floating_point T>
void grid_sample_channels_first(const T* input, const feature_map_shape& s, const T* grid, std::int64_t points,
                                T* output, const grid_sample_options& o, thread_pool& pool) {
  const grid_axis<T> ax(s.width, o.align_corners), ay(s.height, o.align_corners);
  const std::int64_t plane = s.height * s.width;
  const std::int64_t blocks_per_map = (points + grid_block - 1) / grid_block;
  const bool nearest = o.mode == interpolation::nearest;
  struct scratch {
    alignas(64) Offset offset[4][grid_block];  // −1: the tap reads nothing
    alignas(64) T weight[4][grid_block];
  };
  for_each_unit(
      pool, s.batch * blocks_per_map, [](std::int64_t) { return scratch{}; },
      [&](scratch& w, std::int64_t b) {
        auto& offset = w.offset;
        auto& weight = w.weight;
        const std::int64_t n = b / blocks_per_map, p0 = (b % blocks_per_map) * grid_block;
        const std::int64_t m = std::min(grid_block, points - p0);
        const T* g = grid + (n * points + p0) * 2;
        for (std::int64_t j = 0; j < m; ++j) {
          const T x = ax.pixel(g[2 * j]), y = ay.pixel(g[2 * j + 1]);
          if (nearest) {
            const auto tap = nearest_corner<RX, RY>(x, y, s.width, s.height, 1, s.width, o.align_corners);
            offset[0][j] = tap.valid ? static_cast<Offset>(tap.offset) : Offset(-1);
          } else {
            const auto taps = bilinear_corners<RX, RY>(x, y, s.width, s.height, 1, s.width, o.align_corners);
            for (int t = 0; t < 4; ++t) {
              offset[t][j] = taps.valid[t] ? static_cast<Offset>(taps.offset[t]) : Offset(-1);
              weight[t][j] = taps.weight[t];
            }
          }
        }
        const Offset* const offsets[4] = {offset[0], offset[1], offset[2], offset[3]};
        const T* const weights[4] = {weight[0], weight[1], weight[2], weight[3]};
        for (std::int64_t c = 0; c < s.channels; ++c) {
          const T* in = input + (n * s.channels + c) * plane;
          T* out = output + (n * s.channels + c) * points + p0;
          if (nearest) gather_nearest(out, in, offsets[0], m);
          else gather_bilinear(out, in, offsets, weights, m);
        }
      });
}

// Points per unit of work of the channels-last kernel.
inline constexpr std::int64_t grid_task = 64;

template <edge_rule RX, edge_rule RY, std::floating_point T>
void grid_sample_channels_last(const T* input, const feature_map_shape& s, const T* grid, std::int64_t points,
                               T* output, const grid_sample_options& o, thread_pool& pool) {
  const grid_axis<T> ax(s.width, o.align_corners), ay(s.height, o.align_corners);
  const std::int64_t C = s.channels, map = s.height * s.width * C, total = s.batch * points;
  const bool nearest = o.mode == interpolation::nearest;
  for_each_unit(
      pool, (total + grid_task - 1) / grid_task, [](std::int64_t) { return 0; },
      [&](int, std::int64_t u) {
        for (std::int64_t q = u * grid_task; q < std::min(total, (u + 1) * grid_task); ++q) {
          const T* in = input + (q / points) * map;
          const T x = ax.pixel(grid[2 * q]), y = ay.pixel(grid[2 * q + 1]);
          T* out = output + q * C;
          if (nearest) {
            const auto tap = nearest_corner<RX, RY>(x, y, s.width, s.height, C, s.width * C, o.align_corners);
            if (tap.valid) std::copy_n(in + tap.offset, C, out);
            else std::fill_n(out, C, T(0));
            continue;
          }
          const auto taps = bilinear_corners<RX, RY>(x, y, s.width, s.height, C, s.width * C, o.align_corners);
          const T* rows[4] = {in + taps.offset[0], in + taps.offset[1], in + taps.offset[2], in + taps.offset[3]};
          blend_taps(out, rows, taps.weight, taps.valid, C, T(1));
        }
      });
}

}  // namespace detail

// Samples a batch of feature maps at the grid's points (PyTorch grid_sample,
// 2-D) and writes [N, C, H_out, W_out] (channels_first) or [N, H_out, W_out, C]
// (channels_last).
// Non-finite and huge grid values: the rules of sampling/padding.hpp (NaN → 0
// under every padding; never an out-of-bounds read). NaN or Inf stored in the
// input propagates through the taps that read it, as in PyTorch. An empty map
// (H or W = 0) samples as zeros; empty batches, channels or grids write
// nothing.
// Precondition: output overlaps neither input nor grid.
// Throws std::invalid_argument for a negative or overflowing extent, a span
// whose size does not match its shape, or an unsupported padding (see
// sampling_padding::validate); the output is then untouched.
template <std::floating_point T>
void grid_sample(std::span<const T> input, const feature_map_shape& shape, std::span<const T> grid,
                 std::int64_t out_height, std::int64_t out_width, std::span<T> output,
                 const grid_sample_options& options = {}, thread_pool& pool = default_pool()) {
  constexpr const char* fn = "grid_sample";
  detail::require_size(input, shape.elements(fn), fn, "input");
  const std::int64_t points = detail::checked_product({out_height, out_width}, fn, "output grid");
  detail::require_size(grid, detail::checked_product({shape.batch, points, 2}, fn, "grid"), fn, "grid");
  detail::require_size(output, detail::checked_product({shape.batch, shape.channels, points}, fn, "output"), fn,
                       "output");
  options.padding.validate();
  if (output.empty()) return;
  if (shape.height == 0 || shape.width == 0) {
    std::fill(output.begin(), output.end(), T(0));
    return;
  }
  detail::dispatch_padding(options.padding, [&]<edge_rule RX, edge_rule RY>() {
    if (options.layout == channel_layout::channels_first) {
      using narrow = detail::tap_offset_t<T>;
      if (shape.height * shape.width <= std::numeric_limits<narrow>::max())
        detail::grid_sample_channels_first<RX, RY, narrow>(input.data(), shape, grid.data(), points, output.data(),
                                                           options, pool);
      else
        detail::grid_sample_channels_first<RX, RY, std::int64_t>(input.data(), shape, grid.data(), points,
                                                                 output.data(), options, pool);
    } else
      detail::grid_sample_channels_last<RX, RY>(input.data(), shape, grid.data(), points, output.data(), options, pool);
  });
}

}  // namespace sphereocc
