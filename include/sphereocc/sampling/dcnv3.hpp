// The DCNv3 core operator, forward: InternImage's dcnv3_core_pytorch
// (ops_dcnv3/functions/dcnv3_func.py), channels-last, with an optional
// horizontal 360° wrap.
//
// Layouts (row-major, upstream's):
//   input   [N, H, W, C]              C = G · C_g: G groups of C_g channels
//   offset  [N, H_out, W_out, G · P · 2]  channel (g · P + p) · 2 + {0: Δx, 1: Δy}
//                                     (x first, unlike DCNv2's (Δy, Δx))
//   mask    [N, H_out, W_out, G · P]  channel g · P + p, applied as given (the
//                                     module takes a softmax over the P first)
//   output  [N, H_out, W_out, C]
// P = K − remove_center with K = k_h · k_w. Points go column-major over the
// kernel: point p of the full kernel has column j = p / k_h and row
// i = p % k_h (upstream's meshgrid order); remove_center drops the centre
// point p = (K − 1) / 2 (odd square kernels only).
//
// Padding: upstream zero-pads the input first, and F.pad's argument order
// pads the width by pad_h and the height by pad_w; this keeps that:
// H_in = H + 2 pad_w, W_in = W + 2 pad_h,
// H_out = (H_in − dil_h (k_h − 1) − 1) / stride_h + 1 (likewise W_out).
//
// Sampling point p of output pixel (y, x) in group g, in T as upstream (its
// reference points are float32; here they are T, which is the same for
// float), with c_w = dil_w (k_w − 1) / 2 (integer division) and os =
// offset_scale:
//   ref_x   = (c_w + 0.5 + x · stride_w) / W_in
//   grid_x  = (j · dil_w − c_w) / W_in
//   s_x     = (ref_x + grid_x · os) + (Δx · os) / W_in
//   x_pad   = fma((2 s_x − 1) + 1, W_in / 2, −0.5)      (grid_sample's CPU arithmetic)
// and likewise y with H_in, dil_h, stride_h, i; x_pad − pad_h and y_pad − pad_w
// are the pixel-index coordinates (sampling/padding.hpp) in the unpadded map.
// With os = 1 the point is (y · stride_h − pad_w + i · dil_h + Δy,
// x · stride_w − pad_h + j · dil_w + Δx), offset_scale scaling the kernel's
// spread as well as the offsets.
// out[y, x, g · C_g + c] = Σ_p mask_gp · bilinear(input[.., g · C_g + c], point)
// with zero padding (a tap outside the map reads 0; −1 < x, y < W, H for any
// tap to read), align_corners = false.
// wrap_x: columns are periodic instead (column i reads i mod W, the ERP
// horizontal wrap); the width padding then never reads zeros. Rows keep zeros.
//
// Edge cases: a NaN or ±Inf offset (or one so large that the point leaves the
// map) gives the sample the padding value, 0; nothing is ever read out of
// bounds. A sample with no tap inside the map is skipped, as by upstream's
// CUDA kernel, so its mask is never multiplied: a NaN mask there leaves the
// output finite (dcnv3_core_pytorch would give NaN). Elsewhere NaN and Inf in
// input or mask propagate (an Inf mask meeting a tap weight of exactly 0 gives
// NaN). Empty batches write nothing.
//
// Threads: output pixels go in fixed units dealt to the threads in turn, each
// pixel's sums in one order, so results are bit-identical for any thread
// count.
#pragma once

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/sampling/detail/attention_taps.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/schedule.hpp"
#include "sphereocc/sampling/detail/taps.hpp"
#include "sphereocc/sampling/feature_map.hpp"
#include "sphereocc/sampling/padding.hpp"

