// Modulated deformable convolution (DCNv2), forward: mmcv's
// ModulatedDeformConv2d / modulated_deform_conv2d and
// torchvision.ops.deform_conv2d(..., mask), channels-last.
//
// Layouts (row-major):
//   input   [N, H, W, C]
//   offset  [N, H_out, W_out, G_d · K · 2]  per pixel, mmcv's channel order:
//           deform group d, kernel tap k = i · k_w + j (i the row), then
//           (Δy, Δx), i.e. channel (d · K + k) · 2 + {0: Δy, 1: Δx}
//   mask    [N, H_out, W_out, G_d · K]      channel d · K + k, applied as
//           given (mmcv's ModulatedDeformConv2dPack takes a sigmoid first)
//   weight  [C_out, k_h, k_w, C / groups]   (OHWI; weights_oihw_to_ohwi
//           converts PyTorch's [C_out, C / groups, k_h, k_w])
//   bias    [C_out], or empty for none
//   output  [N, H_out, W_out, C_out]
// with K = k_h · k_w, H_out = (H + 2 pad_h − dil_h (k_h − 1) − 1) / stride_h + 1
// (likewise W_out). torchvision's offset and mask channels are the same as
// mmcv's (tests/sampling/deformable_conv_test.cpp checks both against one
// oracle), moved here from the channel axis to the last axis.
//
// Tap k of output pixel (y, x) in deform group d samples the channels of d
// (C / G_d of them) bilinearly at
//   (y · stride_h − pad_h + i · dil_h + Δy,  x · stride_w − pad_w + j · dil_w + Δx)
// in pixel-index coordinates (sampling/padding.hpp) with zero padding — mmcv's
// rule: a sample contributes only when −1 < y < H and −1 < x < W — and
// multiplies the result by the mask (an outside sample is 0 · mask, so a NaN
// mask gives NaN, as in mmcv and torchvision). The sampled columns then meet
// the weights in a matrix product per group (detail/panel_gemm.hpp), or
// with `bf16` set (float only, where detail::bf16_supported()) in bf16:
// columns and weights rounded to bf16, the sums in float
// (detail/bf16_gemm.hpp).
//
// Workspace (deformable_conv_workspace_size): the weights packed for the
// product, then per thread one block of columns and the product's scratch. Threads: output pixels go in
// fixed blocks of deformable_conv_block, dealt to the threads in turn, so
// results are bit-identical for any thread count. No other allocation.
#pragma once

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/bf16_gemm.hpp"
#include "sphereocc/detail/panel_gemm.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/detail/lanes.hpp"
#include "sphereocc/sampling/detail/schedule.hpp"
#include "sphereocc/sampling/detail/taps.hpp"
#include "sphereocc/sampling/feature_map.hpp"

