// Convolutions and the k2 s2 transposed convolution over channels-last
// tensors as implicit GEMM on the packed-panel microkernel
// (detail/panel_gemm.hpp).
//
// Layouts: input [N][S0]..[S(R-1)][C_in], output [N][O0]..[O(R-1)][C_out],
// weight [K0]..[K(R-1)][C_in / groups][C_out] (tap-major; PyTorch's
// [C_out][C_in/g][K...] is converted at load), bias [C_out] or none.
// O_d = (S_d + 2·pad_d − dil_d·(K_d − 1) − 1) / stride_d + 1, zero padding.
//
// The weights are packed once, before any run (pack_conv_weights; the
// executor does it at construction), into panels of panel_width output
// channels per group. Output pixels go in units of whole register tiles,
// as many per thread, each thread taking one contiguous run of units
// (neighbouring pixels share input rows in its caches). Within a unit the
// reduction over taps × C_in/g runs in depth chunks of whole taps
// (or of 256 channels of one tap), and every register tile reads its A rows
// in place: one pointer per output pixel and tap into the input, or to a row
// of zeros where the tap falls in the padding. No patch is gathered and no
// im2col buffer exists; the kernels need no scratch. The bias is the
// accumulators' initial value, so the output is written once per chunk and
// never zero-filled. An epilogue (a residual to add, then ReLU) is applied
// to each register tile's rows right after its last chunk is stored, while
// they are in L1: no separate pass over the output.
//
// Precision bf16 (opt-in, where detail::bf16_supported()): the weights are
// packed as bf16 pairs (detail/bf16_gemm.hpp), each tap's C_in/g padded to
// an even count; per depth chunk the unit's A rows are converted to bf16 on
// the thread's stack (round to nearest even) and the products accumulate in
// float. Everything outside the products stays float.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/bf16_gemm.hpp"
#include "sphereocc/detail/panel_gemm.hpp"
#include "sphereocc/runtime/precision.hpp"

namespace sphereocc::rt::kernels {

template <std::size_t R>
struct conv_problem {
  std::int64_t batch = 1;
  std::array<std::int64_t, R> in{}, kernel{}, stride{}, padding{}, dilation{};
  std::int64_t c_in = 0, c_out = 0, groups = 1;

  std::array<std::int64_t, R> out() const {
    std::array<std::int64_t, R> o{};
    for (std::size_t d = 0; d < R; ++d)
      o[d] = (in[d] + 2 * padding[d] - dilation[d] * (kernel[d] - 1) - 1) / stride[d] + 1;
    return o;
  }
  std::int64_t taps() const {
    std::int64_t t = 1;
    for (auto k : kernel) t *= k;
    return t;
  }
  std::int64_t out_pixels() const {
    std::int64_t p = batch;
    for (auto o : out()) p *= o;
    return p;
  }

  // Throws std::invalid_argument naming `what` for a problem without output
  // or with inconsistent channels.
  void validate(const std::string& what) const {
    if (groups < 1 || c_in % groups != 0 || c_out % groups != 0)
      throw std::invalid_argument(what + ": channels " + std::to_string(c_in) + " -> " + std::to_string(c_out) +
                                  " are not divisible by groups " + std::to_string(groups));
    for (std::size_t d = 0; d < R; ++d) {
      if (kernel[d] < 1 || stride[d] < 1 || dilation[d] < 1 || padding[d] < 0)
        throw std::invalid_argument(what + ": kernel, stride and dilation must be positive, padding >= 0");
      if (out()[d] < 1) throw std::invalid_argument(what + ": input too small for the kernel");
    }
  }
};

using sphereocc::detail::bf16_supported;

// What a convolution's write-back applies to its result, in this order: the
// residual (a tensor laid out as the output, read at the element's offset),
// then ReLU (x < 0 ? 0 : x: NaN stays NaN, as the relu op). The result is
// bit-identical to the separate add and relu ops.
struct epilogue {
  const float* residual = nullptr;
  bool relu = false;

