// The equirectangular (ERP) camera of a 360° image (paper eq. 2).
//
// Frame: the spherical coordinates of geometry/spherical.hpp (θ ∈ [-π, π),
// 0 on +x = ego heading; φ positive above the horizon).
// Pixels: continuous coordinates (u, v), origin at the top-left corner of the
// top-left pixel, u to the right, v down; pixel (i, j) (row i, column j) has
// its centre at (u, v) = (j + 0.5, i + 0.5).
//   u = (θ + π) / (2π) · W         θ = -π at u = 0, θ = 0 (heading) at u = W/2
//   v = (φ_max − φ) / (φ_max − φ_min) · H
// The image is periodic in u: u ∈ [0, W) always on output, u = W is u = 0.
// Normalised coordinates s = (u / W, v / H) ∈ [0, 1)² inside the image, the
// convention of deformable-attention reference points.
//
// Degenerate input: NaN/±Inf anywhere → NaN outputs and valid = false; the
// origin has no direction, so it projects to θ = φ = 0 with valid = false;
// elevations outside [φ_min, φ_max] give v outside [0, H), valid = false.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/detail/simd.hpp"
#include "sphereocc/geometry/spherical.hpp"

namespace sphereocc {

// An ERP camera: image size and the elevations of the top (v = 0) and the
// bottom (v = H) image edges.
// Invariant (checked by validate()): width, height > 0 and
// -π/2 ≤ phi_min < phi_max ≤ π/2.
struct erp_camera {
  std::int64_t width = 2496;
  std::int64_t height = 512;
  double phi_min = -0.815;  // radians, -46.70°: Spheriverse's lower edge
  double phi_max = std::numbers::pi / 2;

  // The Spheriverse camera at the network input size (docs/spec.md §4).
  static constexpr erp_camera spheriverse() { return {}; }
  // The Spheriverse camera at its native 5188 × 1979 resolution.
  static constexpr erp_camera spheriverse_native() { return {5188, 1979}; }

  constexpr double vertical_fov() const { return phi_max - phi_min; }

  // Throws std::invalid_argument when the invariant does not hold.
  void validate() const {
    if (width <= 0 || height <= 0)
      throw std::invalid_argument("erp_camera: size " + std::to_string(width) + "x" + std::to_string(height) +
                                  " is not positive");
    if (!(phi_min >= -std::numbers::pi / 2 && phi_min < phi_max && phi_max <= std::numbers::pi / 2))
      throw std::invalid_argument("erp_camera: need -pi/2 <= phi_min < phi_max <= pi/2, got [" +
                                  std::to_string(phi_min) + ", " + std::to_string(phi_max) + "]");
  }
};

template <real_like T>
struct erp_pixel {
  T u;  // [0, W) for finite input
  T v;  // [0, H) inside the vertical field of view
};

// A projected point; valid is a bool, or an xsimd batch_bool for batches.
template <real_like T, class Mask>
struct erp_projection {
  T u, v;
  Mask valid;
};

// Worst |u − u_exact| and |v − v_exact| of xyz_to_erp at the native width
// 5188 px, for finite points in the field of view, in pixels (float and
// double paths, scalar and SIMD). Measured in tests/geometry/erp_test.cpp over
// 10^6 random points plus the adversarial set; see docs/geometry.md.
template <class S>
inline constexpr double max_xyz_to_erp_error_px = std::is_same_v<S, float> ? 2e-3 : 4e-12;

// Worst |u − u'|, |v − v'| of spherical_to_erp(erp_to_spherical(u, v)) at the
// native size, in pixels.
template <class S>
inline constexpr double max_erp_roundtrip_error_px = std::is_same_v<S, float> ? 2e-3 : 4e-12;

// A camera's constants converted to T once. The functions below that take a
// camera build one per call; hot loops build one and pass it instead.
template <real_like T>
struct erp_projector {
  T pi, u_per_rad, rad_per_u, v_per_rad, rad_per_v, phi_max, width, inv_width, height;

