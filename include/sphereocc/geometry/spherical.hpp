// Cartesian ↔ spherical coordinates (paper eq. 1).
//
// Frame: right-handed, x forward (ego heading), y left, z up; metres.
// Azimuth   θ = atan2(y, x) ∈ [-π, π), counter-clockwise seen from above, 0 on +x.
// Elevation φ = asin(z / r) ∈ [-π/2, π/2], positive above the horizon.
// Range     r = |p| ≥ 0; horizontal range ρ = sqrt(x² + y²).
//
// Degenerate input, the same on every path (scalar and SIMD lanes):
// - any coordinate NaN or ±Inf → θ, φ, r, ρ all NaN;
// - on the z axis (x and y both ±0) θ = 0, and φ = ±π/2 by the sign of z;
// - at the origin (all ±0) θ = 0, φ = 0, r = 0;
// - θ that rounds to +π is returned as −π, so θ < π always;
// - tiny (1e-40) and huge (1e38) coordinates keep full accuracy in θ and φ:
//   such points are scaled by an exact power of two first, so no square
//   underflows or overflows; only r itself can overflow to +Inf when
//   |p| exceeds the largest finite value, and a subnormal r has only the
//   precision a subnormal has.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

#include "sphereocc/detail/atan2.hpp"
#include "sphereocc/detail/simd.hpp"

namespace sphereocc {

template <real_like T>
struct spherical {
  T azimuth;    // θ ∈ [-π, π), radians
  T elevation;  // φ ∈ [-π/2, π/2], radians
  T range;      // r ≥ 0, metres
};

// Worst error of xyz_to_spherical's angles against the exact values, in units
// of the type's epsilon (radians / ε), on finite input and every path.
// Measured in tests/geometry/spherical_test.cpp over 10^6 random points plus
// the adversarial set; see docs/geometry.md.
inline constexpr double max_xyz_to_spherical_angle_error_eps = 4.0;

// Worst relative error of xyz_to_spherical's range, in units of ε, where the
// exact range is finite.
inline constexpr double max_spherical_range_error_eps = 4.0;

// Worst error of spherical_to_xyz(xyz_to_spherical(p)) against p, relative to
// |p|, in units of ε.
inline constexpr double max_spherical_roundtrip_error_eps = 8.0;

// Worst difference between an xsimd lane and the scalar path for the same
// input: angles in units of ε (radians / ε, azimuth compared on the circle),
// ranges relative, in units of ε.
inline constexpr double max_simd_vs_scalar_error_eps = 4.0;

namespace detail {
// The power of two that brings magnitude m into [2^-60, 2^60] (float) or
// [2^-500, 2^500] (double), where squares neither underflow nor overflow; 1
// inside it, so ordinary input is not touched. Scaling by a power of two is
// exact, which keeps every lane's result independent of its neighbours' and
// equal to the unscaled computation wherever that one is safe.
template <real_like T>
struct exact_scale {
  T to, from;  // multiply by `to` before, by `from` after
};

template <real_like T>
exact_scale<T> exact_scale_for(T m) {
  using S = scalar_t<T>;
  constexpr int window = std::is_same_v<S, float> ? 60 : 500;
  constexpr int shift = std::is_same_v<S, float> ? 100 : 600;
  const T one(1), up(std::ldexp(S(1), shift)), down(std::ldexp(S(1), -shift));
  const auto tiny = m < T(std::ldexp(S(1), -window));
  const auto huge = m > T(std::ldexp(S(1), window));
  return {select(tiny, up, select(huge, down, one)), select(tiny, down, select(huge, up, one))};
}

template <real_like T>
constexpr auto all_finite(T x, T y, T z) {
  return is_finite(x) && is_finite(y) && is_finite(z);
}
}  // namespace detail

// Returns: ρ = sqrt(x² + y²) without underflow or overflow of the squares
// (only ρ itself can overflow to +Inf); NaN if x or y is NaN or ±Inf.
template <real_like T>
T horizontal_range(T x, T y) {
  using std::abs;
  using std::max;
  using std::sqrt;
  const auto k = detail::exact_scale_for(max(abs(x), abs(y)));
  const T xs = x * k.to, ys = y * k.to;
  const T nan(std::numeric_limits<scalar_t<T>>::quiet_NaN());
  return select(is_finite(x) && is_finite(y), sqrt(xs * xs + ys * ys) * k.from, nan);
}

// Returns: (θ, φ, r) of the point (x, y, z), with the degenerate cases of the
// header comment.
// Inverse: spherical_to_xyz, within max_spherical_roundtrip_error_eps.
template <real_like T>
spherical<T> xyz_to_spherical(T x, T y, T z) {
  using std::abs;
  using std::max;
  using std::sqrt;
  using S = scalar_t<T>;
  const T pi(std::numbers::pi_v<S>);
  const T zero(0);
  const T nan(std::numeric_limits<S>::quiet_NaN());

  // θ from (x, y) scaled by their own magnitude: z must not decide it, or a
  // horizontal part tiny next to z would be lost. θ = 0 on the z axis, where
  // atan2(±0, ±0) is NaN in xsimd and ±0/±π in libm.
  const T horizontal = max(abs(x), abs(y));
  const auto kh = detail::exact_scale_for(horizontal);
  T theta = select(horizontal > zero, detail::atan2(y * kh.to, x * kh.to), zero);
  theta = select(theta >= pi, -pi, theta);

  // φ and r from (x, y, z) scaled by the largest magnitude; φ = 0 at the origin.
  const T m = max(horizontal, abs(z));
  const auto k = detail::exact_scale_for(m);
  const T xs = x * k.to, ys = y * k.to, zs = z * k.to;
  const T rho2 = xs * xs + ys * ys;
  const T phi = select(m > zero, detail::atan2(zs, sqrt(rho2)), zero);
  const T r = sqrt(rho2 + zs * zs) * k.from;

  const auto finite = detail::all_finite(x, y, z);
  return {select(finite, theta, nan), select(finite, phi, nan), select(finite, r, nan)};
}

template <real_like T>
struct xyz {
  T x, y, z;
};

// Returns: r · (cos φ cos θ, cos φ sin θ, sin φ) for any θ, φ (no range
// reduction is needed); NaN where an input is NaN or ±Inf.
// Inverse: xyz_to_spherical, within max_spherical_roundtrip_error_eps.
template <real_like T>
constexpr xyz<T> spherical_to_xyz(T azimuth, T elevation, T range) {
  using std::cos;
  using std::sin;
  const T c = cos(elevation);
  return {range * c * cos(azimuth), range * c * sin(azimuth), range * sin(elevation)};
}

}  // namespace sphereocc
