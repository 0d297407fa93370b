// Vector loops of the samplers: over a contiguous run of channels (the inner
// loops of the channels-last samplers) or over the points of one channel
// plane (channels-first grid_sample, gathering). One xsimd batch expression
// each, with a scalar tail (and only the scalar loop when SPHEREOCC_HAS_SIMD
// is 0).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "sphereocc/detail/simd.hpp"

namespace sphereocc::detail {

// Offsets of the gathering loops: as wide as T, so that a batch of offsets has
// as many lanes as a batch of T (callers take them only where offsets fit).
template <class T>
using tap_offset_t = std::conditional_t<sizeof(T) == 4, std::int32_t, std::int64_t>;

#if SPHEREOCC_HAS_SIMD
// Returns: base[index[i]] in lane i. The hardware gather where the default
// architecture has one: xsimd 8.1's batch::gather misses its own AVX2 and
// AVX-512 overloads (their template parameters do not take its explicit
// arguments) and inserts lane by lane, which measured 10× slower than the
// scalar loop here.
template <class T>
inline xsimd::batch<T> gather_lanes(const T* base, const xsimd::batch<tap_offset_t<T>>& index) {
  static_assert(sizeof(T) == 4 || sizeof(T) == 8);
#if XSIMD_WITH_AVX512F
  if constexpr (sizeof(T) == 4) return _mm512_i32gather_ps(index, base, 4);
  else return _mm512_i64gather_pd(index, base, 8);
#elif XSIMD_WITH_AVX2
  if constexpr (sizeof(T) == 4) return _mm256_i32gather_ps(base, index, 4);
  else return _mm256_i64gather_pd(base, index, 8);
#else
  return xsimd::batch<T>::gather(base, index);
#endif
}
#endif

// out[j] = ((v0·w0 + v1·w1) + v2·w2) + v3·w3 for j < n, where v_t =
// plane[offset[t][j]], or 0 where offset[t][j] < 0 (such a tap is never read,
// so NaN or Inf cannot leak from it). The order and association are
// blend_taps', lane by lane and in the scalar tail alike. Offsets of type
// tap_offset_t<T> gather a batch of points at once.
template <class T, class Offset>
inline void gather_bilinear(T* out, const T* plane, const Offset* const offset[4], const T* const weight[4],
                            std::int64_t n) {
  std::int64_t j = 0;
#if SPHEREOCC_HAS_SIMD
  if constexpr (std::is_same_v<Offset, tap_offset_t<T>>) {
    using batch = xsimd::batch<T>;
    using ibatch = xsimd::batch<Offset>;
    static_assert(batch::size == ibatch::size);
    constexpr auto width = static_cast<std::int64_t>(batch::size);
    const ibatch first(0);
    const batch zero(T(0));
    for (; j + width <= n; j += width) {
      batch v[4];
      for (int t = 0; t < 4; ++t) {
        const ibatch i = ibatch::load_unaligned(offset[t] + j);
        const auto read = xsimd::bool_cast(i >= first);
        v[t] = xsimd::select(read, gather_lanes(plane, xsimd::max(i, first)), zero);
      }
      const batch w0 = batch::load_unaligned(weight[0] + j), w1 = batch::load_unaligned(weight[1] + j);
      const batch w2 = batch::load_unaligned(weight[2] + j), w3 = batch::load_unaligned(weight[3] + j);
      (((v[0] * w0 + v[1] * w1) + v[2] * w2) + v[3] * w3).store_unaligned(out + j);
    }
  }
#endif
  for (; j < n; ++j) {
    T v[4];
    for (int t = 0; t < 4; ++t) v[t] = offset[t][j] >= 0 ? plane[offset[t][j]] : T(0);
    out[j] = ((v[0] * weight[0][j] + v[1] * weight[1][j]) + v[2] * weight[2][j]) + v[3] * weight[3][j];
  }
}

// out[j] = plane[offset[j]], or 0 where offset[j] < 0 (never read), j < n.
template <class T, class Offset>
inline void gather_nearest(T* out, const T* plane, const Offset* offset, std::int64_t n) {
  std::int64_t j = 0;
#if SPHEREOCC_HAS_SIMD
  if constexpr (std::is_same_v<Offset, tap_offset_t<T>>) {
    using batch = xsimd::batch<T>;
    using ibatch = xsimd::batch<Offset>;
    constexpr auto width = static_cast<std::int64_t>(batch::size);
    const ibatch first(0);
    for (; j + width <= n; j += width) {
      const ibatch i = ibatch::load_unaligned(offset + j);
      xsimd::select(xsimd::bool_cast(i >= first), gather_lanes(plane, xsimd::max(i, first)), batch(T(0)))
          .store_unaligned(out + j);
    }
  }
#endif
  for (; j < n; ++j) out[j] = offset[j] >= 0 ? plane[offset[j]] : T(0);
}

// out[c] = (((v0·w0 + v1·w1) + v2·w2) + v3·w3) · scale for c < n, where
// v_t = rows[t][c] if valid[t], else 0 (the four bilinear taps in PyTorch's
// order and association; an invalid tap's value is replaced, never multiplied,
// so NaN or Inf there cannot leak). Precondition: every row is readable for n
// elements, invalid ones included.
template <class T>
inline void blend_taps(T* out, const T* const rows[4], const T weight[4], const bool valid[4], std::int64_t n,
                       T scale) {
  std::int64_t c = 0;
#if SPHEREOCC_HAS_SIMD
  using batch = xsimd::batch<T>;
  constexpr auto width = static_cast<std::int64_t>(batch::size);
  if (n >= width) {
    const batch zero(T(0));
    const xsimd::batch_bool<T> m0(valid[0]), m1(valid[1]), m2(valid[2]), m3(valid[3]);
    const batch w0(weight[0]), w1(weight[1]), w2(weight[2]), w3(weight[3]), s(scale);
    for (; c + width <= n; c += width) {
      const batch v0 = xsimd::select(m0, batch::load_unaligned(rows[0] + c), zero);
      const batch v1 = xsimd::select(m1, batch::load_unaligned(rows[1] + c), zero);
      const batch v2 = xsimd::select(m2, batch::load_unaligned(rows[2] + c), zero);
      const batch v3 = xsimd::select(m3, batch::load_unaligned(rows[3] + c), zero);
      ((((v0 * w0 + v1 * w1) + v2 * w2) + v3 * w3) * s).store_unaligned(out + c);
    }
  }
#endif
  for (; c < n; ++c) {
    const T v0 = valid[0] ? rows[0][c] : T(0), v1 = valid[1] ? rows[1][c] : T(0);
    const T v2 = valid[2] ? rows[2][c] : T(0), v3 = valid[3] ? rows[3][c] : T(0);
    out[c] = (((v0 * weight[0] + v1 * weight[1]) + v2 * weight[2]) + v3 * weight[3]) * scale;
  }
}

// acc[c] += w · row[c] for c < n.
template <class T>
inline void accumulate_row(T* acc, const T* row, T w, std::int64_t n) {
  std::int64_t c = 0;
#if SPHEREOCC_HAS_SIMD
  using batch = xsimd::batch<T>;
  constexpr auto width = static_cast<std::int64_t>(batch::size);
  const batch wb(w);
  for (; c + width <= n; c += width)
    xsimd::fma(wb, batch::load_unaligned(row + c), batch::load_unaligned(acc + c)).store_unaligned(acc + c);
#endif
  for (; c < n; ++c) acc[c] = std::fma(w, row[c], acc[c]);
}

#if SPHEREOCC_HAS_SIMD
// The widest batch of the enabled instruction sets whose size divides N, or
// void when there is none.
template <class T, std::size_t N, std::size_t Width = 64 / sizeof(T)>
struct divisor_batch {
  using candidate = xsimd::make_sized_batch_t<T, Width>;
  using type = std::conditional_t<N % Width == 0 && !std::is_void_v<candidate>, candidate,
                                  typename divisor_batch<T, N, Width / 2>::type>;
};
template <class T, std::size_t N>
struct divisor_batch<T, N, 1> {
  using type = void;
};
#endif

// N accumulators held in registers: the per-head output of a deformable
// attention query while its samples are summed, one fused multiply-add per
// element and tap.
template <class T, std::size_t N>
class lane_tile {
#if SPHEREOCC_HAS_SIMD
  using batch = typename divisor_batch<T, N>::type;
#else
  // void, spelled as a dependent type so that the batch branches below are
  // discarded, not checked.
  using batch = std::conditional_t<sizeof(T) == 0, T, void>;
#endif
  static constexpr bool scalar = std::is_void_v<batch>;
  using element = std::conditional_t<scalar, T, batch>;
  static constexpr std::size_t width = sizeof(element) / sizeof(T);

 public:
  lane_tile() { acc_.fill(element(T(0))); }

  void add(const T* row, T w) {
    if constexpr (scalar) {
      for (std::size_t c = 0; c < N; ++c) acc_[c] = std::fma(w, row[c], acc_[c]);
    } else {
      const batch wb(w);
      for (std::size_t i = 0; i < acc_.size(); ++i)
        acc_[i] = xsimd::fma(wb, batch::load_unaligned(row + i * width), acc_[i]);
    }
  }

  // acc += other, element by element.
  void add(const lane_tile& other) {
    for (std::size_t i = 0; i < acc_.size(); ++i) acc_[i] += other.acc_[i];
  }

  void store(T* out) const {
    if constexpr (scalar) {
      for (std::size_t c = 0; c < N; ++c) out[c] = acc_[c];
    } else {
      for (std::size_t i = 0; i < acc_.size(); ++i) acc_[i].store_unaligned(out + i * width);
    }
  }

 private:
  std::array<element, N / width> acc_;
};

}  // namespace sphereocc::detail
