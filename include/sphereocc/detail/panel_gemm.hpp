// The register-tiled matrix product behind every convolution: the runtime's
// conv, conv-transpose and linear kernels (runtime/kernels/conv.hpp) and
// deformable convolution (sampling/deformable_conv.hpp).
//
// B (the weights) is packed into panels of panel_width<T> columns,
// [panel][k][j], zero-padded to whole panels. The register kernel keeps a
// rows × panel_width tile of C in registers and adds, for each k in order,
// A[r][k] broadcast times one row of the panel. A is read where it lies,
// through one row pointer per tile row and *segment*: a segment is a run of
// `depth` consecutive k, so a convolution passes one segment per kernel tap,
// each row pointing straight into its input pixel (implicit GEMM, no gather).
//
// Every element of C is its initial value (a bias row, zeros, or C itself)
// plus the terms in increasing k, one fused multiply-add each, whatever the
// tile and depth blocking — results do not depend on how rows are split
// between threads.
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

// Depth of one pass over a panel: the A rows of a tile (tile_rows × depth)
// stay in L1 while the panels meet them.
inline constexpr std::int64_t gemm_depth_block = 256;

// Returns: the elements pack_panels writes for an N × K matrix.
template <class T>
inline std::int64_t packed_size(std::int64_t n, std::int64_t k) {
  return (n + panel_width<T> - 1) / panel_width<T> * panel_width<T> * k;
}

// Packs panels [p0, p1) of B, N columns × K rows, element (kk, j) at
// b[kk · k_stride + j · n_stride], into packed ([panel][k][j], zero-padded).
template <class T>
void pack_panels_strided(const T* b, std::int64_t k_stride, std::int64_t n_stride, std::int64_t n, std::int64_t k,
                         std::int64_t p0, std::int64_t p1, T* packed) {
  constexpr std::int64_t w = panel_width<T>;
  for (std::int64_t p = p0; p < p1; ++p) {
    T* out = packed + p * k * w;
    for (std::int64_t kk = 0; kk < k; ++kk)
      for (std::int64_t j = 0; j < w; ++j) {
        const std::int64_t col = p * w + j;
        out[kk * w + j] = col < n ? b[kk * k_stride + col * n_stride] : T(0);
      }
  }
}

// Packs panels [p0, p1) of B given as N rows of K (row stride ldb), i.e. the
// product computes A · Bᵀ.
template <class T>
void pack_panels(const T* b, std::int64_t ldb, std::int64_t n, std::int64_t k, std::int64_t p0, std::int64_t p1,
                 T* packed) {
  pack_panels_strided(b, 1, ldb, n, k, p0, p1, packed);
}

// The register kernel. For r < Rows: C_r[0, cols) = start + Σ_s Σ_{k < depth}
// a[s · tile_rows + r][k] · panel[s · depth + k][·], where start is init[0,
// panel_width) when init is given, else C_r's current values. c[r] points at
// row r's first column of this panel.
template <std::int64_t Rows, class T>
void gemm_tile(const T* const* a, std::int64_t segments, std::int64_t depth, const T* panel, T* const* c,
               std::int64_t cols, const T* init) {
  constexpr std::int64_t w = panel_width<T>, mr = tile_rows<T>;
#if SPHEREOCC_HAS_SIMD
  using batch = gemm_batch<T>;
  constexpr std::size_t half = batch::size;
  batch acc[Rows][2];
  alignas(64) T edge[w];
  if (init) {
    const batch i0 = batch::load_unaligned(init), i1 = batch::load_unaligned(init + half);
    for (std::int64_t r = 0; r < Rows; ++r) acc[r][0] = i0, acc[r][1] = i1;
  } else {
    for (std::int64_t r = 0; r < Rows; ++r) {
      if (cols == w) {
        acc[r][0] = batch::load_unaligned(c[r]);
        acc[r][1] = batch::load_unaligned(c[r] + half);
      } else {
        std::copy_n(c[r], cols, edge);
        std::fill(edge + cols, edge + w, T(0));
        acc[r][0] = batch::load_aligned(edge);
        acc[r][1] = batch::load_aligned(edge + half);
      }
    }
  }
  const T* b = panel;
  for (std::int64_t s = 0; s < segments; ++s) {
    const T* rows[Rows];
    for (std::int64_t r = 0; r < Rows; ++r) rows[r] = a[s * mr + r];
    for (std::int64_t k = 0; k < depth; ++k, b += w) {
      const batch b0 = batch::load_unaligned(b), b1 = batch::load_unaligned(b + half);
      for (std::int64_t r = 0; r < Rows; ++r) {
        const batch x(rows[r][k]);
        acc[r][0] = xsimd::fma(x, b0, acc[r][0]);
        acc[r][1] = xsimd::fma(x, b1, acc[r][1]);
      }
    }
  }
  for (std::int64_t r = 0; r < Rows; ++r) {
    if (cols == w) {
      acc[r][0].store_unaligned(c[r]);
      acc[r][1].store_unaligned(c[r] + half);
    } else {
      acc[r][0].store_aligned(edge);
      acc[r][1].store_aligned(edge + half);
      std::copy_n(edge, cols, c[r]);
    }
  }
#else
  T acc[Rows][w];
  for (std::int64_t r = 0; r < Rows; ++r)
    for (std::int64_t j = 0; j < w; ++j) acc[r][j] = init ? init[j] : j < cols ? c[r][j] : T(0);
  const T* b = panel;
  for (std::int64_t s = 0; s < segments; ++s)
    for (std::int64_t k = 0; k < depth; ++k, b += w)
      for (std::int64_t r = 0; r < Rows; ++r)
        for (std::int64_t j = 0; j < w; ++j) acc[r][j] = std::fma(a[s * mr + r][k], b[j], acc[r][j]);
  for (std::int64_t r = 0; r < Rows; ++r) std::copy_n(acc[r], cols, c[r]);
#endif
}

