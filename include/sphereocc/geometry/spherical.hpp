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
//   the maths runs on the coordinates scaled by their largest magnitude, so
//   nothing underflows or overflows; only r itself can overflow to +Inf when
//   |p| exceeds the largest finite value, and a subnormal r has only the
//   precision a subnormal has.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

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
// (x, y, z) divided by m = max(|x|, |y|, |z|), so that no square of them
// underflows or overflows, and m itself; all four are 0 at the origin.
template <real_like T>
struct scaled_xyz {
  T x, y, z, m;
};

template <real_like T>
constexpr scaled_xyz<T> scale_by_max(T x, T y, T z) {
  using std::abs;
  using std::max;
  const T m = max(max(abs(x), abs(y)), abs(z));
  const auto nonzero = m > T(0);
  const T one(1);
  const T d = select(nonzero, m, one);
  return {x / d, y / d, z / d, m};
}

template <real_like T>
constexpr auto all_finite(T x, T y, T z) {
  return is_finite(x) && is_finite(y) && is_finite(z);
}
}  // namespace detail

// Returns: ρ = sqrt(x² + y²) without underflow or overflow of the squares
// (only ρ itself can overflow to +Inf); NaN if x or y is NaN or ±Inf.
template <real_like T>
constexpr T horizontal_range(T x, T y) {
  using std::abs;
  using std::max;
  using std::sqrt;
  const T m = max(abs(x), abs(y));
  const T one(1);
  const T d = select(m > T(0), m, one);
  const T xs = x / d, ys = y / d;
  const T nan(std::numeric_limits<scalar_t<T>>::quiet_NaN());
  return select(is_finite(x) && is_finite(y), m * sqrt(xs * xs + ys * ys), nan);
}

// Returns: (θ, φ, r) of the point (x, y, z), with the degenerate cases of the
// header comment.
// Inverse: spherical_to_xyz, within max_spherical_roundtrip_error_eps.
template <real_like T>
constexpr spherical<T> xyz_to_spherical(T x, T y, T z) {
  using std::atan2;
  using std::sqrt;
  using S = scalar_t<T>;
  const T pi(std::numbers::pi_v<S>);
  const T zero(0);
  const T nan(std::numeric_limits<S>::quiet_NaN());

  // θ from the unscaled coordinates: atan2 is exact in ratio at any
  // magnitude, and scaling could flush a horizontal part that is tiny next
  // to z. atan2(±0, ±0) is NaN in xsimd and ±0/±π in libm; θ = 0 there.
  T theta = select(x == zero && y == zero, zero, atan2(y, x));
  theta = select(theta >= pi, -pi, theta);
  // φ and r from the coordinates scaled by their largest magnitude, so that
  // no square underflows or overflows; φ = 0 at the origin.
  const auto s = detail::scale_by_max(x, y, z);
  const T rho2 = s.x * s.x + s.y * s.y;
  const T phi = select(s.m > zero, atan2(s.z, sqrt(rho2)), zero);
  const T r = s.m * sqrt(rho2 + s.z * s.z);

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
