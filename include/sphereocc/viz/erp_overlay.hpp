// The ERP image with LiDAR points drawn on it, coloured by class.
//
// Frames: points in the LiDAR frame (x forward, y left, z up, metres),
// projected with geometry/erp.hpp's xyz_to_erp (double): a point lands on
// pixel (floor(u), floor(v)) — column floor(u), row floor(v), θ = 0 (ego
// heading) at the image's centre column. A dot is the (2·radius + 1)² square
// centred there; it wraps around the left and right edges as the 360° image
// does and is clipped at the top and bottom.
// Points are drawn far to near (a stable sort by range r = |p|), so nearer
// points cover farther ones.
// Colours: viz/palette.hpp's label_colour for labels 1..9 and 255;
// colours::unlabelled (white) for label 0 or when no labels are given.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "sphereocc/viz/palette.hpp"

namespace sphereocc::viz {

struct erp_overlay_options {
  std::int64_t radius = 1;  // dot size: (2·radius + 1)² pixels, 0 ≤ radius ≤ 64
  // When set, colours are scaled by 1 − 0.6 · min(r / shade_range, 1): full
  // brightness at the sensor, 40% from shade_range on.
  bool depth_shade = false;
  double shade_range = 60.0;  // metres, > 0 and finite when depth_shade
  // When set, points outside this reduced field of view (geometry/fov.hpp's
  // fov_keeps) are skipped as well.
  std::optional<reduced_fov> fov = std::nullopt;
  // Darkens the image under the points, each pixel × (1 − fade), 0 ≤ fade ≤ 1:
  // points of a class-albedo render (sim/render.hpp) share their surface's
  // colour and stand out only on a faded image (0.5 reads well).
  double fade = 0.0;
  // Turns the image under the points grey first (Rec. 709 luma, rounded), so
  // that only the points carry class colours.
  bool greyscale = false;
};

struct erp_overlay {
  canvas image;
  std::size_t drawn = 0;       // points drawn
  std::size_t outside = 0;     // finite points off the image (outside the vertical FoV, the origin) or the reduced FoV
  std::size_t non_finite = 0;  // points with a NaN or ±Inf coordinate
};

// Returns: a copy of the ERP image `erp` with the points drawn on it and the
// counts of what was drawn and skipped (drawn + outside + non_finite = n).
// points: n records of floats_per_point floats, x, y, z first (io's
// point_cloud layout: pass cloud.values, cloud.floats_per_point); labels:
// one per point, or empty for "all unlabelled".
// Throws std::invalid_argument when the camera is invalid or its size is not
// the image's, floats_per_point < 3, points.size() is not a multiple of it,
// labels is neither empty nor one per point, a label is not 0..9 or 255, or
// an option is out of its range.
inline erp_overlay overlay_points(const canvas& erp, const erp_camera& camera, std::span<const float> points,
                                  std::size_t floats_per_point, std::span<const std::uint8_t> labels,
                                  const erp_overlay_options& options = {}) {
  const std::string what = "viz::overlay_points: ";
  camera.validate();
  if (camera.width != erp.width() || camera.height != erp.height())
    throw std::invalid_argument(what + "the camera is " + std::to_string(camera.width) + " x " +
                                std::to_string(camera.height) + " but the image " + std::to_string(erp.width()) +
                                " x " + std::to_string(erp.height()));
  if (floats_per_point < 3)
    throw std::invalid_argument(what + "floats_per_point " + std::to_string(floats_per_point) +
                                " is below 3 (x, y, z)");
  if (points.size() % floats_per_point != 0)
    throw std::invalid_argument(what + std::to_string(points.size()) + " floats are not records of " +
                                std::to_string(floats_per_point));
  const std::size_t n = points.size() / floats_per_point;
  if (!labels.empty() && labels.size() != n)
    throw std::invalid_argument(what + std::to_string(labels.size()) + " labels for " + std::to_string(n) + " points");
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (!is_known_label(labels[p]))
      throw std::invalid_argument(what + "label " + std::to_string(labels[p]) + " of point " + std::to_string(p) +
                                  " is not 0..9 or 255");
  if (options.radius < 0 || options.radius > 64)
    throw std::invalid_argument(what + "radius " + std::to_string(options.radius) + " is not in [0, 64]");
  if (options.depth_shade && !(std::isfinite(options.shade_range) && options.shade_range > 0))
    throw std::invalid_argument(what + "shade_range must be positive and finite");
  if (!(options.fade >= 0 && options.fade <= 1))
    throw std::invalid_argument(what + "fade " + std::to_string(options.fade) + " is not in [0, 1]");

  erp_overlay out{erp};
  if (options.fade > 0 || options.greyscale) {
    for (std::int64_t y = 0; y < erp.height(); ++y) {
      for (std::int64_t x = 0; x < erp.width(); ++x) {
        rgb8 c = erp.at(x, y);
        if (options.greyscale) {
          const auto l = static_cast<std::uint8_t>(std::lround(0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b));
          c = {l, l, l};
        }
        out.image.set(x, y, scale_colour(c, 1 - options.fade));
      }
    }
  }
  const erp_projector<double> projector(camera);
  struct dot {
    double range;
    std::int64_t column, row;
    std::size_t point;
  };
  std::vector<dot> dots;
  for (std::size_t p = 0; p < n; ++p) {
    const double x = points[p * floats_per_point], y = points[p * floats_per_point + 1],
                 z = points[p * floats_per_point + 2];
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) {
      ++out.non_finite;
      continue;
    }
    const auto e = xyz_to_erp(projector, x, y, z);
    bool seen = e.valid;
    if (seen && options.fov) {
      const auto s = xyz_to_spherical(x, y, z);
      seen = fov_keeps(camera, *options.fov, s.azimuth, s.elevation);
    }
    if (!seen) {
      ++out.outside;
      continue;
    }
    dots.push_back(
        {std::sqrt(x * x + y * y + z * z), static_cast<std::int64_t>(e.u), static_cast<std::int64_t>(e.v), p});
  }
  std::stable_sort(dots.begin(), dots.end(), [](const dot& a, const dot& b) { return a.range > b.range; });

  const std::int64_t w = erp.width(), r = options.radius;
  for (const dot& d : dots) {
    const int label = labels.empty() ? 0 : labels[d.point];
    rgb8 c = label == empty_label ? colours::unlabelled : label_colour(label);
    if (options.depth_shade) c = scale_colour(c, 1 - 0.6 * std::min(d.range / options.shade_range, 1.0));
    for (std::int64_t dy = -r; dy <= r; ++dy)
      for (std::int64_t dx = -r; dx <= r; ++dx) out.image.set(((d.column + dx) % w + w) % w, d.row + dy, c);
  }
  out.drawn = dots.size();
  return out;
}

}  // namespace sphereocc::viz
