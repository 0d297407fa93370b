// The bf16 register kernel beside panel_gemm.hpp's float one: the same tile
// of C (tile_rows<float> × panel_width<float> float accumulators), with A
// and B in bfloat16 and AVX-512 BF16's vdpbf16ps doing two multiply-adds per
// lane and instruction.
//
// bf16 is the upper half of a float (8 exponent bits, 7 fraction bits), so a
// product of two is exact in float and only the sums round. Data come in
// pairs of consecutive k in one 32-bit word, low half first: a row of A is
// ceil(depth / 2) words, a panel of B is [k / 2][panel_width] words. An odd
// depth is padded with a zero half. vdpbf16ps adds both products of a pair
// to the float accumulator; neither rounding order nor the instruction's
// treatment of denormals (flushed, on the CPUs seen) is relied on.
//
// The kernel is compiled for the instructions whatever the build's -march
// (a target attribute) and chosen at run time: bf16_supported() tells whether
// this CPU and build can run it. Panels of 8, 16 or 32 columns are whole or
// masked 16-lane registers.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include "sphereocc/detail/panel_gemm.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SPHEREOCC_BF16_KERNEL 1
#else
#define SPHEREOCC_BF16_KERNEL 0
#endif

namespace sphereocc::detail {

// Returns: the bf16 nearest to f, ties to even; NaN stays NaN (quieted),
// ±Inf stays ±Inf, and a float too large for bf16's range rounds to ±Inf
// as the conversion instruction does.
inline std::uint16_t to_bf16(float f) {
  const auto u = std::bit_cast<std::uint32_t>(f);
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<std::uint16_t>((u >> 16) | 0x40u);
  return static_cast<std::uint16_t>((u + 0x7fffu + ((u >> 16) & 1u)) >> 16);
}
inline float from_bf16(std::uint16_t h) { return std::bit_cast<float>(static_cast<std::uint32_t>(h) << 16); }
inline std::uint32_t bf16_pair(float lo, float hi) {
  return static_cast<std::uint32_t>(to_bf16(lo)) | static_cast<std::uint32_t>(to_bf16(hi)) << 16;
}

// Returns: whether bf16_gemm_tile can run here: an x86-64 CPU with
// AVX-512 F, BW and BF16, and a SIMD build (SPHEREOCC_NO_SIMD asks for none).
inline bool bf16_supported() {
#if SPHEREOCC_BF16_KERNEL && SPHEREOCC_HAS_SIMD
  static const bool supported =
      __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512bf16");
  return supported;
#else
  return false;
#endif
}

// Packs panels [p0, p1) of B (N columns × K = segments · seg_depth rows,
// element (kk, j) at b[kk · k_stride + j · n_stride]) into bf16 pairs:
// [panel][segments · ceil(seg_depth / 2)][panel_width<float>] words, each
// segment padded to an even depth, the last panel to whole columns, with
// zeros.
inline void pack_panels_bf16(const float* b, std::int64_t k_stride, std::int64_t n_stride, std::int64_t n,
                             std::int64_t segments, std::int64_t seg_depth, std::int64_t p0, std::int64_t p1,
                             std::uint32_t* packed) {
  constexpr std::int64_t w = panel_width<float>;
  const std::int64_t pairs = (seg_depth + 1) / 2;
  for (std::int64_t p = p0; p < p1; ++p) {
    std::uint32_t* out = packed + p * segments * pairs * w;
    for (std::int64_t s = 0; s < segments; ++s)
      for (std::int64_t q = 0; q < pairs; ++q, out += w)
        for (std::int64_t j = 0; j < w; ++j) {
          const std::int64_t col = p * w + j;
          const auto at = [&](std::int64_t kk) {
            return col < n && kk < seg_depth ? b[(s * seg_depth + kk) * k_stride + col * n_stride] : 0.0f;
          };
          out[j] = bf16_pair(at(2 * q), at(2 * q + 1));
        }
  }
}

#if SPHEREOCC_BF16_KERNEL
#define SPHEREOCC_BF16_TARGET __attribute__((target("avx512f,avx512bw,avx512bf16")))

// Converts n floats to n bf16 (ceil(n / 2) words, an odd n padded with a zero
// half), rounding to nearest even as to_bf16 does.
SPHEREOCC_BF16_TARGET inline void convert_bf16(const float* x, std::int64_t n, std::uint32_t* out) {
  std::int64_t i = 0;
  for (; i + 32 <= n; i += 32)
    _mm512_storeu_si512(out + i / 2, (__m512i)_mm512_cvtne2ps_pbh(_mm512_loadu_ps(x + i + 16), _mm512_loadu_ps(x + i)));
  if (i < n) {
    const std::int64_t rest = n - i;
    const auto lo = static_cast<__mmask16>(rest >= 16 ? 0xffff : (1u << rest) - 1);
    const auto hi = static_cast<__mmask16>(rest <= 16 ? 0 : (1u << (rest - 16)) - 1);
    const __m512i v =
        (__m512i)_mm512_cvtne2ps_pbh(_mm512_maskz_loadu_ps(hi, x + i + 16), _mm512_maskz_loadu_ps(lo, x + i));
    _mm512_mask_storeu_epi32(out + i / 2, static_cast<__mmask16>((1u << ((rest + 1) / 2)) - 1), v);
  }
}

// The kernel. For r < Rows: C_r[0, cols) = start + Σ_s Σ_{q < pairs}
// a[s · tile_rows + r][q] · panel[s · pairs + q][·] (each word two products),
// with start as gemm_tile's: init[0, panel_width) when given, else C_r.
template <std::int64_t Rows>
SPHEREOCC_BF16_TARGET void bf16_gemm_tile(const std::uint32_t* const* a, std::int64_t segments, std::int64_t pairs,
                                          const std::uint32_t* panel, float* const* c, std::int64_t cols,
                                          const float* init) {
  constexpr std::int64_t w = panel_width<float>, mr = tile_rows<float>;
  constexpr std::int64_t regs = (w + 15) / 16;
  constexpr auto full = static_cast<__mmask16>(w >= 16 ? 0xffffu : (1u << (w & 15)) - 1u);
  const auto mask = [&](std::int64_t v) {
    const std::int64_t lanes = std::min<std::int64_t>(16, cols - 16 * v);
    return static_cast<__mmask16>(lanes <= 0 ? 0 : lanes >= 16 ? 0xffff : (1u << lanes) - 1);
  };
  // The loops over rows and registers are unrolled so that the
  // accumulators stay in registers (GCC keeps them in memory otherwise).
  __m512 acc[Rows][regs];
#pragma GCC unroll 16
  for (std::int64_t r = 0; r < Rows; ++r)
#pragma GCC unroll 2
    for (std::int64_t v = 0; v < regs; ++v)
      acc[r][v] = init ? _mm512_maskz_loadu_ps(full, init + 16 * v) : _mm512_maskz_loadu_ps(mask(v), c[r] + 16 * v);
  const std::uint32_t* b = panel;
  for (std::int64_t s = 0; s < segments; ++s) {
    const std::uint32_t* rows[Rows];
#pragma GCC unroll 16
    for (std::int64_t r = 0; r < Rows; ++r) rows[r] = a[s * mr + r];
    for (std::int64_t q = 0; q < pairs; ++q, b += w) {
      __m512bh bv[regs];
#pragma GCC unroll 2
      for (std::int64_t v = 0; v < regs; ++v) bv[v] = (__m512bh)_mm512_maskz_loadu_epi32(full, b + 16 * v);
#pragma GCC unroll 16
      for (std::int64_t r = 0; r < Rows; ++r) {
        const auto x = (__m512bh)_mm512_set1_epi32(static_cast<int>(rows[r][q]));
#pragma GCC unroll 2
        for (std::int64_t v = 0; v < regs; ++v) acc[r][v] = _mm512_dpbf16_ps(acc[r][v], x, bv[v]);
      }
    }
  }
#pragma GCC unroll 16
  for (std::int64_t r = 0; r < Rows; ++r)
#pragma GCC unroll 2
    for (std::int64_t v = 0; v < regs; ++v) _mm512_mask_storeu_ps(c[r] + 16 * v, mask(v), acc[r][v]);
}

// bf16_gemm_tile for a run-time row count 1 ≤ rows ≤ tile_rows<float>.
// Precondition: bf16_supported().
inline void bf16_gemm_tile_rows(std::int64_t rows, const std::uint32_t* const* a, std::int64_t segments,
                                std::int64_t pairs, const std::uint32_t* panel, float* const* c, std::int64_t cols,
                                const float* init) {
  [&]<std::int64_t... R>(std::integer_sequence<std::int64_t, R...>) {
    ((rows == R + 1 ? bf16_gemm_tile<R + 1>(a, segments, pairs, panel, c, cols, init) : void()), ...);
  }(std::make_integer_sequence<std::int64_t, tile_rows<float>>{});
}
// C = A · Bᵀ (m × n, ldc), overwritten, for A as m rows of `pairs` words
// (row stride lda words) and B packed by pack_panels_bf16 as one segment of
// 2 · pairs rows: panel_gemm's loop (panel_passes), gemm_depth_block values
// deep per pass.
// Precondition: bf16_supported(), pairs ≥ 1.
inline void bf16_panel_gemm(const std::uint32_t* a, std::int64_t lda, std::int64_t m, const std::uint32_t* packed,
                            std::int64_t n, std::int64_t pairs, float* c, std::int64_t ldc) {
  panel_passes(a, lda, m, packed, n, pairs, gemm_depth_block / 2, c, ldc,
               [](std::int64_t rows, const std::uint32_t* const* a_rows, std::int64_t depth, const std::uint32_t* panel,
                  float* const* c_rows, std::int64_t cols,
                  const float* init) { bf16_gemm_tile_rows(rows, a_rows, 1, depth, panel, c_rows, cols, init); });
}
#else
// Without the instructions in the compiler's reach: bf16_supported() is
// false, and these are never called.
inline void convert_bf16(const float*, std::int64_t, std::uint32_t*) {
  throw std::logic_error("convert_bf16: no bf16 kernel in this build");
}
inline void bf16_gemm_tile_rows(std::int64_t, const std::uint32_t* const*, std::int64_t, std::int64_t,
                                const std::uint32_t*, float* const*, std::int64_t, const float*) {
  throw std::logic_error("bf16_gemm_tile_rows: no bf16 kernel in this build");
}
inline void bf16_panel_gemm(const std::uint32_t*, std::int64_t, std::int64_t, const std::uint32_t*, std::int64_t,
                            std::int64_t, float*, std::int64_t) {
  throw std::logic_error("bf16_panel_gemm: no bf16 kernel in this build");
}
#endif

}  // namespace sphereocc::detail