namespace sphereocc {

struct dcnv3_params {
  std::int64_t groups = 4;
  std::int64_t kernel_h = 3, kernel_w = 3;
  std::int64_t stride_h = 1, stride_w = 1;
  std::int64_t pad_h = 1, pad_w = 1;
  std::int64_t dilation_h = 1, dilation_w = 1;
  double offset_scale = 1.0;
  bool remove_center = false;
  // zeros() (upstream) or wrap_x() (ERP maps); no other padding.
  sampling_padding padding = sampling_padding::zeros();
};

struct dcnv3_geometry {
  std::int64_t out_h = 0, out_w = 0;
  std::int64_t points = 0;  // P per group
};

// Returns: the output size and points per group of dcnv3_core on `input`.
// Throws std::invalid_argument for a non-positive group count, kernel, stride,
// dilation, channel count, height or width, negative padding, channels not
// divisible by the groups, remove_center on a kernel that is not odd and
// square, a kernel larger than the padded input, a padding other than zeros()
// or wrap_x(), or overflowing sizes.
inline dcnv3_geometry dcnv3_output_shape(const feature_map_shape& input, const dcnv3_params& p) {
  constexpr const char* fn = "dcnv3_core";
  input.elements(fn);
  const std::pair<std::int64_t, const char*> positive[] = {
      {p.groups, "groups"},         {p.kernel_h, "kernel_h"},           {p.kernel_w, "kernel_w"},
      {p.stride_h, "stride_h"},     {p.stride_w, "stride_w"},           {p.dilation_h, "dilation_h"},
      {p.dilation_w, "dilation_w"}, {input.channels, "input channels"}, {input.height, "input height"},
      {input.width, "input width"}};
  for (const auto& [v, what] : positive) detail::require_positive(v, fn, what);
  if (p.pad_h < 0 || p.pad_w < 0) throw std::invalid_argument(std::string(fn) + ": negative padding");
  if (input.channels % p.groups)
    throw std::invalid_argument(std::string(fn) + ": " + std::to_string(input.channels) +
                                " channels do not split into " + std::to_string(p.groups) + " groups");
  if (p.remove_center && (p.kernel_h != p.kernel_w || p.kernel_h % 2 == 0))
    throw std::invalid_argument(std::string(fn) + ": remove_center needs an odd square kernel");
  if (!(p.padding == sampling_padding::zeros() || p.padding == sampling_padding::wrap_x()))
    throw std::invalid_argument(std::string(fn) + ": padding must be zeros() or wrap_x(), got x = " +
                                to_string(p.padding.x) + ", y = " + to_string(p.padding.y));
  const std::int64_t span_h = detail::checked_product({p.dilation_h, p.kernel_h - 1}, fn, "kernel") + 1;
  const std::int64_t span_w = detail::checked_product({p.dilation_w, p.kernel_w - 1}, fn, "kernel") + 1;
  const std::int64_t in_h = input.height + 2 * detail::checked_product({p.pad_w}, fn, "padding");
  const std::int64_t in_w = input.width + 2 * detail::checked_product({p.pad_h}, fn, "padding");
  if (in_h < span_h || in_w < span_w)
    throw std::invalid_argument(std::string(fn) + ": the kernel does not fit the padded " +
                                std::to_string(input.height) + " x " + std::to_string(input.width) + " input");
  const std::int64_t points = detail::checked_product({p.kernel_h, p.kernel_w}, fn, "kernel") - p.remove_center;
  return {(in_h - span_h) / p.stride_h + 1, (in_w - span_w) / p.stride_w + 1, points};
}

namespace detail {

// Output pixels per unit of work of the scalar path
// (sampling/detail/schedule.hpp).
inline constexpr std::int64_t dcnv3_task = 32;
// Sample slots whose taps are computed at once: whole pixels, at least one.
inline constexpr std::int64_t dcnv3_slot_block = 512;
// The fast path's units: tiles of this many output rows by about this many
// columns (whole blocks of pixels).
inline constexpr std::int64_t dcnv3_tile_rows = 8, dcnv3_tile_columns = 32;

// The per-point and per-column constants of the sampling points, in T as
// upstream computes them (header comment).
template <std::floating_point T>
struct dcnv3_points {
  std::vector<T> grid_x, grid_y;  // [G · P]: (j · dil − c) / W_in · os per slot of a pixel
  std::vector<T> ref_x, ref_y;    // [W_out], [H_out]
  T scale, width_in, height_in, half_width_in, half_height_in, pad_x, pad_y;

