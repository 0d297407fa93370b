// Rendering the ERP image of a scene by ray casting (docs/spec.md §1).
//
// Frame and pixels: geometry/erp.hpp. The camera sits at its pose
// scene_from_camera (geometry/point_set.hpp; by default the scene's origin,
// the LiDAR's, sim/scene.hpp); pixel (i, j) (row i, column j) is the colour
// of the ray R · erp_to_ray(camera, j + 0.5, i + 0.5) from the pose's
// translation. The sky gradient follows the camera's own elevation.
// Colour: a hit takes its class's colour from the taxonomy (the paper's
// figure colours) as albedo, shaded by Lambert's law under a fixed sun:
//   c = albedo · (ambient + (1 − ambient) · max(0, n · ŝ)),
// rounded to the nearest 8-bit value. A miss is sky: a vertical gradient
// from sky_horizon at φ ≤ 0 to sky_zenith at φ = π/2, linear in sin φ.
// Classes: a second image holds each pixel's class id, 0 for sky.
// Reduced FoV: pixels outside geometry/fov.hpp's mask are zero in both images
// (docs/spec.md §5) and are not cast.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/geometry/point_set.hpp"
#include "sphereocc/io/image.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc::sim {

struct render_options {
  std::optional<reduced_fov> fov;                                 // none: the whole image
  xyz<double> sun{-0.4, 0.3, 0.87};                               // towards the sun; normalised before use; not zero
  double ambient = 0.35;                                          // in [0, 1]
  double max_distance = std::numeric_limits<double>::infinity();  // metres; farther surfaces are sky
  rgb8 sky_horizon{198, 216, 232};
  rgb8 sky_zenith{86, 140, 204};
  pose3<double> scene_from_camera = pose3<double>::Identity();  // finite
};

struct rendering {
  io::image image;                    // RGB, camera.height rows of camera.width pixels
  std::vector<std::uint8_t> classes;  // height × width, row-major; 0 = sky or masked
};

namespace detail {
inline std::uint8_t to_byte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0))); }
}  // namespace detail

// Returns: the colour and class images of the scene seen by `camera`.
// Throws std::invalid_argument when the camera is invalid (erp_camera::validate),
// the sun direction is zero or not finite, ambient is outside [0, 1], the pose
// has a NaN or ±Inf entry, or the reduced FoV is (fov_keeps).
inline rendering render_erp(const raycaster& rc, const erp_camera& camera, const render_options& options = {},
                            thread_pool& pool = default_pool()) {
  camera.validate();
  const double sun_norm =
      std::sqrt(options.sun.x * options.sun.x + options.sun.y * options.sun.y + options.sun.z * options.sun.z);
  if (!(sun_norm > 0 && std::isfinite(sun_norm)))
    throw std::invalid_argument("render_erp: the sun direction is zero or not finite");
  if (!(options.ambient >= 0 && options.ambient <= 1))
    throw std::invalid_argument("render_erp: ambient " + std::to_string(options.ambient) + " is outside [0, 1]");
  if (!options.scene_from_camera.matrix().allFinite())
    throw std::invalid_argument("render_erp: the camera pose is not finite");
  // Rays in the scene's frame; an unrotated pose keeps the directions' bits
  // (R d̂ would turn a −0 component into +0).
  const Eigen::Matrix3d rotation = options.scene_from_camera.linear();
  const bool rotated = rotation != Eigen::Matrix3d::Identity();
  const auto to_scene = [&](const xyz<double>& d) {
    if (!rotated) return d;
    const Eigen::Vector3d r = rotation * Eigen::Vector3d(d.x, d.y, d.z);
    return xyz<double>{r.x(), r.y(), r.z()};
  };
  const Eigen::Vector3d t = options.scene_from_camera.translation();
  const xyz<double> sun{options.sun.x / sun_norm, options.sun.y / sun_norm, options.sun.z / sun_norm};
  const auto w = static_cast<std::size_t>(camera.width), h = static_cast<std::size_t>(camera.height);
  std::vector<std::uint8_t> mask;
  if (options.fov) mask = fov_mask(camera, *options.fov);

  rendering out;
  out.image = {w, h, 3, std::vector<std::uint8_t>(w * h * 3, 0)};
  out.classes.assign(w * h, 0);
  const erp_projector<double> projector(camera);
  raycaster::round_robin(pool, h, [&](std::size_t i) {
    const double sin_phi = std::sin(erp_to_spherical(projector, 0.5, static_cast<double>(i) + 0.5).elevation);
    const double a = std::clamp(sin_phi, 0.0, 1.0);
    const auto sky = [&](std::uint8_t lo, std::uint8_t hi) { return detail::to_byte(lo + a * (hi - lo)); };
    const std::uint8_t sky_rgb[3] = {sky(options.sky_horizon.r, options.sky_zenith.r),
                                     sky(options.sky_horizon.g, options.sky_zenith.g),
                                     sky(options.sky_horizon.b, options.sky_zenith.b)};
    for (std::size_t j = 0; j < w; ++j) {
      const std::size_t p = i * w + j;
      if (!mask.empty() && !mask[p]) continue;
      const auto ray = to_scene(erp_to_ray(camera, static_cast<double>(j) + 0.5, static_cast<double>(i) + 0.5));
      const ray_hit hit = rc.cast({t.x(), t.y(), t.z()}, ray, options.max_distance);
      std::uint8_t* rgb = &out.image.pixels[3 * p];
      if (!hit.hit()) {
        rgb[0] = sky_rgb[0], rgb[1] = sky_rgb[1], rgb[2] = sky_rgb[2];
        continue;
      }
      const double lit = std::max(0.0, hit.normal.x * sun.x + hit.normal.y * sun.y + hit.normal.z * sun.z);
      const double k = options.ambient + (1 - options.ambient) * lit;
      const rgb8 albedo = unified_class_by_id(hit.label).colour;
      rgb[0] = detail::to_byte(albedo.r * k), rgb[1] = detail::to_byte(albedo.g * k),
      rgb[2] = detail::to_byte(albedo.b * k);
      out.classes[p] = hit.label;
    }
  });
  return out;
}

}  // namespace sphereocc::sim
