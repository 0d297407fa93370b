// The matrix product of deformable convolution: C = A · Bᵀ for a block of
// output pixels, A [M, K] row-major (the sampled columns), B [N, K] row-major
// (the weights, one row per output channel), C [M, N] row-major.
//
// B is packed once per call into panels of panel_width<T> output channels,
// [panel][k][j], zero-padded to whole panels. The register kernel keeps an
// mr × panel tile of C in registers and adds, for each k in order, A[r][k]
// broadcast times one row of the panel: every element of C is the sum over k
// in increasing order, one fused multiply-add per term, whatever the block
// sizes — so results do not depend on how the pixels are split.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "sphereocc/detail/simd.hpp"

namespace sphereocc::detail {

#if SPHEREOCC_HAS_SIMD
template <class T>
using gemm_batch = xsimd::batch<T>;
template <class T>
inline constexpr std::int64_t panel_width = 2 * static_cast<std::int64_t>(gemm_batch<T>::size);
// Rows of the register tile: 2 · rows accumulators plus three more must fit
// the 32 vector registers of AVX-512, or the 16 of narrower sets.
template <class T>
inline constexpr std::int64_t tile_rows = sizeof(gemm_batch<T>) == 64 ? 12 : 6;
#else
template <class T>
inline constexpr std::int64_t panel_width = 8;
template <class T>
inline constexpr std::int64_t tile_rows = 4;
#endif

// Depth kc of one pass: a panel's kc rows stay in L1 while every row tile
// meets them.
inline constexpr std::int64_t gemm_depth_block = 256;

// Returns: the elements pack_panels writes for an N × K matrix.
template <class T>
inline std::int64_t packed_size(std::int64_t n, std::int64_t k) {
  return (n + panel_width<T> - 1) / panel_width<T> * panel_width<T> * k;
}

// Packs panels [p0, p1) of B (N rows, K columns, row stride ldb) into packed.
template <class T>
void pack_panels(const T* b, std::int64_t ldb, std::int64_t n, std::int64_t k, std::int64_t p0, std::int64_t p1,
                 T* packed) {
  constexpr std::int64_t w = panel_width<T>;
  for (std::int64_t p = p0; p < p1; ++p) {
    T* out = packed + p * k * w;
    for (std::int64_t kk = 0; kk < k; ++kk)
      for (std::int64_t j = 0; j < w; ++j) {
        const std::int64_t row = p * w + j;
        out[kk * w + j] = row < n ? b[row * ldb + kk] : T(0);
      }
  }
}

// C[r][0, cols) = (first ? 0 : C) + Σ_{k < depth} A[r][k] · panel[k][·] for
// r < Rows, with the tile of A packed as a[k · tile_rows + r].
template <std::int64_t Rows, class T>
void gemm_tile(const T* a, const T* panel, std::int64_t depth, T* c, std::int64_t ldc, std::int64_t cols, bool first) {
  constexpr std::int64_t lda = tile_rows<T>;
  constexpr std::int64_t w = panel_width<T>;
#if SPHEREOCC_HAS_SIMD
  using batch = gemm_batch<T>;
  constexpr std::size_t half = batch::size;
  batch acc[Rows][2];
  alignas(64) T edge[w];
  for (std::int64_t r = 0; r < Rows; ++r) {
    if (first) {
      acc[r][0] = acc[r][1] = batch(T(0));
    } else if (cols == w) {
      acc[r][0] = batch::load_unaligned(c + r * ldc);
      acc[r][1] = batch::load_unaligned(c + r * ldc + half);
    } else {
      std::copy_n(c + r * ldc, cols, edge);
      std::fill(edge + cols, edge + w, T(0));
      acc[r][0] = batch::load_aligned(edge);
      acc[r][1] = batch::load_aligned(edge + half);
    }
  }
  for (std::int64_t k = 0; k < depth; ++k) {
    const batch b0 = batch::load_unaligned(panel + k * w), b1 = batch::load_unaligned(panel + k * w + half);
    for (std::int64_t r = 0; r < Rows; ++r) {
      const batch x(a[k * lda + r]);
      acc[r][0] = xsimd::fma(x, b0, acc[r][0]);
      acc[r][1] = xsimd::fma(x, b1, acc[r][1]);
    }
  }
  for (std::int64_t r = 0; r < Rows; ++r) {
    if (cols == w) {
      acc[r][0].store_unaligned(c + r * ldc);
      acc[r][1].store_unaligned(c + r * ldc + half);
    } else {
      acc[r][0].store_aligned(edge);
      acc[r][1].store_aligned(edge + half);
      std::copy_n(edge, cols, c + r * ldc);
    }
  }
#else
  T acc[Rows][w];
  for (std::int64_t r = 0; r < Rows; ++r)
    for (std::int64_t j = 0; j < w; ++j) acc[r][j] = first || j >= cols ? T(0) : c[r * ldc + j];
  for (std::int64_t k = 0; k < depth; ++k)
    for (std::int64_t r = 0; r < Rows; ++r)
      for (std::int64_t j = 0; j < w; ++j) acc[r][j] = std::fma(a[k * lda + r], panel[k * w + j], acc[r][j]);
  for (std::int64_t r = 0; r < Rows; ++r) std::copy_n(acc[r], cols, c + r * ldc);
#endif
}

template <class T, std::int64_t... Rows>
void gemm_tile_rows(std::int64_t rows, std::integer_sequence<std::int64_t, Rows...>, const T* a, const T* panel,
                    std::int64_t depth, T* c, std::int64_t ldc, std::int64_t cols, bool first) {
  ((rows == Rows + 1 ? gemm_tile<Rows + 1>(a, panel, depth, c, ldc, cols, first) : void()), ...);
}

// Returns: the scratch panel_gemm needs to pack A for M rows.
template <class T>
inline std::int64_t gemm_scratch_size(std::int64_t m) {
  return (m + tile_rows<T> - 1) / tile_rows<T> * tile_rows<T> * gemm_depth_block;
}

// C = A · Bᵀ (M × N, ldc) for A (M × K, lda) and B packed by pack_panels;
// scratch holds gemm_scratch_size<T>(M) elements. Per depth pass (BLIS's
// order): A's kc columns are packed tile by tile, [tile][k][r], then each
// panel (kc · panel_width values, in L1) meets every tile (streamed from L2).
// Precondition: K ≥ 1.
template <class T>
void panel_gemm(const T* a, std::int64_t lda, std::int64_t m, const T* packed, std::int64_t n, std::int64_t k, T* c,
                std::int64_t ldc, T* scratch) {
  constexpr std::int64_t w = panel_width<T>, mr = tile_rows<T>;
  const std::int64_t panels = (n + w - 1) / w, tiles = (m + mr - 1) / mr;
  for (std::int64_t k0 = 0; k0 < k; k0 += gemm_depth_block) {
    const std::int64_t depth = std::min(gemm_depth_block, k - k0);
    for (std::int64_t t = 0; t < tiles; ++t) {
      T* tile = scratch + t * mr * depth;
      const std::int64_t rows = std::min(mr, m - t * mr);
      for (std::int64_t r = 0; r < rows; ++r) {
        const T* row = a + (t * mr + r) * lda + k0;
        for (std::int64_t kk = 0; kk < depth; ++kk) tile[kk * mr + r] = row[kk];
      }
    }
    for (std::int64_t p = 0; p < panels; ++p)
      for (std::int64_t t = 0; t < tiles; ++t)
        gemm_tile_rows(std::min(mr, m - t * mr), std::make_integer_sequence<std::int64_t, mr>{},
                       scratch + t * mr * depth, packed + (p * k + k0) * w, depth, c + t * mr * ldc + p * w, ldc,
                       std::min(w, n - p * w), k0 == 0);
  }
}

}  // namespace sphereocc::detail
