// Vector loops over a contiguous run of channels, the inner loops of the
// channels-last samplers: one xsimd batch expression each, with a scalar tail
// (and only the scalar loop when SPHEREOCC_HAS_SIMD is 0).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "sphereocc/detail/simd.hpp"

namespace sphereocc::detail {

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
  using batch = void;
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
