// Multi-scale deformable attention, forward (mmcv's
// multi_scale_deformable_attn_pytorch and its CUDA kernel; Deformable DETR).
//
// Layouts (row-major, mmcv's):
//   value               [B, S, M, D]       S = Σ_l H_l·W_l rows, M heads of D
//   sampling_locations  [B, Q, M, L, P, 2] (x, y), normalised: SPEC §1's
//                                          s ∈ [0, 1], 0 and 1 the map edges
//   attention_weights   [B, Q, M, L, P]
//   output              [B, Q, M·D]
// Level l occupies value rows [start_l, start_l + H_l·W_l), row-major over
// (y, x): mmcv's spatial_shapes and level_start_index.
// Per query and head: out = Σ_l Σ_p a_lp · bilinear(value_l, s_lp). The pixel
// coordinate is mmcv's PyTorch path bit for bit: g = 2s − 1, then grid_sample's
// x_pix = fma(g + 1, W_l / 2, −0.5) (align_corners = false), which equals the
// CUDA kernel's s·W_l − 0.5 up to rounding.
// Padding: mmcv's is zeros (a sample contributes only when
// −1 < x_pix < W_l and −1 < y_pix < H_l, taps outside read 0); wrap_x makes
// every x wrap (ERP maps, SPEC §1). Any validated sampling_padding works; there
// is no align_corners here.
// A sample with no tap inside the map is skipped, as by the CUDA kernel, so
// its attention weight is never multiplied: a NaN weight there leaves the
// output finite (the PyTorch path would give NaN). Elsewhere NaN and Inf in
// value or weights propagate as in mmcv.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <string>

#include "sphereocc/detail/parallel.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/taps.hpp"
#include "sphereocc/sampling/padding.hpp"

