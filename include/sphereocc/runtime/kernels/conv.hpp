// Convolutions over channels-last tensors as tiled implicit GEMM.
//
// Layouts: input [N][S0]..[S(R-1)][C_in], output [N][O0]..[O(R-1)][C_out],
// weight [K0]..[K(R-1)][C_in / groups][C_out] (tap-major; PyTorch's
// [C_out][C_in/g][K...] is converted at load), bias [C_out] or none.
// O_d = (S_d + 2·pad_d − dil_d·(K_d − 1) − 1) / stride_d + 1, zero padding.
//
// Output pixels are processed in tiles of a fixed size (depending only on
// the problem): each tile's input patches are gathered into a bounded
// scratch buffer (tile × K·C_in/g floats per thread, at most ~4 MiB unless a
// single row needs more) and multiplied by the weight matrix; a whole-volume
// im2col is never built. 1×1 convolutions of stride 1 skip the gather.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/detail/parallel.hpp"
#include "sphereocc/runtime/kernels/gemm.hpp"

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
  bool pointwise() const {
    for (std::size_t d = 0; d < R; ++d)
      if (kernel[d] != 1 || stride[d] != 1 || padding[d] != 0) return false;
    return groups == 1;
  }
  // Output pixels per tile: the gather buffer stays near 4 MiB, and a tile
  // has at least 256 rows so that Eigen's packing of the weights is amortised.
  std::int64_t tile() const {
    const std::int64_t row = taps() * (c_in / groups);
    return std::clamp<std::int64_t>((std::int64_t{1} << 22) / std::max<std::int64_t>(row, 1), 256, 8192);
  }
  // Floats of scratch one thread needs.
  std::int64_t scratch_per_thread() const { return pointwise() ? 0 : tile() * taps() * (c_in / groups); }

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

namespace detail {
// The tile loop of the convolutions: per tile of output pixels and per
// group, gather(begin, rows, g, col) fills col [rows][taps · C_in/g] with
// the tile's patches, and out[tile][group's columns] += col · w_g. Tiles go
// to the threads round-robin; their size depends on the problem only.
template <std::size_t R, class Gather>
void tiled_conv(const conv_problem<R>& p, std::int64_t scratch_per_thread, Gather&& gather, const float* w,
                const float* bias, float* out, thread_pool& pool, std::span<float> scratch,
                const float* pointwise_input = nullptr) {
  const std::int64_t pixels = p.out_pixels(), cog = p.c_out / p.groups;
  const std::int64_t row = p.taps() * (p.c_in / p.groups), tile = p.tile();
  const std::int64_t tiles = (pixels + tile - 1) / tile;
  const std::size_t threads = pool.size();
  if (static_cast<std::int64_t>(scratch.size()) < static_cast<std::int64_t>(threads) * scratch_per_thread)
    throw std::invalid_argument("conv: scratch buffer too small");
  pool.parallel_for(threads, [&](std::size_t t0, std::size_t t1) {
    for (std::size_t t = t0; t < t1; ++t) {
      float* col = scratch.data() + t * static_cast<std::size_t>(scratch_per_thread);
      for (std::int64_t tl = static_cast<std::int64_t>(t); tl < tiles; tl += static_cast<std::int64_t>(threads)) {
        const std::int64_t begin = tl * tile, rows = std::min(tile, pixels - begin);
        float* y = out + begin * p.c_out;
        for (std::int64_t r = 0; r < rows; ++r) {
          if (bias)
            std::memcpy(y + r * p.c_out, bias, sizeof(float) * static_cast<std::size_t>(p.c_out));
          else
            std::memset(y + r * p.c_out, 0, sizeof(float) * static_cast<std::size_t>(p.c_out));
        }
        if (pointwise_input) {
          gemm(rows, p.c_out, p.c_in, pointwise_input + begin * p.c_in, p.c_in, w, p.c_out, y, p.c_out, true);
          continue;
        }
        for (std::int64_t g = 0; g < p.groups; ++g) {
          gather(begin, rows, g, col);
          // y[:, g·cog : (g+1)·cog] += col · w_g, w_g the rows of every tap for group g's columns.
          gemm(rows, cog, row, col, row, w + g * cog, p.c_out, y + g * cog, p.c_out, true);
        }
      }
    }
  });
}

// Element strides of the input and the decomposition of output pixels and taps.
template <std::size_t R>
struct conv_indexing {
  std::array<std::int64_t, R> in_stride{}, out_count{}, tap_count{};
  std::int64_t image = 0, per_image = 0;

