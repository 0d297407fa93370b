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
#include <vector>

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

namespace detail {
// A permutation as few output axes as it needs: extents and source strides
// in output order, extent-1 axes dropped, and an output axis merged into the
// next inner one wherever the source holds the pair as one axis (a
// channels-last to channels-first change of [X][Y][Z][C] is the transpose of
// [XYZ][C]).
struct permute_walk {
  std::array<std::int64_t, max_rank> dims{}, src{};
  std::size_t rank = 0;
};

inline permute_walk coalesce_permute(const shape& in, std::span<const std::size_t> perm) {
  std::array<std::int64_t, max_rank> in_stride{};
  std::int64_t stride = 1;
  for (std::size_t d = in.rank(); d-- > 0;) {
    in_stride[d] = stride;
    stride *= in[d];
  }
  permute_walk w;
  for (const std::size_t p : perm) {
    const std::int64_t d = in[p], s = in_stride[p];
    if (d == 1) continue;
    if (w.rank > 0 && w.src[w.rank - 1] == s * d) {
      w.dims[w.rank - 1] *= d;
      w.src[w.rank - 1] = s;
      continue;
    }
    w.dims[w.rank] = d;
    w.src[w.rank] = s;
    ++w.rank;
  }
  if (w.rank == 0) w = {{1}, {1}, 1};
  return w;
}

// Copies of E for the walk: contiguous source rows when the innermost output
// axis is the source's, else square tiles of the output's innermost axis and
// the source's (the axis of stride 1), so both sides stay in cache.
template <class E>
void permute_elements(const permute_walk& w, const E* src, E* dst, thread_pool& pool) {
  const std::size_t last = w.rank - 1;
  std::array<std::int64_t, max_rank> out_stride{};
  std::int64_t total = 1;
  for (std::size_t k = w.rank; k-- > 0;) {
    out_stride[k] = total;
    total *= w.dims[k];
  }
  // Source offset and output offset of the multi-index of `flat` over the
  // axes `axes` (outermost first; the others at 0).
  const auto offsets = [&](std::int64_t flat, std::span<const std::size_t> axes) {
    std::int64_t s = 0, o = 0;
    for (std::size_t a = axes.size(); a-- > 0;) {
      const std::int64_t idx = flat % w.dims[axes[a]];
      flat /= w.dims[axes[a]];
      s += idx * w.src[axes[a]];
      o += idx * out_stride[axes[a]];
    }
    return std::pair{s, o};
  };
  if (w.src[last] == 1) {
    std::array<std::size_t, max_rank> outer{};
    for (std::size_t k = 0; k < last; ++k) outer[k] = k;
    const std::int64_t n = w.dims[last];
    pool.parallel_for(static_cast<std::size_t>(total / n), [&](std::size_t r0, std::size_t r1) {
      for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
        const auto [s, o] = offsets(r, std::span(outer.data(), last));
        std::copy_n(src + s, n, dst + o);
      }
    });
    return;
  }
  const auto q = static_cast<std::size_t>(std::find(w.src.begin(), w.src.begin() + last, 1) - w.src.begin());
  std::vector<std::size_t> outer;
  for (std::size_t k = 0; k < last; ++k)
    if (k != q) outer.push_back(k);
  // Consecutive tiles step the outer axis of the smallest source stride:
  // they read the source lines and pages the tile before read.
  std::sort(outer.begin(), outer.end(), [&](std::size_t a, std::size_t b) { return w.src[a] > w.src[b]; });
  constexpr std::int64_t tile = 32;
  const std::int64_t nq = w.dims[q], nl = w.dims[last], sl = w.src[last], dq = out_stride[q];
  const std::int64_t tq = (nq + tile - 1) / tile, tl = (nl + tile - 1) / tile;
  pool.parallel_for(static_cast<std::size_t>(total / (nq * nl) * tq * tl), [&](std::size_t t0, std::size_t t1) {
    for (auto t = static_cast<std::int64_t>(t0); t < static_cast<std::int64_t>(t1); ++t) {
      const auto [s, o] = offsets(t / (tq * tl), outer);
      const std::int64_t i0 = t / tl % tq * tile, j0 = t % tl * tile;
      const std::int64_t i1 = std::min(nq, i0 + tile), j1 = std::min(nl, j0 + tile);
      for (std::int64_t i = i0; i < i1; ++i)
        for (std::int64_t j = j0; j < j1; ++j) dst[o + i * dq + j] = src[s + i + j * sl];
    }
  });
}
}  // namespace detail

// y = x with its axes reordered: y's axis i is x's axis perm[i].
// Elements of `bytes` bytes each (any dtype).
// Precondition: perm is a permutation of x's axes (the op checks it).
inline void permute(const shape& in, std::span<const std::size_t> perm, std::size_t bytes, const void* x, void* y,
                    thread_pool& pool) {
  if (in.numel() == 0) return;
  const auto walk = detail::coalesce_permute(in, perm);
  // Typed element copies: a memcpy call per element costs more than the move.
  const auto run = [&]<class E>(E) {
    detail::permute_elements(walk, static_cast<const E*>(x), static_cast<E*>(y), pool);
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