// gemm_tile for a run-time row count 1 ≤ rows ≤ tile_rows<T>.
template <class T>
void gemm_tile_rows(std::int64_t rows, const T* const* a, std::int64_t segments, std::int64_t depth, const T* panel,
                    T* const* c, std::int64_t cols, const T* init) {
  [&]<std::int64_t... R>(std::integer_sequence<std::int64_t, R...>) {
    ((rows == R + 1 ? gemm_tile<R + 1>(a, segments, depth, panel, c, cols, init) : void()), ...);
  }(std::make_integer_sequence<std::int64_t, tile_rows<T>>{});
}

// A row of panel_width<T> zeros: the initial row of a product without bias.
template <class T>
inline constexpr T zero_row[panel_width<T>] = {};

// Returns: the scratch panel_gemm needs for M rows (none: A is read in place).
template <class T>
inline std::int64_t gemm_scratch_size(std::int64_t) {
  return 0;
}

// The loop of the products below: per depth pass of `block` (units of A's
// and B's elements), each tile of A rows meets every panel through
// tile(rows, a_rows, depth, panel, c_rows, cols, init), the first pass
// starting from zeros, the others from C.
template <class TA, class TB, class TC, class Tile>
void panel_passes(const TA* a, std::int64_t lda, std::int64_t m, const TB* packed, std::int64_t n, std::int64_t k,
                  std::int64_t block, TC* c, std::int64_t ldc, Tile&& tile) {
  constexpr std::int64_t w = panel_width<TC>, mr = tile_rows<TC>;
  const std::int64_t panels = (n + w - 1) / w;
  for (std::int64_t k0 = 0; k0 < k; k0 += block) {
    const std::int64_t depth = std::min(block, k - k0);
    for (std::int64_t t0 = 0; t0 < m; t0 += mr) {
      const std::int64_t rows = std::min(mr, m - t0);
      const TA* a_rows[mr];
      TC* c_rows[mr];
      for (std::int64_t r = 0; r < rows; ++r) a_rows[r] = a + (t0 + r) * lda + k0;
      for (std::int64_t p = 0; p < panels; ++p) {
        for (std::int64_t r = 0; r < rows; ++r) c_rows[r] = c + (t0 + r) * ldc + p * w;
        tile(rows, a_rows, depth, packed + (p * k + k0) * w, c_rows, std::min(w, n - p * w),
             k0 == 0 ? zero_row<TC> : nullptr);
      }
    }
  }
}

// C = A · Bᵀ (M × N, ldc) for A (M × K, lda) and B packed by pack_panels.
// Per depth pass of gemm_depth_block, each tile of A rows meets every panel.
// scratch is unused (gemm_scratch_size). Precondition: K ≥ 1.
template <class T>
void panel_gemm(const T* a, std::int64_t lda, std::int64_t m, const T* packed, std::int64_t n, std::int64_t k, T* c,
                std::int64_t ldc, T*) {
  panel_passes(
      a, lda, m, packed, n, k, gemm_depth_block, c, ldc,
      [](std::int64_t rows, const T* const* a_rows, std::int64_t depth, const T* panel, T* const* c_rows,
         std::int64_t cols, const T* init) { gemm_tile_rows(rows, a_rows, 1, depth, panel, c_rows, cols, init); });
}

}  // namespace sphereocc::detail
