// The taps of one sample: which pixels a bilinear or nearest sample reads,
// with what weights, under a padding rule (sampling/padding.hpp). Shared by
// grid_sample, deformable attention and deformable convolution so that all
// three treat edges, NaN and huge coordinates alike.
//
// Every index is 64-bit and is produced only after the coordinate has been
// checked to lie in range, so no out-of-range float is ever converted; a tap
// that reads nothing has valid = false and index/offset 0, which is always
// safe to dereference in a non-empty map (kernels select 0 for its value, as
// PyTorch's masked gather does, so NaN or Inf stored at offset 0 never leaks).
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>

#include "sphereocc/sampling/padding.hpp"

namespace sphereocc::detail {

// Returns: i mod n in [0, n) for an integer-valued, finite f.
// Precondition: n > 0.
template <std::floating_point T>
inline std::int64_t wrap_index(T f, std::int64_t n) {
  if (std::abs(f) < T(0x1p62)) {
    const auto i = static_cast<std::int64_t>(f);
    if (i >= 0 && i < n) return i;  // the common cases: inside, or one period away
    if (i < 0 && i >= -n) return i + n;
    if (i >= n && i - n < n) return i - n;
    const std::int64_t r = i % n;
    return r < 0 ? r + n : r;
  }
  // fmod is exact, and long double holds every int64 n exactly.
  long double r = std::fmod(static_cast<long double>(f), static_cast<long double>(n));
  if (r < 0) r += static_cast<long double>(n);
  return std::clamp<std::int64_t>(static_cast<std::int64_t>(r), 0, n - 1);
}

// Returns: coordinate p on an axis of n > 0 pixels after the rule's clamp or
// reflection (PyTorch's arithmetic in T, with the reduction done by the exact
// fmod); NaN where the rule gives the sample no position.
template <edge_rule Rule, std::floating_point T>
inline T edge_coordinate(T p, std::int64_t n, bool align_corners) {
  constexpr T nan = std::numeric_limits<T>::quiet_NaN();
  const T last = static_cast<T>(n - 1);
  if constexpr (Rule == edge_rule::border) {
    return p != p ? nan : std::min(std::max(p, T(0)), last);
  } else if constexpr (Rule == edge_rule::reflection) {
    if (!(std::abs(p) <= std::numeric_limits<T>::max())) return nan;
    T reflected;
    if (align_corners) {
      if (n <= 1) return T(0);
      const T twice_span = last * 2;
      const T extra = std::fmod(std::abs(p), twice_span);
      reflected = std::min(extra, twice_span - extra);
    } else {
      const T low = T(-0.5), twice_span = static_cast<T>(n) * 2;
      const T extra = std::fmod(std::abs(p - low), twice_span);
      reflected = std::min(extra, twice_span - extra) + low;
    }
    return std::min(std::max(reflected, T(0)), last);
  } else if constexpr (Rule == edge_rule::wrap) {
    return std::abs(p) <= std::numeric_limits<T>::max() ? p : nan;
  } else {
    return p;
  }
}

// One axis of a bilinear sample: the pixels below and above the coordinate.
template <std::floating_point T>
struct linear_taps {
  std::int64_t index[2] = {0, 0};
  T weight[2] = {0, 0};  // 1 − frac, frac
  bool valid[2] = {false, false};
};

template <edge_rule Rule, std::floating_point T>
inline linear_taps<T> linear_axis(T p, std::int64_t n, bool align_corners) {
  linear_taps<T> taps;
  if (n <= 0) return taps;
  p = edge_coordinate<Rule>(p, n, align_corners);
  // Outside (−1, n) neither neighbour is in the map; NaN fails this test too.
  if constexpr (Rule == edge_rule::wrap) {
    if (p != p) return taps;
  } else {
    if (!(p > T(-1) && p < static_cast<T>(n))) return taps;
  }
  const T f = std::floor(p);
  const T frac = p - f;
  taps.weight[0] = T(1) - frac;
  taps.weight[1] = frac;
  if constexpr (Rule == edge_rule::wrap) {
    const std::int64_t i0 = wrap_index(f, n);
    taps.index[0] = i0;
    taps.index[1] = i0 + 1 == n ? 0 : i0 + 1;
    taps.valid[0] = taps.valid[1] = true;
  } else {
    const auto i0 = static_cast<std::int64_t>(f);  // in [−1, n − 1]
    taps.valid[0] = i0 >= 0 && i0 < n;
    taps.valid[1] = i0 + 1 >= 0 && i0 + 1 < n;
    taps.index[0] = taps.valid[0] ? i0 : 0;
    taps.index[1] = taps.valid[1] ? i0 + 1 : 0;
  }
  return taps;
}

// One axis of a nearest sample: round half to even, as PyTorch (nearbyint).
struct nearest_tap {
  std::int64_t index = 0;
  bool valid = false;
};

template <edge_rule Rule, std::floating_point T>
inline nearest_tap nearest_axis(T p, std::int64_t n, bool align_corners) {
  if (n <= 0) return {};
  const T r = std::nearbyint(edge_coordinate<Rule>(p, n, align_corners));
  if constexpr (Rule == edge_rule::wrap) {
    if (r != r) return {};
    return {wrap_index(r, n), true};
  } else {
    if (!(r >= 0 && r < static_cast<T>(n))) return {};
    const auto i = static_cast<std::int64_t>(r);
    if (i >= n) return {};
    return {i, true};
  }
}

// The four taps of a 2-D bilinear sample, in PyTorch's order nw, ne, sw, se
// (north = lower row index, west = lower column index). offset is
// row · row_stride + column · column_stride, 0 where valid is false.
template <std::floating_point T>
struct bilinear_taps {
  std::int64_t offset[4] = {0, 0, 0, 0};
  T weight[4] = {0, 0, 0, 0};
  bool valid[4] = {false, false, false, false};