  explicit conv_indexing(const conv_problem<R>& p) {
    const auto o = p.out();
    in_stride[R - 1] = p.c_in;
    out_count[R - 1] = 1;
    tap_count[R - 1] = 1;
    for (std::size_t d = R - 1; d > 0; --d) {
      in_stride[d - 1] = in_stride[d] * p.in[d];
      out_count[d - 1] = out_count[d] * o[d];
      tap_count[d - 1] = tap_count[d] * p.kernel[d];
    }
    image = in_stride[0] * p.in[0];
    per_image = out_count[0] * o[0];
  }
  // Output pixel → batch index and the input coordinates of its tap 0.
  std::int64_t origin(const conv_problem<R>& p, std::int64_t pix, std::array<std::int64_t, R>& at) const {
    const std::int64_t n = pix / per_image;
    pix -= n * per_image;
    for (std::size_t d = 0; d < R; ++d) {
      const std::int64_t od = pix / out_count[d];
      pix -= od * out_count[d];
      at[d] = od * p.stride[d] - p.padding[d];
    }
    return n;
  }
  // Tap k → its kernel coordinates.
  std::array<std::int64_t, R> tap(std::int64_t k) const {
    std::array<std::int64_t, R> t{};
    for (std::size_t d = 0; d < R; ++d) {
      t[d] = k / tap_count[d];
      k -= t[d] * tap_count[d];
    }
    return t;
  }
};
}  // namespace detail

// out = conv(x, w) + bias. scratch must hold threads × scratch_per_thread()
// floats. Precondition: validate() passed; the spans have the sizes of the
// layouts above.
template <std::size_t R>
void conv(const conv_problem<R>& p, const float* x, const float* w, const float* bias, float* out,
          thread_pool& pool, std::span<float> scratch) {
  if (p.pointwise()) return detail::tiled_conv(p, 0, [](auto...) {}, w, bias, out, pool, scratch, x);
  const detail::conv_indexing<R> ix(p);
  const std::int64_t cig = p.c_in / p.groups, taps = p.taps(), row = taps * cig;
  detail::tiled_conv(
      p, p.scratch_per_thread(),
      [&](std::int64_t begin, std::int64_t rows, std::int64_t g, float* col) {
        for (std::int64_t r = 0; r < rows; ++r) {
          std::array<std::int64_t, R> origin{};
          const std::int64_t n = ix.origin(p, begin + r, origin);
          float* dst = col + r * row;
          for (std::int64_t k = 0; k < taps; ++k, dst += cig) {
            const auto kd = ix.tap(k);
            std::int64_t offset = n * ix.image + g * cig;
            bool inside = true;
            for (std::size_t d = 0; d < R; ++d) {
              const std::int64_t id = origin[d] + kd[d] * p.dilation[d];
              inside = inside && id >= 0 && id < p.in[d];
              offset += id * ix.in_stride[d];
            }
            // A loop, not memcpy: the stem has 3 channels per tap.
            if (inside)
              for (std::int64_t ch = 0; ch < cig; ++ch) dst[ch] = x[offset + ch];
            else
              std::fill_n(dst, cig, 0.0f);
          }
        }
      },
      w, bias, out, pool, scratch);
}

