// Geometric descriptors of voxel centres (paper §CSRR and §SER, docs/spec.md §2).
//
// Frame: the LiDAR/world frame of geometry/spherical.hpp (x forward, y left,
// z up, metres); θ = atan2(y, x).
//   CSRR descriptor c = [x, y, sin θ, cos θ, z, ρ]   (6 values)
//   SER (RTZ) descriptor t = [ρ, z, sin θ, cos θ]     (4 values)
//   Cartesian descriptor  [x, y, z]                  (3 values, SER ablation)
// Scaling (our choice; the paper gives none): x, y, ρ divided by the grid's
// half-extent in x (50 m by default); z mapped linearly from [z_min, z_max]
// to [-1, 1]; sin θ and cos θ as they are.
//
// sin θ = y / ρ and cos θ = x / ρ are computed from the coordinates directly
// (no trigonometry). On the z axis (ρ = 0), θ = 0: sin θ = 0, cos θ = 1.
// Any NaN or ±Inf coordinate makes every component NaN.
#pragma once

#include <array>
#include <stdexcept>

#include "sphereocc/detail/simd.hpp"
#include "sphereocc/geometry/spherical.hpp"

namespace sphereocc {

// Invariant (checked by validate()): half_extent_x > 0, z_min < z_max, all finite.
struct descriptor_scaling {
  double half_extent_x = 50.0;
  double z_min = -5.0;
  double z_max = 3.0;

  void validate() const {
    if (!(half_extent_x > 0 && half_extent_x < std::numeric_limits<double>::infinity()))
      throw std::invalid_argument("descriptor_scaling: half_extent_x must be positive and finite");
    if (!(z_min < z_max) || !std::isfinite(z_min) || !std::isfinite(z_max))
      throw std::invalid_argument("descriptor_scaling: need finite z_min < z_max");
  }
};

namespace detail {
template <real_like T>
struct scaled_polar {
  T x, y, z, rho, sin_theta, cos_theta;
};

template <real_like T>
scaled_polar<T> scaled_polar_of(const descriptor_scaling& k, T x, T y, T z) {
  using S = scalar_t<T>;
  const T rho = horizontal_range(x, y);
  const auto axis = rho == T(0);
  const T one(1), zero(0);
  const T d = select(axis, one, rho);
  const T inv_half(static_cast<S>(1.0 / k.half_extent_x));
  const T z_scale(static_cast<S>(2.0 / (k.z_max - k.z_min)));
  const T z_mid(static_cast<S>(0.5 * (k.z_max + k.z_min)));
  const T nan(std::numeric_limits<S>::quiet_NaN());
  const auto finite = all_finite(x, y, z);
  auto f = [&](T value) { return select(finite, value, nan); };
  return {f(x * inv_half),
          f(y * inv_half),
          f((z - z_mid) * z_scale),
          f(rho * inv_half),
          f(select(axis, zero, y / d)),
          f(select(axis, one, x / d))};
}
}  // namespace detail

// Returns: the CSRR descriptor [x, y, sin θ, cos θ, z, ρ] of (x, y, z), scaled.
template <real_like T>
std::array<T, 6> xyz_to_csrr(const descriptor_scaling& k, T x, T y, T z) {
  const auto p = detail::scaled_polar_of(k, x, y, z);
  return {p.x, p.y, p.sin_theta, p.cos_theta, p.z, p.rho};
}

// Returns: the SER (RTZ) descriptor [ρ, z, sin θ, cos θ] of (x, y, z), scaled.
template <real_like T>
std::array<T, 4> xyz_to_rtz(const descriptor_scaling& k, T x, T y, T z) {
  const auto p = detail::scaled_polar_of(k, x, y, z);
  return {p.rho, p.z, p.sin_theta, p.cos_theta};
}

// Returns: the Cartesian descriptor [x, y, z] of (x, y, z), scaled.
template <real_like T>
std::array<T, 3> xyz_to_cartesian_descriptor(const descriptor_scaling& k, T x, T y, T z) {
  const auto p = detail::scaled_polar_of(k, x, y, z);
  return {p.x, p.y, p.z};
}

}  // namespace sphereocc