  bool active() const { return residual || relu; }
  // Applies it to n values at `at`, which lie at offset at − out of the output.
  void apply(float* at, std::int64_t n, const float* out) const {
    const float* res = residual ? residual + (at - out) : nullptr;
    for (std::int64_t j = 0; j < n; ++j) {
      float v = at[j];
      if (res) v += res[j];
      at[j] = relu && v < 0.0f ? 0.0f : v;
    }
  }
};

// Weights in the microkernel's packed form (a view): `blocks` independent
// depth × cols matrices — a convolution's groups, or the 8 output taps of a
// transposed convolution — each as ceil(cols / width) panels
// [panel][rows][width], zero-padded. In float, rows = depth. In bf16
// (segment > 0) the depth is depth / segment segments (taps) of `segment`
// each, and a row is a word of two bf16 of one segment, each segment padded
// to an even depth: rows = depth / segment · ceil(segment / 2).
struct packed_weights {
  static constexpr std::int64_t width = sphereocc::detail::panel_width<float>;
  const float* data = nullptr;
  std::int64_t blocks = 0, depth = 0, cols = 0, segment = 0;

  bool bf16() const { return segment > 0; }
  std::int64_t rows() const { return bf16() ? depth / segment * ((segment + 1) / 2) : depth; }
  std::int64_t panels() const { return (cols + width - 1) / width; }
  std::int64_t block_floats() const { return panels() * rows() * width; }
  // Floats of storage (in bf16, 32-bit words of two values).
  std::int64_t floats() const { return blocks * block_floats(); }
  // Returns: panel p of block b from row k0 on.
  const float* panel(std::int64_t b, std::int64_t p, std::int64_t k0) const {
    return data + b * block_floats() + (p * rows() + k0) * width;
  }
  const std::uint32_t* words(std::int64_t b, std::int64_t p, std::int64_t k0) const {
    return reinterpret_cast<const std::uint32_t*>(panel(b, p, k0));
  }
};

// Segments narrower than this stay float in precision bf16: their A rows
// would be converted a few values per call (the stem's 3 channels per tap
// ran slower in bf16 than in float).
inline constexpr std::int64_t bf16_min_segment = 16;

// The layout of `blocks` depth × cols matrices whose depth is segments of
// `segment` rows (a convolution's taps), in precision `pr` (float for
// segments narrower than bf16_min_segment).
inline packed_weights weight_layout(std::int64_t blocks, std::int64_t depth, std::int64_t cols, std::int64_t segment,
                                    precision pr) {
  return {nullptr, blocks, depth, cols, pr == precision::bf16 && segment >= bf16_min_segment ? segment : 0};
}

// Packs `blocks` matrices, element (k, j) of block b at
// w[b · block_stride + k · row_stride + j], into dst (l.floats() floats) in
// layout l.
inline packed_weights pack_weights(const float* w, std::int64_t block_stride, std::int64_t row_stride, packed_weights l,
                                   float* dst) {
  l.data = dst;
  for (std::int64_t b = 0; b < l.blocks; ++b) {
    float* to = dst + b * l.block_floats();
    if (l.bf16())
      sphereocc::detail::pack_panels_bf16(w + b * block_stride, row_stride, 1, l.cols, l.depth / l.segment, l.segment,
                                          0, l.panels(), reinterpret_cast<std::uint32_t*>(to));
    else
      sphereocc::detail::pack_panels_strided(w + b * block_stride, row_stride, std::int64_t{1}, l.cols, l.depth,
                                             std::int64_t{0}, l.panels(), to);
  }
  return l;
}

// The packed form of a convolution weight [K..][C_in/g][C_out]: one block
// per group, taps × C_in/g deep, C_out/g wide.
template <std::size_t R>
packed_weights conv_weight_layout(const conv_problem<R>& p, precision pr = precision::f32) {
  return weight_layout(p.groups, p.taps() * (p.c_in / p.groups), p.c_out / p.groups, p.c_in / p.groups, pr);
}
template <std::size_t R>
packed_weights pack_conv_weights(const conv_problem<R>& p, const float* w, float* dst, precision pr = precision::f32) {
  const auto l = conv_weight_layout(p, pr);
  return pack_weights(w, l.cols, p.c_out, l, dst);
}

// The packed form of a ConvTranspose3d k2 s2 weight [C_in][2][2][2][C_out]:
// one block per output tap (a, b, c), C_in deep, C_out wide.
inline packed_weights conv_transpose_weight_layout(std::int64_t c_in, std::int64_t c_out,
                                                   precision pr = precision::f32) {
  return weight_layout(8, c_in, c_out, c_in, pr);
}
inline packed_weights pack_conv_transpose_weights(std::int64_t c_in, std::int64_t c_out, const float* w, float* dst,
                                                  precision pr = precision::f32) {
  return pack_weights(w, c_out, 8 * c_out, conv_transpose_weight_layout(c_in, c_out, pr), dst);
}

namespace detail {

inline constexpr std::int64_t mr = sphereocc::detail::tile_rows<float>;
inline constexpr std::int64_t nr = sphereocc::detail::panel_width<float>;
inline constexpr std::int64_t depth_block = sphereocc::detail::gemm_depth_block;
// Rows of one unit of work at most, and segments of one depth chunk at most:
// a thread's table of A row pointers for a unit is max_unit × max_segments.
inline constexpr std::int64_t max_unit = 16 * mr;
inline constexpr std::int64_t max_segments = 16;
// The A row of a tap that falls in the padding.
inline constexpr float zero_row[depth_block] = {};

// The reduction of a block: `segments` segments (taps) of `seg_depth` each,
// cut into chunks of whole segments (at most max_segments, at most
// depth_block deep) or, when seg_depth > depth_block, into depth_block-deep
// slices of one segment.
struct chunking {
  std::int64_t segments, seg_depth, per_chunk, slices;
  chunking(std::int64_t segments_, std::int64_t seg_depth_)
      : segments(segments_),
        seg_depth(seg_depth_),
        per_chunk(seg_depth_ == 0             ? max_segments
                  : seg_depth_ <= depth_block ? std::min(depth_block / seg_depth_, max_segments)
                                              : 1),
        slices(seg_depth_ <= depth_block ? 1 : (seg_depth_ + depth_block - 1) / depth_block) {}
  std::int64_t count() const { return (segments + per_chunk - 1) / per_chunk * slices; }
  struct chunk {
    std::int64_t first, count, offset, depth;  // segments [first, first + count), channels [offset, offset + depth)
  };
  chunk at(std::int64_t i) const {
    const std::int64_t s = i / slices * per_chunk, slice = i % slices;
    const std::int64_t offset = slice * depth_block;
    return {s, std::min(per_chunk, segments - s), offset, std::min(seg_depth - offset, depth_block)};
  }
};

// One unit of a product: C rows [u0, u0 + n), n ≤ max_unit, for every
// block. Per block and depth chunk, fill(row0, m, block, chunk, table) sets
// table[s · mr + r] of each register tile to the A row of row row0 + r for
// the chunk's segment s (already advanced to the chunk's channel offset);
// then each panel (depth_block × panel_width weights, in L1) meets every
// tile of the unit (A in L2). c_row(row, block) is where row's output of the
// block starts. Every element's sum runs over k in the same order whatever
// the unit, so how rows are cut into units changes no bit of the result.
// With an active epilogue `ep`, each tile's rows get it after the last chunk
// (out: the output's start, for the residual's offsets).
template <class Fill, class CRow>
void gemm_unit(std::int64_t u0, std::int64_t n, const chunking& ch, const packed_weights& w, const float* bias,
               std::int64_t bias_block_stride, Fill& fill, CRow& c_row, const epilogue& ep = {},
               const float* out = nullptr) {
  constexpr std::int64_t tile_table = max_segments * mr;
  std::array<const float*, max_unit / mr * tile_table> table;
  std::array<float*, max_unit> base;
  // bf16: the chunk's A rows of the unit as bf16 pairs (a chunk's
  // segments are at most depth_block values, each padded to even), and
  // their table.
  constexpr std::int64_t max_row_words = depth_block / 2 + max_segments;
  std::array<std::uint32_t, max_unit * max_row_words> words;
  std::array<const std::uint32_t*, max_unit / mr * tile_table> word_table;
  const std::int64_t unit_tiles = (n + mr - 1) / mr, panels = w.panels(), chunks = ch.count();
  const std::int64_t seg_rows = w.bf16() ? (ch.seg_depth + 1) / 2 : ch.seg_depth;
  for (std::int64_t b = 0; b < w.blocks; ++b) {
    const float* block_bias = bias ? bias + b * bias_block_stride : nullptr;
    for (std::int64_t r = 0; r < n; ++r) base[static_cast<std::size_t>(r)] = c_row(u0 + r, b);
    for (std::int64_t ci = 0; ci < chunks; ++ci) {
      const auto c = ch.at(ci);
      const std::int64_t depth = w.bf16() ? (c.depth + 1) / 2 : c.depth;
      const std::int64_t k0 = c.first * seg_rows + (w.bf16() ? c.offset / 2 : c.offset);
      for (std::int64_t t = 0; t < unit_tiles; ++t) {
        const std::int64_t m = std::min(mr, n - t * mr);
        const float** tile = table.data() + t * tile_table;
        fill(u0 + t * mr, m, b, c, tile);
        for (std::int64_t s = 0; w.bf16() && s < c.count; ++s)
          for (std::int64_t r = 0; r < m; ++r) {
            std::uint32_t* row = words.data() + ((t * mr + r) * c.count + s) * depth;
            sphereocc::detail::convert_bf16(tile[s * mr + r], c.depth, row);
            word_table[static_cast<std::size_t>(t * tile_table + s * mr + r)] = row;
          }
      }
      for (std::int64_t p = 0; p < panels; ++p) {
        const std::int64_t cols = std::min(nr, w.cols - p * nr);
        alignas(64) float tail[nr] = {};
        const float* init = nullptr;
        if (ci == 0) {
          if (!block_bias) {
            init = sphereocc::detail::zero_row<float>;
          } else if (cols == nr) {
            init = block_bias + p * nr;
          } else {
            std::copy_n(block_bias + p * nr, cols, tail);
            init = tail;
          }
        }
        for (std::int64_t t = 0; t < unit_tiles; ++t) {
          const std::int64_t m = std::min(mr, n - t * mr);
          float* rows[mr];
          for (std::int64_t r = 0; r < m; ++r) rows[r] = base[static_cast<std::size_t>(t * mr + r)] + p * nr;
          if (w.bf16())
            sphereocc::detail::bf16_gemm_tile_rows(m, word_table.data() + t * tile_table, c.count, depth,
                                                   w.words(b, p, k0), rows, cols, init);
          else
            sphereocc::detail::gemm_tile_rows(m, table.data() + t * tile_table, c.count, depth, w.panel(b, p, k0), rows,
                                              cols, init);
          if (ep.active() && ci == chunks - 1)
            for (std::int64_t r = 0; r < m; ++r) ep.apply(rows[r], cols, out);
        }
      }
    }
  }
}

// How `items` items (register tiles, Winograd tiles) are cut into units of
// at most per_unit: a multiple of `threads` units, so that every thread
// gets as many, spread evenly; unit u is items [first(u), first(u + 1)).
struct unit_split {
  std::int64_t items, units;
  unit_split(std::int64_t items_, std::int64_t threads, std::int64_t per_unit)
      : items(items_), units(threads * ((items_ + threads * per_unit - 1) / (threads * per_unit))) {}
  std::int64_t first(std::int64_t u) const { return u * items / units; }
};

// The tile loop of every product here: C rows [0, rows) in units
// (unit_split), contiguous runs of units per thread, each a gemm_unit.
template <class Fill, class CRow>
void tiled_gemm(std::int64_t rows, const chunking& ch, const packed_weights& w, const float* bias,
                std::int64_t bias_block_stride, Fill&& fill, CRow&& c_row, thread_pool& pool, const epilogue& ep = {},
                const float* out = nullptr) {
  const unit_split split((rows + mr - 1) / mr, static_cast<std::int64_t>(pool.size()), max_unit / mr);
  pool.parallel_for(static_cast<std::size_t>(split.units), [&](std::size_t first, std::size_t last) {
    for (auto u = static_cast<std::int64_t>(first); u < static_cast<std::int64_t>(last); ++u) {
      const std::int64_t u0 = std::min(rows, split.first(u) * mr);
      gemm_unit(u0, std::min(rows, split.first(u + 1) * mr) - u0, ch, w, bias, bias_block_stride, fill, c_row, ep, out);
    }
  });
}

}  // namespace detail

// out = ep(conv(x, w) + bias), w packed by pack_conv_weights(p, ...).
// Precondition: validate() passed; the buffers have the sizes of the layouts
// above. NaN and Inf propagate through the sums.
template <std::size_t R>
void conv(const conv_problem<R>& p, const float* x, const packed_weights& w, const float* bias, float* out,
          thread_pool& pool, const epilogue& ep = {}) {
  const auto o = p.out();
  const std::int64_t cig = p.c_in / p.groups, cog = p.c_out / p.groups;
  std::array<std::int64_t, R> in_stride{}, tap_count{};
  in_stride[R - 1] = p.c_in;
  tap_count[R - 1] = 1;
  for (std::size_t d = R - 1; d > 0; --d) {
    in_stride[d - 1] = in_stride[d] * p.in[d];
    tap_count[d - 1] = tap_count[d] * p.kernel[d];
  }
  const std::int64_t image = in_stride[0] * p.in[0];
  const detail::chunking ch(p.taps(), cig);
  detail::tiled_gemm(
      p.out_pixels(), ch, w, bias, cog,
      [&](std::int64_t row0, std::int64_t n, std::int64_t g, const detail::chunking::chunk& c, const float** table) {
        // The chunk's taps: offsets along each axis (dilation applied), their
        // offset in the input, and their range along each axis.
        std::array<std::array<std::int64_t, R>, detail::max_segments> reach;
        std::array<std::int64_t, detail::max_segments> tap_offset{};
        std::array<std::int64_t, R> reach_lo, reach_hi;
        reach_lo.fill(std::numeric_limits<std::int64_t>::max());
        reach_hi.fill(std::numeric_limits<std::int64_t>::min());
        for (std::int64_t s = 0; s < c.count; ++s) {
          std::int64_t k = c.first + s;
          for (std::size_t d = 0; d < R; ++d) {
            const std::int64_t kd = k / tap_count[d];
            k -= kd * tap_count[d];
            const std::int64_t reach_d = kd * p.dilation[d];
            reach[static_cast<std::size_t>(s)][d] = reach_d;
            tap_offset[static_cast<std::size_t>(s)] += reach_d * in_stride[d];
            reach_lo[d] = std::min(reach_lo[d], reach_d);
            reach_hi[d] = std::max(reach_hi[d], reach_d);
          }
        }
        // Output coordinates of row0, then stepped row by row.
        std::array<std::int64_t, R> at{};
        std::int64_t rest = row0;
        for (std::size_t d = R; d-- > 0;) {
          at[d] = rest % o[d];
          rest /= o[d];
        }
        std::int64_t batch = rest;
        for (std::int64_t r = 0; r < n; ++r) {
          const float* pixel = x + batch * image + g * cig + c.offset;
          std::array<std::int64_t, R> corner{};
          std::int64_t corner_offset = 0;
          bool interior = true;  // every tap of the chunk inside the input
          for (std::size_t d = 0; d < R; ++d) {
            corner[d] = at[d] * p.stride[d] - p.padding[d];
            corner_offset += corner[d] * in_stride[d];
            interior = interior && corner[d] + reach_lo[d] >= 0 && corner[d] + reach_hi[d] < p.in[d];
          }
          for (std::int64_t s = 0; interior && s < c.count; ++s)
            table[s * detail::mr + r] = pixel + corner_offset + tap_offset[static_cast<std::size_t>(s)];
          for (std::int64_t s = 0; !interior && s < c.count; ++s) {
            std::int64_t offset = 0;
            bool inside = true;
            for (std::size_t d = 0; d < R; ++d) {
              const std::int64_t id = corner[d] + reach[static_cast<std::size_t>(s)][d];
              inside = inside && id >= 0 && id < p.in[d];
              offset += id * in_stride[d];
            }
            table[s * detail::mr + r] = inside ? pixel + offset : detail::zero_row;
          }
          for (std::size_t d = R; d-- > 0;) {
            if (++at[d] < o[d]) break;
            at[d] = 0;
            if (d == 0) ++batch;
          }
        }
      },
      [&](std::int64_t row, std::int64_t g) { return out + row * p.c_out + g * cog; }, pool, ep, out);
}

// ConvTranspose3d with kernel 2, stride 2, no padding: every input voxel
// writes its own 2×2×2 output block. Layouts: x [N][D0][D1][D2][C_in],
// w [C_in][2][2][2][C_out] packed by pack_conv_transpose_weights, out
// [N][2·D0][2·D1][2·D2][C_out]. The product of each output tap is stored
// straight into its strided output rows.
inline void conv_transpose3d_k2s2(std::int64_t batch, std::array<std::int64_t, 3> in, std::int64_t c_in,
                                  std::int64_t c_out, const float* x, const packed_weights& w, const float* bias,
                                  float* out, thread_pool& pool) {
  const std::int64_t voxels = batch * in[0] * in[1] * in[2];
  detail::tiled_gemm(
      voxels, detail::chunking(1, c_in), w, bias, 0,
      [&](std::int64_t row0, std::int64_t n, std::int64_t, const detail::chunking::chunk& c, const float** table) {
        for (std::int64_t r = 0; r < n; ++r) table[r] = x + (row0 + r) * c_in + c.offset;
      },
      [&](std::int64_t v, std::int64_t tap) {
        const std::int64_t k = v % in[2], j = v / in[2] % in[1], i = v / (in[2] * in[1]) % in[0];
        const std::int64_t n = v / (in[2] * in[1] * in[0]);
        const std::int64_t a = tap >> 2, b = (tap >> 1) & 1, cc = tap & 1;
        return out + (((n * 2 * in[0] + 2 * i + a) * 2 * in[1] + 2 * j + b) * 2 * in[2] + 2 * k + cc) * c_out;
      },
      pool);
}

// y[rows × n] = x[rows × k] · w[k × n] + bias, w packed by
// pack_weights(w, 1, 0, n, k, n, dst).
inline void linear(std::int64_t rows, std::int64_t k, std::int64_t n, const float* x, const packed_weights& w,
                   const float* bias, float* y, thread_pool& pool) {
  detail::tiled_gemm(
      rows, detail::chunking(1, k), w, bias, 0,
      [&](std::int64_t row0, std::int64_t m, std::int64_t, const detail::chunking::chunk& c, const float** table) {
        for (std::int64_t r = 0; r < m; ++r) table[r] = x + (row0 + r) * k + c.offset;
      },
      [&](std::int64_t row, std::int64_t) { return y + row * n; }, pool);
}

// Returns: whether p is a depthwise 2-D convolution (groups = C_in = C_out),
// which depthwise_conv2d runs instead of the packed product (its per-group
// products would be one column wide).
inline bool is_depthwise(const conv_problem<2>& p) { return p.groups == p.c_in && p.c_out == p.c_in && p.groups > 1; }

// out = depthwise conv(x, w) + bias with w [kH][kW][1][C] unpacked (the
// layout of conv weights with groups = C). Per output pixel the taps inside
// the map are added onto the bias in tap order, every channel at once (zero
// padding: taps outside are skipped). Output rows are split between threads,
// so results do not depend on their number. NaN and Inf propagate.
// Precondition: is_depthwise(p), validate() passed.
inline void depthwise_conv2d(const conv_problem<2>& p, const float* x, const float* w, const float* bias, float* out,
                             thread_pool& pool) {
  const auto o = p.out();
  const std::int64_t C = p.c_in;
  pool.parallel_for(static_cast<std::size_t>(p.batch * o[0]), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      const std::int64_t n = r / o[0], oy = r % o[0];
      for (std::int64_t ox = 0; ox < o[1]; ++ox) {
        float* y = out + (r * o[1] + ox) * C;
        for (std::int64_t c = 0; c < C; ++c) y[c] = bias ? bias[c] : 0.0f;
        for (std::int64_t i = 0; i < p.kernel[0]; ++i) {
          const std::int64_t iy = oy * p.stride[0] - p.padding[0] + i * p.dilation[0];
          if (iy < 0 || iy >= p.in[0]) continue;
          for (std::int64_t j = 0; j < p.kernel[1]; ++j) {
            const std::int64_t ix = ox * p.stride[1] - p.padding[1] + j * p.dilation[1];
            if (ix < 0 || ix >= p.in[1]) continue;
            const float* v = x + ((n * p.in[0] + iy) * p.in[1] + ix) * C;
            const float* k = w + (i * p.kernel[1] + j) * C;
            for (std::int64_t c = 0; c < C; ++c) y[c] = std::fma(v[c], k[c], y[c]);
          }
        }
      }
    }
  });
}

}  // namespace sphereocc::rt::kernels