// ConvTranspose3d with kernel 2, stride 2, no padding: every input voxel
// writes its own 2×2×2 output block. Layouts: x [N][D0][D1][D2][C_in],
// w [C_in][2][2][2][C_out] (a C_in × 8·C_out matrix), out
// [N][2·D0][2·D1][2·D2][C_out]. scratch: threads × tile × 8·C_out floats,
// tile = conv_transpose_tile(c_out).
inline std::int64_t conv_transpose_tile(std::int64_t c_out) {
  return std::clamp<std::int64_t>((std::int64_t{1} << 19) / std::max<std::int64_t>(8 * c_out, 1), 64, 4096);
}

inline void conv_transpose3d_k2s2(std::int64_t batch, std::array<std::int64_t, 3> in, std::int64_t c_in,
                                  std::int64_t c_out, const float* x, const float* w, const float* bias,
                                  float* out, thread_pool& pool, std::span<float> scratch) {
  const std::int64_t voxels = batch * in[0] * in[1] * in[2];
  const std::int64_t tile = conv_transpose_tile(c_out), tiles = (voxels + tile - 1) / tile, cols = 8 * c_out;
  const std::size_t threads = pool.size();
  if (static_cast<std::int64_t>(scratch.size()) < static_cast<std::int64_t>(threads) * tile * cols)
    throw std::invalid_argument("conv_transpose3d: scratch buffer too small");
  pool.parallel_for(threads, [&](std::size_t t0, std::size_t t1) {
    for (std::size_t t = t0; t < t1; ++t) {
      float* buffer = scratch.data() + t * static_cast<std::size_t>(tile * cols);
      for (std::int64_t tl = static_cast<std::int64_t>(t); tl < tiles; tl += static_cast<std::int64_t>(threads)) {
        const std::int64_t begin = tl * tile, rows = std::min(tile, voxels - begin);
        gemm(rows, cols, c_in, x + begin * c_in, c_in, w, cols, buffer, cols, false);
        for (std::int64_t r = 0; r < rows; ++r) {
          std::int64_t v = begin + r;
          const std::int64_t k = v % in[2];
          v /= in[2];
          const std::int64_t j = v % in[1];
          v /= in[1];
          const std::int64_t i = v % in[0], n = v / in[0];
          for (std::int64_t a = 0; a < 2; ++a)
            for (std::int64_t b = 0; b < 2; ++b)
              for (std::int64_t c = 0; c < 2; ++c) {
                const std::int64_t o =
                    (((n * 2 * in[0] + 2 * i + a) * 2 * in[1] + 2 * j + b) * 2 * in[2] + 2 * k + c) * c_out;
                const float* src = buffer + r * cols + ((a * 2 + b) * 2 + c) * c_out;
                for (std::int64_t ch = 0; ch < c_out; ++ch) out[o + ch] = src[ch] + (bias ? bias[ch] : 0.0f);
              }
        }
      }
    }
  });
}

// y[rows × n] = x[rows × k] · w[k × n] + bias, rows split in fixed tiles.
inline void linear(std::int64_t rows, std::int64_t k, std::int64_t n, const float* x, const float* w,
                   const float* bias, float* y, thread_pool& pool) {
  constexpr std::int64_t tile = 512;
  const std::int64_t tiles = (rows + tile - 1) / tile;
  pool.parallel_for(static_cast<std::size_t>(tiles), [&](std::size_t t0, std::size_t t1) {
    for (auto t = static_cast<std::int64_t>(t0); t < static_cast<std::int64_t>(t1); ++t) {
      const std::int64_t begin = t * tile, m = std::min(tile, rows - begin);
      float* out = y + begin * n;
      for (std::int64_t r = 0; r < m; ++r) {
        if (bias)
          std::memcpy(out + r * n, bias, sizeof(float) * static_cast<std::size_t>(n));
        else
          std::memset(out + r * n, 0, sizeof(float) * static_cast<std::size_t>(n));
      }
      gemm(m, n, k, x + begin * k, k, w, n, out, n, true);
    }
  });
}

}  // namespace sphereocc::rt::kernels
