// Normalisations and softmax over channels-last tensors.
//
// Statistics accumulate in double over a fixed partition of the data (never
// the thread partition), so results are bit-identical at any thread count.
// Variance is the biased one (PyTorch's LayerNorm and GroupNorm). Rows that
// contain NaN or ±Inf give NaN outputs, as in PyTorch; empty inputs do nothing.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"

namespace sphereocc::rt::kernels {

// y[r][c] = (x[r][c] − mean_r) / sqrt(var_r + eps) · gamma[c] + beta[c];
// gamma, beta may be null (1 and 0). y may be x.
inline void layer_norm(std::int64_t rows, std::int64_t c, const float* x, const float* gamma, const float* beta,
                       float eps, float* y, thread_pool& pool) {
  pool.parallel_for(static_cast<std::size_t>(rows), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      const float* in = x + r * c;
      double sum = 0, sq = 0;
      for (std::int64_t i = 0; i < c; ++i) sum += in[i];
      const double mean = sum / static_cast<double>(c);
      for (std::int64_t i = 0; i < c; ++i) sq += (in[i] - mean) * (in[i] - mean);
      const auto inv = static_cast<float>(1.0 / std::sqrt(sq / static_cast<double>(c) + eps));
      const auto m = static_cast<float>(mean);
      float* out = y + r * c;
      for (std::int64_t i = 0; i < c; ++i)
        out[i] = (in[i] - m) * inv * (gamma ? gamma[i] : 1.0f) + (beta ? beta[i] : 0.0f);
    }
  });
}

// GroupNorm over x [N][S][C] (S = the product of the spatial extents):
// channels split in `groups` consecutive groups, statistics per (n, group)
// over S × C / groups values. y may be x.
// Precondition: c % groups == 0.
inline void group_norm(std::int64_t n, std::int64_t s, std::int64_t c, std::int64_t groups, const float* x,
                       const float* gamma, const float* beta, float eps, float* y, thread_pool& pool) {
  if (n * s * c == 0) return;
  const std::int64_t cg = c / groups;
  // Per-channel sums and sums of squares in double over fixed blocks of the
  // spatial axis, combined in block order. One pass: in double, the
  // cancellation of Σx² − (Σx)²/n costs nothing for float data whose mean is
  // within 1e6 of its spread.
  constexpr std::int64_t block = 4096;
  const std::int64_t blocks = (s + block - 1) / block;
  std::vector<double> sums(static_cast<std::size_t>(n * blocks * c)), squares(sums.size());
  auto for_blocks = [&](auto fn) {
    pool.parallel_for(static_cast<std::size_t>(n * blocks), [&](std::size_t b0, std::size_t b1) {
      for (auto b = static_cast<std::int64_t>(b0); b < static_cast<std::int64_t>(b1); ++b)
        fn(b / blocks, b % blocks, b);
    });
  };
  for_blocks([&](std::int64_t in, std::int64_t blk, std::int64_t b) {
    double* acc = &sums[static_cast<std::size_t>(b * c)];
    double* sq = &squares[static_cast<std::size_t>(b * c)];
    const std::int64_t end = std::min(s, (blk + 1) * block);
    for (std::int64_t p = blk * block; p < end; ++p) {
      const float* v = x + (in * s + p) * c;
      for (std::int64_t ch = 0; ch < c; ++ch) {
        const double t = v[ch];
        acc[ch] += t;
        sq[ch] += t * t;
      }
    }
  });
  std::vector<float> scale(static_cast<std::size_t>(n * c)), shift(scale.size());
  const double count = static_cast<double>(s * cg);
  for (std::int64_t in = 0; in < n; ++in)
    for (std::int64_t g = 0; g < groups; ++g) {
      double t = 0, t2 = 0;
      for (std::int64_t blk = 0; blk < blocks; ++blk)
        for (std::int64_t ch = g * cg; ch < (g + 1) * cg; ++ch) {
          t += sums[static_cast<std::size_t>((in * blocks + blk) * c + ch)];
          t2 += squares[static_cast<std::size_t>((in * blocks + blk) * c + ch)];
        }
      const double mean = t / count, var = std::max(0.0, t2 / count - mean * mean);
      const double inv = 1.0 / std::sqrt(var + eps);
      for (std::int64_t ch = g * cg; ch < (g + 1) * cg; ++ch) {
        const double sc = inv * (gamma ? gamma[ch] : 1.0f);
        scale[static_cast<std::size_t>(in * c + ch)] = static_cast<float>(sc);
        shift[static_cast<std::size_t>(in * c + ch)] = static_cast<float>((beta ? beta[ch] : 0.0f) - mean * sc);
      }
    }
  for_blocks([&](std::int64_t in, std::int64_t blk, std::int64_t) {
    const float* sc = &scale[static_cast<std::size_t>(in * c)];
    const float* sh = &shift[static_cast<std::size_t>(in * c)];
    const std::int64_t end = std::min(s, (blk + 1) * block);
    for (std::int64_t p = blk * block; p < end; ++p) {
      const float* v = x + (in * s + p) * c;
      float* out = y + (in * s + p) * c;
      for (std::int64_t ch = 0; ch < c; ++ch) out[ch] = v[ch] * sc[ch] + sh[ch];
    }
  });
}

// y[r] = softmax(x[r]) over the last axis of length n, max-subtracted.
// A row with NaN, or of all −Inf, gives NaN, as in PyTorch. y may be x.
inline void softmax(std::int64_t rows, std::int64_t n, const float* x, float* y, thread_pool& pool) {
  pool.parallel_for(static_cast<std::size_t>(rows), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      const float* in = x + r * n;
      float* out = y + r * n;
      float m = -std::numeric_limits<float>::infinity();
      for (std::int64_t i = 0; i < n; ++i) m = std::max(m, in[i]);
      double sum = 0;
      for (std::int64_t i = 0; i < n; ++i) {
        out[i] = std::exp(in[i] - m);
        sum += out[i];
      }
      const auto inv = static_cast<float>(1.0 / sum);
      for (std::int64_t i = 0; i < n; ++i) out[i] *= inv;
    }
  });
}

}  // namespace sphereocc::rt::kernels