  explicit erp_projector(const erp_camera& c)
      : pi(std::numbers::pi_v<scalar_t<T>>),
        u_per_rad(static_cast<scalar_t<T>>(static_cast<double>(c.width) / (2 * std::numbers::pi))),
        rad_per_u(static_cast<scalar_t<T>>(2 * std::numbers::pi / static_cast<double>(c.width))),
        v_per_rad(static_cast<scalar_t<T>>(static_cast<double>(c.height) / c.vertical_fov())),
        rad_per_v(static_cast<scalar_t<T>>(c.vertical_fov() / static_cast<double>(c.height))),
        phi_max(static_cast<scalar_t<T>>(c.phi_max)),
        width(static_cast<scalar_t<T>>(c.width)),
        inv_width(static_cast<scalar_t<T>>(1.0 / static_cast<double>(c.width))),
        height(static_cast<scalar_t<T>>(c.height)) {}
};

namespace detail {
// u modulo W into [0, W). floor(u / W) may be off by one where u / W rounds
// across an integer; the two selects repair that, so the result is in range.
template <real_like T>
T wrap_u(const erp_projector<T>& k, T u) {
  using std::floor;
  u = u - k.width * floor(u * k.inv_width);
  u = select(u < T(0), u + k.width, u);
  return select(u >= k.width, T(0), u);
}
}  // namespace detail

// Returns: the pixel (u, v) of direction (θ, φ); θ of any value is taken
// modulo 2π so that u ∈ [0, W); v is not clamped (outside [0, H) when φ is
// outside the camera's field of view). NaN/±Inf in → NaN out.
// Inverse: erp_to_spherical, within max_erp_roundtrip_error_px.
template <real_like T>
erp_pixel<T> spherical_to_erp(const erp_projector<T>& k, T azimuth, T elevation) {
  // Rounding can land on u = W just below θ = π; that is θ = -π: u = 0.
  return {detail::wrap_u(k, (azimuth + k.pi) * k.u_per_rad), (k.phi_max - elevation) * k.v_per_rad};
}

template <real_like T>
erp_pixel<T> spherical_to_erp(const erp_camera& camera, T azimuth, T elevation) {
  return spherical_to_erp(erp_projector<T>(camera), azimuth, elevation);
}

// Returns: the direction (θ, φ) of pixel coordinates (u, v); u is taken modulo
// W first, so θ ∈ [-π, π) and u = W gives θ = -π; v is not clamped (φ beyond
// the camera's range for v outside [0, H]). NaN/±Inf in → NaN out.
// Inverse: spherical_to_erp, within max_erp_roundtrip_error_px.
template <real_like T>
spherical<T> erp_to_spherical(const erp_projector<T>& k, T u, T v) {
  return {detail::wrap_u(k, u) * k.rad_per_u - k.pi, k.phi_max - v * k.rad_per_v, T(1)};
}

template <real_like T>
spherical<T> erp_to_spherical(const erp_camera& camera, T u, T v) {
  return erp_to_spherical(erp_projector<T>(camera), u, v);
}

// Returns: the unit ray (cos φ cos θ, cos φ sin θ, sin φ) through (u, v).
template <real_like T>
xyz<T> erp_to_ray(const erp_camera& camera, T u, T v) {
  const auto s = erp_to_spherical(camera, u, v);
  return spherical_to_xyz(s.azimuth, s.elevation, T(1));
}

// Returns: the pixel of point (x, y, z) and whether it is seen: finite, not
// the origin, and 0 ≤ v < H.
// Inverse: erp_to_ray gives the direction back (the range is lost).
template <real_like T>
auto xyz_to_erp(const erp_projector<T>& k, T x, T y, T z) {
  const auto s = xyz_to_spherical(x, y, z);
  const auto p = spherical_to_erp(k, s.azimuth, s.elevation);
  auto valid = s.range > T(0) && p.v >= T(0) && p.v < k.height;
  return erp_projection<T, decltype(valid)>{p.u, p.v, valid};
}

template <real_like T>
auto xyz_to_erp(const erp_camera& camera, T x, T y, T z) {
  return xyz_to_erp(erp_projector<T>(camera), x, y, z);
}

// The camera of normalised coordinates s = (u / W, v / H): the same camera one
// pixel wide and high, so s depends on the elevation range only.
constexpr erp_camera normalized(const erp_camera& camera) { return {1, 1, camera.phi_min, camera.phi_max}; }

// Returns: the normalised coordinates s of point (x, y, z) and its validity as
// xyz_to_erp; s_x ∈ [0, 1) always for finite input.
template <real_like T>
auto xyz_to_erp_normalized(const erp_camera& camera, T x, T y, T z) {
  return xyz_to_erp(normalized(camera), x, y, z);
}

}  // namespace sphereocc