  dcnv3_points(const feature_map_shape& in, const dcnv3_params& p, const dcnv3_geometry& g) {
    scale = static_cast<T>(p.offset_scale);
    const std::int64_t in_h = in.height + 2 * p.pad_w, in_w = in.width + 2 * p.pad_h;
    width_in = static_cast<T>(in_w);
    height_in = static_cast<T>(in_h);
    half_width_in = width_in / 2;
    half_height_in = height_in / 2;
    pad_x = static_cast<T>(p.pad_h);
    pad_y = static_cast<T>(p.pad_w);
    const std::int64_t cx = p.dilation_w * (p.kernel_w - 1) / 2, cy = p.dilation_h * (p.kernel_h - 1) / 2;
    const std::int64_t K = p.kernel_h * p.kernel_w, centre = (K - 1) / 2;
    for (std::int64_t grp = 0; grp < p.groups; ++grp)
      for (std::int64_t k = 0; k < K; ++k) {
        if (p.remove_center && k == centre) continue;
        const std::int64_t j = k / p.kernel_h, i = k % p.kernel_h;
        grid_x.push_back(static_cast<T>(j * p.dilation_w - cx) / width_in * scale);
        grid_y.push_back(static_cast<T>(i * p.dilation_h - cy) / height_in * scale);
      }
    for (std::int64_t x = 0; x < g.out_w; ++x)
      ref_x.push_back((static_cast<T>(cx) + T(0.5) + static_cast<T>(x * p.stride_w)) / width_in);
    for (std::int64_t y = 0; y < g.out_h; ++y)
      ref_y.push_back((static_cast<T>(cy) + T(0.5) + static_cast<T>(y * p.stride_h)) / height_in);
  }

