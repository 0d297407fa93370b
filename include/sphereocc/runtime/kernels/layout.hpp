// Data movement: concatenation over the last axis, axis permutation, and row
// gather / scatter (the visible-query subsets of the lifting attention).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt::kernels {

// y[r] = [a[r], b[r]]: rows of ca and cb floats into rows of ca + cb.
inline void concat_last(std::int64_t rows, std::int64_t ca, const float* a, std::int64_t cb, const float* b, float* y,
                        thread_pool& pool) {
  pool.parallel_for(static_cast<std::size_t>(rows), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      std::copy_n(a + r * ca, ca, y + r * (ca + cb));
      std::copy_n(b + r * cb, cb, y + r * (ca + cb) + ca);
    }
  });
}

// y = x with its axes reordered: y's axis i is x's axis perm[i].
// Elements of `bytes` bytes each (any dtype).
inline void permute(const shape& in, std::span<const std::size_t> perm, std::size_t bytes, const void* x, void* y,
                    thread_pool& pool) {
  const std::size_t rank = in.rank();
  std::array<std::int64_t, max_rank> in_stride{}, out_dims{}, src_stride{};
  std::int64_t stride = 1;
  for (std::size_t d = rank; d-- > 0;) {
    in_stride[d] = stride;
    stride *= in[d];
  }
  for (std::size_t i = 0; i < rank; ++i) {
    out_dims[i] = in[perm[i]];
    src_stride[i] = in_stride[perm[i]];
  }
  const std::int64_t inner = rank ? out_dims[rank - 1] : 1, total = in.numel();
  if (total == 0) return;
  const std::int64_t step = rank ? src_stride[rank - 1] : 1;
  // Typed element copies: a memcpy call per element costs more than the move.
  auto run = [&]<class E>(E) {
    const auto* src = static_cast<const E*>(x);
    auto* dst = static_cast<E*>(y);
    pool.parallel_for(static_cast<std::size_t>(total / inner), [&](std::size_t r0, std::size_t r1) {
      for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
        std::int64_t rest = r, offset = 0;
        for (std::size_t d = rank - 1; d-- > 0;) {
          offset += (rest % out_dims[d]) * src_stride[d];
          rest /= out_dims[d];
        }
        for (std::int64_t i = 0; i < inner; ++i) dst[r * inner + i] = src[offset + i * step];
      }
    });
  };
  switch (bytes) {
    case 1: run(std::uint8_t{}); break;
    case 4: run(std::uint32_t{}); break;
    case 8: run(std::uint64_t{}); break;
    default: throw std::invalid_argument("permute: elements of " + std::to_string(bytes) + " bytes");
  }
}

// y[i] = x[index[i]] for rows of c floats. Throws std::out_of_range for an
// index outside [0, rows_x).
inline void gather_rows(std::int64_t rows_x, std::int64_t c, const float* x, std::span<const std::int64_t> index,
                        float* y, thread_pool& pool) {
  for (auto i : index)
    if (i < 0 || i >= rows_x)
      throw std::out_of_range("gather_rows: index " + std::to_string(i) + " outside [0, " + std::to_string(rows_x) +
                              ")");
  pool.parallel_for(index.size(), [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) std::copy_n(x + index[r] * c, c, y + static_cast<std::int64_t>(r) * c);
  });
}

// y = zeros(rows_y × c), then y[index[i]] = x[i]. Indices must be distinct
// (later rows win otherwise). Throws std::out_of_range like gather_rows.
inline void scatter_rows(std::int64_t rows_y, std::int64_t c, const float* x, std::span<const std::int64_t> index,
                         float* y, thread_pool& pool) {
  for (auto i : index)
    if (i < 0 || i >= rows_y)
      throw std::out_of_range("scatter_rows: index " + std::to_string(i) + " outside [0, " + std::to_string(rows_y) +
                              ")");
  std::memset(y, 0, sizeof(float) * static_cast<std::size_t>(rows_y * c));
  pool.parallel_for(index.size(), [&](std::size_t r0, std::size_t r1) {
    for (std::size_t r = r0; r < r1; ++r) std::copy_n(x + static_cast<std::int64_t>(r) * c, c, y + index[r] * c);
  });
}

}  // namespace sphereocc::rt::kernels
