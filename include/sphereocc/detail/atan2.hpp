// atan2 for the geometry templates: one body for float scalars and float
// batches (so both paths give the same bits), libm / xsimd for double.
//
// The float kernel reduces (y, x) to t = n / d ∈ [−tan(π/8), tan(π/8)] with
// one division, evaluates atan(t) = t + t·t²·P(t²) with a degree-3 P fitted
// (relative minimax, our own fit) to 0.86 ulp on that interval, and adds the
// octant back: ≤ 2.5 ulp of π over the whole plane (tests/geometry). xsimd's
// atan2 spends two divisions per call and was the projection's bottleneck.
//
// Precondition: (y, x) ≠ (±0, ±0) (callers define that case themselves), and
// |x| + |y| does not overflow; geometry/spherical.hpp pre-scales its inputs so
// that the larger magnitude lies in [2^-60, 2^60].
#pragma once

#include <cmath>
#include <numbers>
#include <type_traits>

#include "sphereocc/detail/simd.hpp"

namespace sphereocc::detail {

template <real_like T>
T atan2(T y, T x) {
  using S = scalar_t<T>;
  if constexpr (std::is_same_v<S, float>) {
    using std::abs;
    using std::copysign;
    const T ax = abs(x), ay = abs(y);
    const auto steep = ay > ax;
    const T num = select(steep, ax, ay), den = select(steep, ay, ax);  // num ≤ den
    const auto wide = num > T(0.41421356f) * den;                      // t > tan(π/8)
    const T t = select(wide, num - den, num) / select(wide, num + den, den);
    const T z = t * t;
    const T p = ((T(0.08054945f) * z - T(0.13878040f)) * z + T(0.19977741f)) * z - T(0.33332950f);
    T a = t + t * z * p;
    a = select(wide, T(std::numbers::pi_v<float> / 4) + a, a);
    a = select(steep, T(std::numbers::pi_v<float> / 2) - a, a);
    a = select(x < T(0), T(std::numbers::pi_v<float>) - a, a);
    return copysign(a, y);
  } else {
    using std::atan2;
    return atan2(y, x);
  }
}

}  // namespace sphereocc::detail