namespace sphereocc {

// One value map: its size and its first row in value.
struct attention_level {
  std::int64_t height = 0;
  std::int64_t width = 0;
  std::int64_t start = 0;
};

struct deformable_attention_shape {
  std::int64_t batch = 1;
  std::int64_t queries = 0;
  std::int64_t heads = 8;
  std::int64_t head_dim = 32;
  std::int64_t points = 4;
  std::int64_t value_rows = 0;  // S
};

namespace detail {

// Queries per parallel task.
inline constexpr std::int64_t attention_task = 32;

// Sums one query's samples for one head into acc (a lane_tile, or a row
// accumulator of runtime width).
template <edge_rule RX, edge_rule RY, std::floating_point T, class Acc>
inline void attend_head(Acc& acc, const T* value_b, std::span<const attention_level> levels, std::int64_t row_stride,
                        const T* loc, const T* weight, std::int64_t points) {
  for (const auto& level : levels) {
    const T* map = value_b + level.start * row_stride;
    const T half_w = static_cast<T>(level.width) / 2, half_h = static_cast<T>(level.height) / 2;
    for (std::int64_t p = 0; p < points; ++p, loc += 2, ++weight) {
      const T gx = 2 * loc[0] - 1, gy = 2 * loc[1] - 1;
      const T x = std::fma(gx + 1, half_w, T(-0.5)), y = std::fma(gy + 1, half_h, T(-0.5));
      const auto taps = bilinear_corners<RX, RY>(x, y, level.width, level.height, row_stride,
                                                 level.width * row_stride, false);
      if (!taps.any()) continue;
      const T a = *weight;
      for (int t = 0; t < 4; ++t)
        if (taps.valid[t]) acc.add(map + taps.offset[t], a * taps.weight[t]);
    }
  }
}

// A runtime-width accumulator that sums straight into the output row.
template <class T>
struct row_accumulator {
  T* out;
  std::int64_t n;
  void add(const T* row, T w) { accumulate_row(out, row, w, n); }
};

template <edge_rule RX, edge_rule RY, std::size_t Dim, std::floating_point T>
void deformable_attention_kernel(const T* value, std::span<const attention_level> levels, const T* locations,
                                 const T* weights, T* output, const deformable_attention_shape& s,
                                 thread_pool& pool) {
  const std::int64_t L = static_cast<std::int64_t>(levels.size());
  const std::int64_t M = s.heads, D = s.head_dim, P = s.points, row_stride = M * D;
  const std::int64_t total = s.batch * s.queries;
  pool.parallel_for(static_cast<std::size_t>((total + attention_task - 1) / attention_task),
                    [&](std::size_t t0, std::size_t t1) {
                      const std::int64_t end = std::min(total, static_cast<std::int64_t>(t1) * attention_task);
                      for (auto bq = static_cast<std::int64_t>(t0) * attention_task; bq < end; ++bq) {
                        const T* value_b = value + (bq / s.queries) * s.value_rows * row_stride;
                        for (std::int64_t m = 0; m < M; ++m) {
                          const std::int64_t sample = (bq * M + m) * L * P;
                          T* out = output + bq * row_stride + m * D;
                          if constexpr (Dim > 0) {
                            lane_tile<T, Dim> acc;
                            attend_head<RX, RY>(acc, value_b + m * D, levels, row_stride, locations + 2 * sample,
                                                weights + sample, P);
                            acc.store(out);
                          } else {
                            std::fill_n(out, D, T(0));
                            row_accumulator<T> acc{out, D};
                            attend_head<RX, RY>(acc, value_b + m * D, levels, row_stride, locations + 2 * sample,
                                                weights + sample, P);
                          }
                        }
                      }
                    });
}

}  // namespace detail

// Deformable attention of B × Q queries over L value maps (layouts above).
// Non-finite or huge sampling locations: the rules of sampling/padding.hpp
// (NaN or ±Inf → the sample contributes nothing; never an out-of-bounds
// read). Empty levels (H or W = 0) contribute nothing; zero queries, heads or
// head_dim write nothing; L = 0 or P = 0 writes zeros.
// Precondition: output overlaps no input.
// Throws std::invalid_argument for a negative or overflowing extent, a span
// whose size does not match the shape, a level that does not lie inside the
// S value rows, or an unsupported padding; the output is then untouched.
template <std::floating_point T>
void multi_scale_deformable_attention(std::span<const T> value, std::span<const attention_level> levels,
                                      std::span<const T> sampling_locations, std::span<const T> attention_weights,
                                      std::span<T> output, const deformable_attention_shape& shape,
                                      const sampling_padding& padding = sampling_padding::zeros(),
                                      thread_pool& pool = default_pool()) {
  constexpr const char* fn = "multi_scale_deformable_attention";
  const auto& s = shape;
  const auto L = static_cast<std::int64_t>(levels.size());
  detail::require_size(value, detail::checked_product({s.batch, s.value_rows, s.heads, s.head_dim}, fn, "value"), fn,
                       "value");
  const std::int64_t samples = detail::checked_product({s.batch, s.queries, s.heads, L, s.points}, fn, "samples");
  detail::require_size(sampling_locations, detail::checked_product({samples, 2}, fn, "sampling_locations"), fn,
                       "sampling_locations");
  detail::require_size(attention_weights, samples, fn, "attention_weights");
  detail::require_size(output, detail::checked_product({s.batch, s.queries, s.heads, s.head_dim}, fn, "output"), fn,
                       "output");
  for (std::int64_t l = 0; l < L; ++l) {
    const auto& level = levels[static_cast<std::size_t>(l)];
    const std::int64_t rows = detail::checked_product({level.height, level.width}, fn, "level");
    std::int64_t stop = 0;
    if (level.start < 0 || __builtin_add_overflow(level.start, rows, &stop) || stop > s.value_rows)
      throw std::invalid_argument(std::string(fn) + ": level " + std::to_string(l) + " (" +
                                  std::to_string(level.height) + " x " + std::to_string(level.width) +
                                  " from row " + std::to_string(level.start) + ") is outside the " +
                                  std::to_string(s.value_rows) + " value rows");
  }
  padding.validate();
  if (output.empty()) return;
  detail::dispatch_padding(padding, [&]<edge_rule RX, edge_rule RY>() {
    const auto run = [&]<std::size_t Dim>() {
      detail::deformable_attention_kernel<RX, RY, Dim>(value.data(), levels, sampling_locations.data(),
                                                       attention_weights.data(), output.data(), s, pool);
    };
    // The head widths of SphereOcc (64 / 128 / 256 over 8 heads) and common
    // transformers get register tiles; others sum into the output row.
    switch (s.head_dim) {
      case 8: run.template operator()<8>(); break;
      case 16: run.template operator()<16>(); break;
      case 32: run.template operator()<32>(); break;
      case 64: run.template operator()<64>(); break;
      default: run.template operator()<0>(); break;
    }
  });
}

}  // namespace sphereocc