  // Writes the unpadded pixel coordinates of the n = G · P slots of output
  // pixel (y, x) from its offsets [G · P · 2].
  void pixel(std::int64_t y, std::int64_t x, const T* off, std::int64_t n, T* px, T* py) const {
    const T rx = ref_x[static_cast<std::size_t>(x)], ry = ref_y[static_cast<std::size_t>(y)];
    const T* gx = grid_x.data();
    const T* gy = grid_y.data();
    for (std::int64_t s = 0; s < n; ++s) {
      px[s] = attention_pixel((rx + gx[s]) + (off[2 * s] * scale) / width_in, half_width_in) - pad_x;
      py[s] = attention_pixel((ry + gy[s]) + (off[2 * s + 1] * scale) / height_in, half_height_in) - pad_y;
    }
  }
};

// Any channel count: per sample the scalar taps (taps.hpp), each channel row
// summed straight into the output.
template <edge_rule RX, std::floating_point T>
void dcnv3_kernel(const T* input, const feature_map_shape& in, const T* offset, const T* mask, T* output,
                  const dcnv3_params& p, const dcnv3_geometry& g, const dcnv3_points<T>& pts, thread_pool& pool) {
  const std::int64_t C = in.channels, Cg = C / p.groups, GP = p.groups * g.points;
  const std::int64_t per_image = g.out_h * g.out_w, pixels = in.batch * per_image;
  for_each_unit(
      pool, (pixels + dcnv3_task - 1) / dcnv3_task, [&](std::int64_t) { return std::vector<T>(2 * GP); },
      [&](std::vector<T>& xy, std::int64_t u) {
        for (std::int64_t q = u * dcnv3_task; q < std::min(pixels, (u + 1) * dcnv3_task); ++q) {
          const std::int64_t n = q / per_image, y = (q % per_image) / g.out_w, x = q % g.out_w;
          const T* image = input + n * in.height * in.width * C;
          pts.pixel(y, x, offset + q * GP * 2, GP, xy.data(), xy.data() + GP);
          T* out = output + q * C;
          std::fill_n(out, C, T(0));
          for (std::int64_t s = 0; s < GP; ++s) {
            const auto taps =
                bilinear_corners<RX, edge_rule::zeros>(xy[s], xy[GP + s], in.width, in.height, C, in.width * C, false);
            if (!taps.any()) continue;
            const std::int64_t c0 = (s / g.points) * Cg;
            const T m = mask[q * GP + s];
            for (int t = 0; t < 4; ++t)
              if (taps.valid[t]) accumulate_row(out + c0, image + taps.offset[t] + c0, m * taps.weight[t], Cg);
          }
        }
      });
}

#if SPHEREOCC_HAS_SIMD
// Returns: whether the vectorised path applies: a group width with a
// register tile, one pixel's samples fit a slot block, offsets fit
// tap_offset_t and map sizes are exact in T.
template <std::size_t Dim, std::floating_point T>
bool dcnv3_fast_path_applies(const feature_map_shape& in, std::int64_t slots_per_pixel) {
  if constexpr (Dim == 0) {
    return false;
  } else {
    const long double exact = std::ldexp(1.0L, std::numeric_limits<T>::digits);
    return slots_per_pixel <= dcnv3_slot_block && in.width <= exact && in.height <= exact &&
           static_cast<long double>(in.height + 1) * static_cast<long double>(in.width) *
                   static_cast<long double>(in.channels) <
               static_cast<long double>(std::numeric_limits<tap_offset_t<T>>::max());
  }
}

// The fast path: deformable attention's (deformable_attention.hpp) with one
// level per image and the groups as heads. Per block of whole pixels, the
// slots' pixel coordinates, then their taps (attention_taps, the mask folded
// into the tap weights), then per pixel and group the register-tile sum.
template <edge_rule RX, std::size_t Dim, std::floating_point T>
void dcnv3_fast(const T* input, const feature_map_shape& in, const T* offset, const T* mask, T* output,
                const dcnv3_params& p, const dcnv3_geometry& g, const dcnv3_points<T>& pts, thread_pool& pool) {
  using offset_t = tap_offset_t<T>;
  constexpr std::int64_t width = xsimd::batch<T>::size;
  alignas(64) static constexpr T zero_row[Dim] = {};
  const std::int64_t C = in.channels, P = g.points, GP = p.groups * P;
  const std::int64_t pixels_per_block = dcnv3_slot_block / GP;
  // Slot constants, periodic in the pixel's G · P slots.
  attention_slots<T> table;
  const auto entries = static_cast<std::size_t>(GP + dcnv3_slot_block + width);
  for (auto* v : {&table.width, &table.height}) v->resize(entries);
  table.row_step.resize(entries);
  table.base.resize(entries);
  for (std::size_t i = 0; i < entries; ++i) {
    table.width[i] = static_cast<T>(in.width);
    table.height[i] = static_cast<T>(in.height);
    table.row_step[i] = static_cast<offset_t>(in.width * C);
    table.base[i] = static_cast<offset_t>((static_cast<std::int64_t>(i) % GP) / P * Dim);
  }
  constexpr auto stride = static_cast<std::size_t>(dcnv3_slot_block + width);
  struct scratch {
    alignas(64) T x[stride], y[stride], a[stride], weight[4 * stride];
    alignas(64) offset_t offset[4 * stride];
    alignas(64) const T* row[4 * stride];
  };
  // Units are tiles of dcnv3_tile_rows output rows by a few blocks of
  // pixels: a tile's samples fall on some twenty input rows of a few dozen
  // pixels, which stay in L2 while the tile is summed, where a run along one
  // output row would sweep ten whole input rows through it.
  const std::int64_t tile_w = pixels_per_block * std::max<std::int64_t>(1, dcnv3_tile_columns / pixels_per_block);
  const std::int64_t tiles_y = (g.out_h + dcnv3_tile_rows - 1) / dcnv3_tile_rows,
                     tiles_x = (g.out_w + tile_w - 1) / tile_w;
  for_each_unit(
      pool, in.batch * tiles_y * tiles_x, [](std::int64_t) { return std::make_unique<scratch>(); },
      [&](std::unique_ptr<scratch>& w, std::int64_t u) {
        const std::int64_t n_img = u / (tiles_y * tiles_x), ty = u / tiles_x % tiles_y, tx = u % tiles_x;
        const T* image = input + n_img * in.height * in.width * C;
        const std::int64_t x_end = std::min(g.out_w, (tx + 1) * tile_w);
        for (std::int64_t y = ty * dcnv3_tile_rows; y < std::min(g.out_h, (ty + 1) * dcnv3_tile_rows); ++y)
          for (std::int64_t x0 = tx * tile_w; x0 < x_end; x0 += pixels_per_block) {
            const std::int64_t q0 = (n_img * g.out_h + y) * g.out_w + x0;
            const std::int64_t count = std::min(pixels_per_block, x_end - x0), n = count * GP;
            const std::int64_t rounded = (n + width - 1) / width * width;
            for (std::int64_t r = 0; r < count; ++r)
              pts.pixel(y, x0 + r, offset + (q0 + r) * GP * 2, GP, w->x + r * GP, w->y + r * GP);
            std::copy_n(mask + q0 * GP, n, w->a);
            for (std::int64_t j = n; j < rounded; ++j) w->x[j] = w->y[j] = w->a[j] = T(0);  // pad lanes
            attention_taps<RX>(w->x, w->y, w->a, static_cast<std::size_t>(rounded), table, 0, w->offset, w->weight,
                               stride, C);
            // The taps' rows, fetched for the whole block before any
            // is summed, so that the misses overlap instead of each
            // sum waiting on the next.
            for (std::int64_t t = 0; t < 4; ++t)
              for (std::int64_t j = 0; j < n; ++j) {
                const offset_t o = w->offset[t * stride + j];
                w->row[t * stride + j] = o >= 0 ? image + o : zero_row;
                __builtin_prefetch(w->row[t * stride + j]);
              }
            for (std::int64_t r = 0; r < count; ++r)
              for (std::int64_t grp = 0; grp < p.groups; ++grp)
                sum_slot_taps<Dim>(w->row, w->weight, stride, static_cast<std::size_t>(r * GP + grp * P),
                                   static_cast<std::size_t>(r * GP + (grp + 1) * P),
                                   output + (q0 + r) * C + grp * static_cast<std::int64_t>(Dim));
          }
      });
}
#endif

}  // namespace detail

// The DCNv3 core described above.
// Precondition: output overlaps no input.
// Throws std::invalid_argument for bad parameters (see dcnv3_output_shape) or
// a span whose size does not match; the output is then untouched.
template <std::floating_point T>
void dcnv3_core(std::span<const T> input, const feature_map_shape& in, std::span<const T> offset,
                std::span<const T> mask, std::span<T> output, const dcnv3_params& params,
                thread_pool& pool = default_pool()) {
  constexpr const char* fn = "dcnv3_core";
  const auto g = dcnv3_output_shape(in, params);
  const std::int64_t pixels = detail::checked_product({in.batch, g.out_h, g.out_w}, fn, "output");
  const std::int64_t GP = detail::checked_product({params.groups, g.points}, fn, "offset");
  detail::require_size(input, in.elements(fn), fn, "input");
  detail::require_size(offset, detail::checked_product({pixels, GP, 2}, fn, "offset"), fn, "offset");
  detail::require_size(mask, detail::checked_product({pixels, GP}, fn, "mask"), fn, "mask");
  detail::require_size(output, detail::checked_product({pixels, in.channels}, fn, "output"), fn, "output");
  if (pixels == 0) return;
  const detail::dcnv3_points<T> pts(in, params, g);
  const auto with_rule = [&]<edge_rule RX>() {
    const auto run = [&]<std::size_t Dim>() {
#if SPHEREOCC_HAS_SIMD
      if (detail::dcnv3_fast_path_applies<Dim, T>(in, GP)) {
        if constexpr (Dim > 0)
          detail::dcnv3_fast<RX, Dim>(input.data(), in, offset.data(), mask.data(), output.data(), params, g, pts,
                                      pool);
        return;
      }
#endif
      detail::dcnv3_kernel<RX>(input.data(), in, offset.data(), mask.data(), output.data(), params, g, pts, pool);
    };
    // InternImage's group width is 16 at every stage; the others of common
    // configurations get register tiles too.
    switch (in.channels / params.groups) {
      case 8: run.template operator()<8>(); break;
      case 16: run.template operator()<16>(); break;
      case 32: run.template operator()<32>(); break;
      case 64: run.template operator()<64>(); break;
      default: run.template operator()<0>(); break;
    }
  };
  if (params.padding.x == edge_rule::wrap) with_rule.template operator()<edge_rule::wrap>();
  else with_rule.template operator()<edge_rule::zeros>();
}

}  // namespace sphereocc