namespace sphereocc {

struct deformable_conv_params {
  std::int64_t out_channels = 0;
  std::int64_t kernel_h = 3, kernel_w = 3;
  std::int64_t stride_h = 1, stride_w = 1;
  std::int64_t pad_h = 1, pad_w = 1;
  std::int64_t dilation_h = 1, dilation_w = 1;
  std::int64_t groups = 1;
  std::int64_t deform_groups = 1;
  bool bf16 = false;  // the product in bf16 (see the header)
};

// Output pixels per block: one block's columns (K · C values each) are built
// and multiplied at once.
inline constexpr std::int64_t deformable_conv_block = 128;

namespace detail {

struct conv_geometry {
  std::int64_t out_h, out_w, taps, columns;  // columns = K · C per output pixel
};

// Returns: the output size and column width.
// Throws std::invalid_argument for a non-positive kernel, stride, dilation,
// channel or group count or input height or width, negative padding, channel
// counts not divisible by groups and deform groups, a kernel larger than the
// padded input, or overflowing sizes.
inline conv_geometry conv_shape(const feature_map_shape& in, const deformable_conv_params& p, const char* fn) {
  in.elements(fn);
  const std::pair<std::int64_t, const char*> positive[] = {{p.kernel_h, "kernel_h"},
                                                           {p.kernel_w, "kernel_w"},
                                                           {p.stride_h, "stride_h"},
                                                           {p.stride_w, "stride_w"},
                                                           {p.dilation_h, "dilation_h"},
                                                           {p.dilation_w, "dilation_w"},
                                                           {p.groups, "groups"},
                                                           {p.deform_groups, "deform_groups"},
                                                           {p.out_channels, "out_channels"},
                                                           {in.channels, "input channels"},
                                                           {in.height, "input height"},
                                                           {in.width, "input width"}};
  for (const auto& [v, what] : positive) require_positive(v, fn, what);
  if (p.pad_h < 0 || p.pad_w < 0) throw std::invalid_argument(std::string(fn) + ": negative padding");
  if (in.channels % p.groups || p.out_channels % p.groups || in.channels % p.deform_groups)
    throw std::invalid_argument(std::string(fn) + ": " + std::to_string(in.channels) + " input and " +
                                std::to_string(p.out_channels) + " output channels do not split into " +
                                std::to_string(p.groups) + " groups and " + std::to_string(p.deform_groups) +
                                " deform groups");
  const std::int64_t span_h = checked_product({p.dilation_h, p.kernel_h - 1}, fn, "kernel") + 1;
  const std::int64_t span_w = checked_product({p.dilation_w, p.kernel_w - 1}, fn, "kernel") + 1;
  const std::int64_t reach_h = in.height + 2 * p.pad_h - span_h, reach_w = in.width + 2 * p.pad_w - span_w;
  if (reach_h < 0 || reach_w < 0)
    throw std::invalid_argument(std::string(fn) + ": the kernel does not fit the padded " + std::to_string(in.height) +
                                " x " + std::to_string(in.width) + " input");
  const std::int64_t taps = checked_product({p.kernel_h, p.kernel_w}, fn, "kernel");
  return {reach_h / p.stride_h + 1, reach_w / p.stride_w + 1, taps,
          checked_product({taps, in.channels}, fn, "columns")};
}

}  // namespace detail

namespace detail {

// Returns: the elements of the packed weights of all groups.
template <class T>
std::int64_t packed_weights_size(const deformable_conv_params& p, const conv_geometry& g, std::int64_t channels) {
  return p.groups * packed_size<T>(p.out_channels / p.groups, g.taps * (channels / p.groups));
}

// Returns: the elements of one thread's lane: a block of columns, the
// product's scratch and, in bf16, a group's columns as bf16 pairs (the packed
// bf16 weights fit the float weights' space). Throws as checked_product.
template <class T>
std::int64_t lane_size(const deformable_conv_params& p, const conv_geometry& g, const char* fn) {
  return checked_product({deformable_conv_block, g.columns}, fn, "workspace") +
         gemm_scratch_size<T>(deformable_conv_block) +
         (p.bf16 ? deformable_conv_block * ((g.columns / p.groups + 1) / 2) : 0);
}

}  // namespace detail

// Returns: the workspace deformable_conv2d<T> needs, in elements of T: the
// packed weights, and per thread of the pool that will run it one block of
// columns and the product's scratch.
// Throws std::invalid_argument as deformable_conv2d does for bad shapes.
template <std::floating_point T>
std::int64_t deformable_conv_workspace_size(const feature_map_shape& input, const deformable_conv_params& params,
                                            std::size_t threads) {
  constexpr const char* fn = "deformable_conv_workspace_size";
  const auto g = detail::conv_shape(input, params, fn);
  const std::int64_t per_thread = detail::lane_size<T>(params, g, fn);
  const std::int64_t columns = detail::checked_product(
      {static_cast<std::int64_t>(std::max<std::size_t>(threads, 1)), per_thread}, fn, "workspace");
  std::int64_t total = 0;
  if (__builtin_add_overflow(columns, detail::packed_weights_size<T>(params, g, input.channels), &total))
    throw std::invalid_argument(std::string(fn) + ": workspace has more than 2^63 elements");
  return total;
}

// Writes PyTorch's [C_out, C_in, k_h, k_w] weights as [C_out, k_h, k_w, C_in]
// (C_in per group). Throws std::invalid_argument when a span size does not
// match or an extent is negative.
template <std::floating_point T>
void weights_oihw_to_ohwi(std::span<const T> oihw, std::int64_t out_channels, std::int64_t in_channels,
                          std::int64_t kernel_h, std::int64_t kernel_w, std::span<T> ohwi) {
  constexpr const char* fn = "weights_oihw_to_ohwi";
  const std::int64_t n = detail::checked_product({out_channels, in_channels, kernel_h, kernel_w}, fn, "weights");
  detail::require_size(oihw, n, fn, "oihw");
  detail::require_size(ohwi, n, fn, "ohwi");
  for (std::int64_t o = 0; o < out_channels; ++o)
    for (std::int64_t c = 0; c < in_channels; ++c)
      for (std::int64_t k = 0; k < kernel_h * kernel_w; ++k)
        ohwi[static_cast<std::size_t>((o * kernel_h * kernel_w + k) * in_channels + c)] =
            oihw[static_cast<std::size_t>((o * in_channels + c) * kernel_h * kernel_w + k)];
}

// The modulated deformable convolution described above.
// Non-finite offsets: the sample reads nothing (0 · mask); huge offsets fall
// outside the map; NaN or Inf in input, mask or weights propagate. Empty
// batches write nothing.
// Precondition: output overlaps no input; workspace holds at least
// deformable_conv_workspace_size(input, params, pool.size()) elements.
// Throws std::invalid_argument for bad parameters (see detail::conv_shape), a
// span whose size does not match, a workspace too small, or bf16 for double
// or where detail::bf16_supported() is false; the output is then untouched.
template <std::floating_point T>
void deformable_conv2d(std::span<const T> input, const feature_map_shape& in, std::span<const T> offset,
                       std::span<const T> mask, std::span<const T> weight, std::span<const T> bias, std::span<T> output,
                       const deformable_conv_params& p, std::span<T> workspace, thread_pool& pool = default_pool()) {
  constexpr const char* fn = "deformable_conv2d";
  const auto g = detail::conv_shape(in, p, fn);
  const std::int64_t pixels = detail::checked_product({in.batch, g.out_h, g.out_w}, fn, "output");
  const std::int64_t C = in.channels, K = g.taps, Cg = C / p.groups, Cd = C / p.deform_groups;
  const std::int64_t Co = p.out_channels, Cog = Co / p.groups;
  detail::require_size(input, in.elements(fn), fn, "input");
  detail::require_size(offset, detail::checked_product({pixels, p.deform_groups, K, 2}, fn, "offset"), fn, "offset");
  detail::require_size(mask, detail::checked_product({pixels, p.deform_groups, K}, fn, "mask"), fn, "mask");
  detail::require_size(weight, detail::checked_product({Co, K, Cg}, fn, "weight"), fn, "weight");
  if (!bias.empty()) detail::require_size(bias, Co, fn, "bias");
  detail::require_size(output, detail::checked_product({pixels, Co}, fn, "output"), fn, "output");
  const std::int64_t needed = deformable_conv_workspace_size<T>(in, p, pool.size());
  if (static_cast<std::int64_t>(workspace.size()) < needed)
    throw std::invalid_argument(std::string(fn) + ": workspace has " + std::to_string(workspace.size()) +
                                " elements, it needs " + std::to_string(needed));
  if (p.bf16 && !(std::is_same_v<T, float> && detail::bf16_supported()))
    throw std::invalid_argument(std::string(fn) + ": bf16 needs float data and a CPU with AVX-512 BF16");
  if (pixels == 0) return;

  // Workspace: packed weights of each group, then the threads' column blocks
  // (and in bf16 their converted rows).
  const std::int64_t depth = K * Cg, per_group = detail::packed_size<T>(Cog, depth);
  const std::int64_t panels = per_group / (detail::panel_width<T> * depth), pairs = (depth + 1) / 2;
  T* packed = workspace.data();
  const auto packed_words = [&](std::int64_t grp) {
    return reinterpret_cast<std::uint32_t*>(packed + grp * per_group);
  };
  detail::for_each_unit(
      pool, p.groups * panels, [](std::int64_t) { return 0; },
      [&](int, std::int64_t u) {
        const std::int64_t grp = u / panels, panel = u % panels;
        if constexpr (std::is_same_v<T, float>)
          if (p.bf16) {
            detail::pack_panels_bf16(weight.data() + grp * Cog * depth, 1, depth, Cog, 1, depth, panel, panel + 1,
                                     packed_words(grp));
            return;
          }
        detail::pack_panels(weight.data() + grp * Cog * depth, depth, Cog, depth, panel, panel + 1,
                            packed + grp * per_group);
      });
  const std::int64_t per_image = g.out_h * g.out_w,
                     blocks = (pixels + deformable_conv_block - 1) / deformable_conv_block;
  const std::int64_t lane_size = detail::lane_size<T>(p, g, fn);
  const auto lane_columns = [&](std::int64_t lane) { return packed + p.groups * per_group + lane * lane_size; };
  detail::for_each_unit(pool, blocks, lane_columns, [&](T* columns, std::int64_t b) {
    const std::int64_t p0 = b * deformable_conv_block, rows = std::min(deformable_conv_block, pixels - p0);
    // Columns: row r = output pixel p0 + r, [group][tap][channel of group].
    for (std::int64_t r = 0; r < rows; ++r) {
      const std::int64_t q = p0 + r, n = q / per_image, oy = (q % per_image) / g.out_w, ox = q % g.out_w;
      const T* image = input.data() + n * in.height * in.width * C;
      const T* off = offset.data() + q * p.deform_groups * K * 2;
      const T* msk = mask.data() + q * p.deform_groups * K;
      T* col = columns + r * g.columns;
      for (std::int64_t d = 0; d < p.deform_groups; ++d)
        for (std::int64_t k = 0; k < K; ++k) {
          const std::int64_t i = k / p.kernel_w, j = k % p.kernel_w;
          const T y = static_cast<T>(oy * p.stride_h - p.pad_h + i * p.dilation_h) + off[(d * K + k) * 2];
          const T x = static_cast<T>(ox * p.stride_w - p.pad_w + j * p.dilation_w) + off[(d * K + k) * 2 + 1];
          const auto taps = detail::bilinear_corners<edge_rule::zeros, edge_rule::zeros>(x, y, in.width, in.height, C,
                                                                                         in.width * C, false);
          // The deform group's channels, split where they cross a group.
          for (std::int64_t c = d * Cd; c < (d + 1) * Cd;) {
            const std::int64_t group = c / Cg, end = std::min((d + 1) * Cd, (group + 1) * Cg);
            const T* rows4[4] = {image + taps.offset[0] + c, image + taps.offset[1] + c, image + taps.offset[2] + c,
                                 image + taps.offset[3] + c};
            detail::blend_taps(col + (group * K + k) * Cg + (c - group * Cg), rows4, taps.weight, taps.valid, end - c,
                               msk[d * K + k]);
            c = end;
          }
        }
    }
    for (std::int64_t grp = 0; grp < p.groups; ++grp) {
      if constexpr (std::is_same_v<T, float>)
        if (p.bf16) {
          auto* words = reinterpret_cast<std::uint32_t*>(columns + deformable_conv_block * g.columns);
          for (std::int64_t r = 0; r < rows; ++r)
            detail::convert_bf16(columns + r * g.columns + grp * depth, depth, words + r * pairs);
          detail::bf16_panel_gemm(words, pairs, rows, packed_words(grp), Cog, pairs,
                                  output.data() + p0 * Co + grp * Cog, Co);
          continue;
        }
      detail::panel_gemm(columns + grp * depth, g.columns, rows, packed + grp * per_group, Cog, depth,
                         output.data() + p0 * Co + grp * Cog, Co, columns + deformable_conv_block * g.columns);
    }
    if (!bias.empty())
      for (std::int64_t r = 0; r < rows; ++r)
        for (std::int64_t o = 0; o < Co; ++o) output[static_cast<std::size_t>((p0 + r) * Co + o)] += bias[o];
  });
}

}  // namespace sphereocc
