// Pooling and resampling over channels-last tensors [N][S0]..[S(R-1)][C].
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"

namespace sphereocc::rt::kernels {

// 2D max pooling, kernel k, stride s, padding p (padded cells are −Inf, as
// in PyTorch); output (H + 2p − k) / s + 1 per axis. NaN in a window gives
// NaN (PyTorch propagates NaN in max_pool2d).
inline void max_pool2d(std::int64_t n, std::int64_t h, std::int64_t w, std::int64_t c, std::int64_t k, std::int64_t s,
                       std::int64_t p, const float* x, float* y, thread_pool& pool) {
  const std::int64_t ho = (h + 2 * p - k) / s + 1, wo = (w + 2 * p - k) / s + 1;
  pool.parallel_for(static_cast<std::size_t>(n * ho), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      const std::int64_t in = r / ho, oy = r % ho;
      for (std::int64_t ox = 0; ox < wo; ++ox) {
        float* out = y + ((in * ho + oy) * wo + ox) * c;
        std::fill_n(out, c, -std::numeric_limits<float>::infinity());
        for (std::int64_t ky = 0; ky < k; ++ky) {
          const std::int64_t iy = oy * s - p + ky;
          if (iy < 0 || iy >= h) continue;
          for (std::int64_t kx = 0; kx < k; ++kx) {
            const std::int64_t ix = ox * s - p + kx;
            if (ix < 0 || ix >= w) continue;
            const float* v = x + ((in * h + iy) * w + ix) * c;
            for (std::int64_t ch = 0; ch < c; ++ch) out[ch] = (v[ch] > out[ch] || v[ch] != v[ch]) ? v[ch] : out[ch];
          }
        }
      }
    }
  });
}

// Average pooling without padding, kernel k_d, stride s_d per spatial axis
// (PyTorch's AvgPool with padding 0): output (S_d − k_d) / s_d + 1 per axis,
// every window full, sums in double. Precondition: k_d ≤ S_d.
template <std::size_t R>
void avg_pool(std::int64_t n, std::array<std::int64_t, R> in, std::array<std::int64_t, R> kernel,
              std::array<std::int64_t, R> stride, std::int64_t c, const float* x, float* y, thread_pool& pool) {
  std::array<std::int64_t, R> out{};
  std::int64_t cells = 1, window = 1, volume = 1;
  for (std::size_t d = 0; d < R; ++d) {
    out[d] = (in[d] - kernel[d]) / stride[d] + 1;
    cells *= out[d];
    window *= kernel[d];
    volume *= in[d];
  }
  pool.parallel_for(static_cast<std::size_t>(n * cells), [&](std::size_t q0, std::size_t q1) {
    std::vector<double> acc(static_cast<std::size_t>(c));
    for (auto q = static_cast<std::int64_t>(q0); q < static_cast<std::int64_t>(q1); ++q) {
      std::array<std::int64_t, R> origin{};
      std::int64_t rest = q % cells;
      for (std::size_t d = R; d-- > 0;) {
        origin[d] = (rest % out[d]) * stride[d];
        rest /= out[d];
      }
      std::fill(acc.begin(), acc.end(), 0.0);
      for (std::int64_t k = 0; k < window; ++k) {
        std::int64_t krest = k, index = 0;
        std::array<std::int64_t, R> tap{};
        for (std::size_t d = R; d-- > 0;) {
          tap[d] = krest % kernel[d];
          krest /= kernel[d];
        }
        for (std::size_t d = 0; d < R; ++d) index = index * in[d] + origin[d] + tap[d];
        const float* v = x + ((q / cells) * volume + index) * c;
        for (std::int64_t ch = 0; ch < c; ++ch) acc[static_cast<std::size_t>(ch)] += v[ch];
      }
      for (std::int64_t ch = 0; ch < c; ++ch)
        y[q * c + ch] = static_cast<float>(acc[static_cast<std::size_t>(ch)] / static_cast<double>(window));
    }
  });
}

// Nearest upsampling by integer factors f_d: out[.., i_d, ..] = x[.., i_d / f_d, ..].
template <std::size_t R>
void upsample_nearest(std::int64_t n, std::array<std::int64_t, R> in, std::array<std::int64_t, R> factor,
                      std::int64_t c, const float* x, float* y, thread_pool& pool) {
  std::array<std::int64_t, R> out{};
  std::int64_t cells = 1;
  for (std::size_t d = 0; d < R; ++d) {
    out[d] = in[d] * factor[d];
    cells *= out[d];
  }
  pool.parallel_for(static_cast<std::size_t>(n * cells / out[R - 1]), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      // r indexes (batch, o_0, …, o_{R-2}); the last axis is copied as a row.
      std::int64_t rest = r, src = 0, mult = 1;
      for (std::size_t d = R - 1; d-- > 0;) {
        const std::int64_t o = rest % out[d];
        rest /= out[d];
        src += (o / factor[d]) * mult;
        mult *= in[d];
      }
      src += rest * mult;  // batch
      const float* row = x + src * in[R - 1] * c;
      float* dst = y + r * out[R - 1] * c;
      for (std::int64_t o = 0; o < out[R - 1]; ++o) std::copy_n(row + (o / factor[R - 1]) * c, c, dst + o * c);
    }
  });
}

}  // namespace sphereocc::rt::kernels
