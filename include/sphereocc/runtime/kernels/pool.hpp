// Pooling and resampling over channels-last tensors [N][S0]..[S(R-1)][C].
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>

#include "sphereocc/detail/parallel.hpp"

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
            for (std::int64_t ch = 0; ch < c; ++ch)
              out[ch] = (v[ch] > out[ch] || v[ch] != v[ch]) ? v[ch] : out[ch];
          }
        }
      }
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
      for (std::int64_t o = 0; o < out[R - 1]; ++o)
        std::copy_n(row + (o / factor[R - 1]) * c, c, dst + o * c);
    }
  });
}

}  // namespace sphereocc::rt::kernels