  bool any() const { return valid[0] || valid[1] || valid[2] || valid[3]; }
};

template <edge_rule RuleX, edge_rule RuleY, std::floating_point T>
inline bilinear_taps<T> bilinear_corners(T x, T y, std::int64_t width, std::int64_t height, std::int64_t column_stride,
                                         std::int64_t row_stride, bool align_corners) {
  const auto tx = linear_axis<RuleX>(x, width, align_corners);
  const auto ty = linear_axis<RuleY>(y, height, align_corners);
  bilinear_taps<T> taps;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      const int k = 2 * a + b;
      taps.valid[k] = ty.valid[a] && tx.valid[b];
      taps.offset[k] = taps.valid[k] ? ty.index[a] * row_stride + tx.index[b] * column_stride : 0;
      taps.weight[k] = ty.weight[a] * tx.weight[b];
    }
  return taps;
}

// A 2-D nearest sample: the element offset it reads, or valid = false.
struct nearest_sample {
  std::int64_t offset = 0;
  bool valid = false;
};

template <edge_rule RuleX, edge_rule RuleY, std::floating_point T>
inline nearest_sample nearest_corner(T x, T y, std::int64_t width, std::int64_t height, std::int64_t column_stride,
                                     std::int64_t row_stride, bool align_corners) {
  const auto tx = nearest_axis<RuleX>(x, width, align_corners);
  const auto ty = nearest_axis<RuleY>(y, height, align_corners);
  if (!tx.valid || !ty.valid) return {};
  return {ty.index * row_stride + tx.index * column_stride, true};
}

// Calls fn.template operator()<RuleX, RuleY>() for a validated padding, so
// kernels branch on the rules once, not per sample.
template <class Fn>
inline decltype(auto) dispatch_padding(const sampling_padding& padding, Fn&& fn) {
  padding.validate();
  using enum edge_rule;
  if (padding.x == wrap)
    return padding.y == border ? fn.template operator()<wrap, border>() : fn.template operator()<wrap, zeros>();
  switch (padding.x) {
    case border: return fn.template operator()<border, border>();
    case reflection: return fn.template operator()<reflection, reflection>();
    default: return fn.template operator()<zeros, zeros>();
  }
}

}  // namespace sphereocc::detail
