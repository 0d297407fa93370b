// Multi-scale deformable attention, forward (mmcv's
// multi_scale_deformable_attn_pytorch and its CUDA kernel; Deformable DETR).
//
// Layouts (row-major, mmcv's):
//   value               [B, S, M, D]       S = Σ_l H_l·W_l rows, M heads of D
//   sampling_locations  [B, Q, M, L, P, 2] (x, y), normalised: docs/spec.md §1's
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
// every x wrap (ERP maps, docs/spec.md §1). Any validated sampling_padding works; there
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
#include <limits>
#include <span>
#include <string>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/sampling/detail/attention_taps.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/schedule.hpp"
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

// Queries per unit of work (sampling/detail/schedule.hpp): several slot
// blocks, so that most blocks prefetch a successor in their own unit.
inline constexpr std::int64_t attention_task = 128;

// Sums one query's samples for one head into acc (a lane_tile, or a row
// accumulator of runtime width).
template <edge_rule RX, edge_rule RY, std::floating_point T, class Acc>
inline void attend_head(Acc& acc, const T* value_b, std::span<const attention_level> levels, std::int64_t row_stride,
                        const T* loc, const T* weight, std::int64_t points) {
  for (const auto& level : levels) {
    const T* map = value_b + level.start * row_stride;
    const T half_w = static_cast<T>(level.width) / 2, half_h = static_cast<T>(level.height) / 2;
    for (std::int64_t p = 0; p < points; ++p, loc += 2, ++weight) {
      const T x = attention_pixel(loc[0], half_w), y = attention_pixel(loc[1], half_h);
      const auto taps =
          bilinear_corners<RX, RY>(x, y, level.width, level.height, row_stride, level.width * row_stride, false);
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
                                 const T* weights, T* output, const deformable_attention_shape& s, thread_pool& pool) {
  const std::int64_t L = static_cast<std::int64_t>(levels.size());
  const std::int64_t M = s.heads, D = s.head_dim, P = s.points, row_stride = M * D;
  const std::int64_t total = s.batch * s.queries;
  for_each_unit(
      pool, (total + attention_task - 1) / attention_task, [](std::int64_t) { return 0; },
      [&](int, std::int64_t u) {
        for (std::int64_t bq = u * attention_task; bq < std::min(total, (u + 1) * attention_task); ++bq) {
          const T* value_b = value + (bq / s.queries) * s.value_rows * row_stride;
          for (std::int64_t m = 0; m < M; ++m) {
            const std::int64_t sample = (bq * M + m) * L * P;
            T* out = output + bq * row_stride + m * D;
            if constexpr (Dim > 0) {
              lane_tile<T, Dim> acc;
              attend_head<RX, RY>(acc, value_b + m * D, levels, row_stride, locations + 2 * sample, weights + sample,
                                  P);
              acc.store(out);
            } else {
              std::fill_n(out, D, T(0));
              row_accumulator<T> acc{out, D};
              attend_head<RX, RY>(acc, value_b + m * D, levels, row_stride, locations + 2 * sample, weights + sample,
                                  P);
            }
          }
        }
      });
}

#if SPHEREOCC_HAS_SIMD
// Slots (samples of one query) whose taps the fast path computes at once.
inline constexpr std::int64_t attention_slot_block = 256;

// Returns: whether the vectorised path applies: head widths with a register
// tile, zeros or wrap_x(zeros) padding, one head's samples fit a slot block,
// offsets fit tap_offset_t and map sizes are exact in T.
template <edge_rule RX, edge_rule RY, std::size_t Dim, std::floating_point T>
bool attention_fast_path_applies(std::span<const attention_level> levels, const deformable_attention_shape& s) {
  if constexpr (Dim == 0 || RY != edge_rule::zeros || (RX != edge_rule::zeros && RX != edge_rule::wrap)) {
    return false;
  } else {
    const auto L = static_cast<std::int64_t>(levels.size());
    if (L * s.points > attention_slot_block) return false;
    const long double exact = std::ldexp(1.0L, std::numeric_limits<T>::digits);
    for (const auto& l : levels)
      if (l.width > exact || l.height > exact) return false;
    return static_cast<long double>(s.value_rows + 1) * static_cast<long double>(s.heads * s.head_dim) <
           static_cast<long double>(std::numeric_limits<tap_offset_t<T>>::max());
  }
}

// Returns: the fast path's slot constants, `entries` long and periodic in a
// query's M · L · P slots (long enough for a block starting at any slot of a
// query): each slot's level size and half size, row step and base offset.
template <std::floating_point T>
attention_slots<T> make_attention_slots(std::span<const attention_level> levels, const deformable_attention_shape& s,
                                        std::size_t entries) {
  using offset_t = tap_offset_t<T>;
  const auto L = static_cast<std::int64_t>(levels.size());
  const std::int64_t P = s.points, D = s.head_dim, rs = s.heads * D, per_head = L * P, slots = s.heads * per_head;
  attention_slots<T> table;
  for (auto* v : {&table.half_width, &table.half_height, &table.width, &table.height}) v->resize(entries);
  table.row_step.resize(entries);
  table.base.resize(entries);
  for (std::size_t i = 0; i < entries; ++i) {
    const auto k = static_cast<std::int64_t>(i) % slots;
    const auto& level = levels[static_cast<std::size_t>((k / P) % L)];
    table.width[i] = static_cast<T>(level.width);
    table.height[i] = static_cast<T>(level.height);
    table.half_width[i] = table.width[i] / 2;
    table.half_height[i] = table.height[i] / 2;
    table.row_step[i] = static_cast<offset_t>(level.width * rs);
    table.base[i] = static_cast<offset_t>(level.start * rs + (k / per_head) * D);
  }
  return table;
}

// The fast path. Blocks of whole heads' samples (consecutive in memory over
// heads and queries alike) get their taps from attention_taps into stack
// arrays; then each head sums its taps into register tiles, one per tap
// corner, added at the end. A tap that reads nothing points at a row of zeros
// with weight 0, so the sum has no branches and never multiplies an unread
// value. Every head's sum happens inside one block, so results do not depend
// on how the heads are split between threads.
template <edge_rule RX, std::size_t Dim, std::floating_point T>
void deformable_attention_fast(const T* value, std::span<const attention_level> levels, const T* locations,
                               const T* weights, T* output, const deformable_attention_shape& s, thread_pool& pool) {
  using offset_t = tap_offset_t<T>;
  constexpr std::int64_t width = xsimd::batch<T>::size, block = attention_slot_block;
  alignas(64) static constexpr T zero_row[Dim] = {};
  const auto L = static_cast<std::int64_t>(levels.size());
  const std::int64_t M = s.heads, P = s.points, D = s.head_dim, rs = M * D, per_head = L * P;
  const std::int64_t slots = M * per_head, heads_per_block = block / per_head;
  const attention_slots<T> table = make_attention_slots<T>(levels, s, static_cast<std::size_t>(slots + block + width));
  constexpr auto stride = static_cast<std::size_t>(block + width);
  struct scratch {
    alignas(64) T x[stride], y[stride], a[stride], weight[4 * stride];
    alignas(64) offset_t offset[4 * stride];
    alignas(64) const T* row[4 * stride];
  };
  const std::int64_t heads_per_map = s.queries * M, heads_total = s.batch * heads_per_map, task = attention_task * M;
  for_each_unit(
      pool, (heads_total + task - 1) / task, [](std::int64_t) { return scratch{}; },
      [&](scratch& w, std::int64_t u) {
        T *x = w.x, *y = w.y, *a = w.a, *weight = w.weight;
        offset_t* offset = w.offset;
        const std::int64_t end = std::min(heads_total, (u + 1) * task);
        for (std::int64_t h0 = u * task; h0 < end; h0 += heads_per_block) {
          const std::int64_t heads = std::min(heads_per_block, end - h0), n = heads * per_head, first = h0 * per_head;
          const std::int64_t rounded = (n + width - 1) / width * width;
          const T* loc = locations + 2 * first;
          // The unit's next block of locations and weights is fetched while this
          // one is summed: they stream from memory, and with the hardware
          // prefetcher alone the loop reading them took a quarter of the time in
          // a profile of level 0.
          if (const std::int64_t after = std::min(heads_per_block, end - h0 - heads) * per_head; after > 0) {
            constexpr std::int64_t line = 64 / sizeof(T);
            for (std::int64_t k = 0; k < 2 * after; k += line) __builtin_prefetch(loc + 2 * n + k);
            for (std::int64_t k = 0; k < after; k += line) __builtin_prefetch(weights + first + n + k);
          }
          const T* half_w = table.half_width.data() + first % slots;
          const T* half_h = table.half_height.data() + first % slots;
          for (std::int64_t j = 0; j < n; ++j) {  // deinterleave to pixel coordinates (vectorised by the compiler)
            x[j] = attention_pixel(loc[2 * j], half_w[j]);
            y[j] = attention_pixel(loc[2 * j + 1], half_h[j]);
            a[j] = weights[first + j];
          }
          for (std::int64_t j = n; j < rounded; ++j) x[j] = y[j] = a[j] = T(0);  // pad lanes sample (0, 0)
          attention_taps<RX>(x, y, a, static_cast<std::size_t>(rounded), table, static_cast<std::size_t>(first % slots),
                             offset, weight, stride, rs);
          // The taps' rows, per run of slots in one batch element (heads_per_map
          // heads each): its value map plus the offset, or the row of zeros.
          for (std::int64_t j0 = 0; j0 < n;) {
            const std::int64_t map = (h0 + j0 / per_head) / heads_per_map;
            const std::int64_t j1 = std::min(n, ((map + 1) * heads_per_map - h0) * per_head);
            const T* value_b = value + map * s.value_rows * rs;
            for (std::int64_t t = 0; t < 4; ++t)
              for (std::int64_t j = j0; j < j1; ++j) {
                const offset_t o = offset[t * stride + j];
                w.row[t * stride + j] = o >= 0 ? value_b + o : zero_row;
              }
            j0 = j1;
          }
          // Head h0 + h is head m of query bq.
          std::int64_t bq = h0 / M, m = h0 % M;
          for (std::int64_t h = 0; h < heads; ++h) {
            sum_slot_taps<Dim>(w.row, weight, stride, static_cast<std::size_t>(h * per_head),
                               static_cast<std::size_t>((h + 1) * per_head), output + bq * rs + m * D);
            if (++m == M) {
              m = 0;
              ++bq;
            }
          }
        }
      });
}
#endif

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
                                  std::to_string(level.height) + " x " + std::to_string(level.width) + " from row " +
                                  std::to_string(level.start) + ") is outside the " + std::to_string(s.value_rows) +
                                  " value rows");
  }
  padding.validate();
  if (output.empty()) return;
  detail::dispatch_padding(padding, [&]<edge_rule RX, edge_rule RY>() {
    const auto run = [&]<std::size_t Dim>() {
#if SPHEREOCC_HAS_SIMD
      if (detail::attention_fast_path_applies<RX, RY, Dim, T>(levels, s)) {
        if constexpr (Dim > 0 && RY == edge_rule::zeros && (RX == edge_rule::zeros || RX == edge_rule::wrap))
          detail::deformable_attention_fast<RX, Dim>(value.data(), levels, sampling_locations.data(),
                                                     attention_weights.data(), output.data(), s, pool);
        return;
      }
#endif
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
