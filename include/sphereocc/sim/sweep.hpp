// A simulated LiDAR sweep: the rays of a lidar_pattern (sim/lidar.hpp) cast
// through a scene from the sensor's pose (by default the scene's origin).
//
// Pose: scene_from_sensor (geometry/point_set.hpp) maps the sensor frame into
// the scene's: the rays start at its translation along R d̂.
// Points: in the sensor (LiDAR) frame, metres, hit = distance · d̂ for the ray's unit
// direction d̂, as float32 (x, y, z, intensity), KITTI's layout, in ray order
// (a · beams + b). Intensity ∈ [0, 1]: the class's reflectivity (the Rec. 709
// luma of its taxonomy colour / 255) times |n · d̂|, so grazing hits are dim.
// A ray counts as a miss, and gives no point, when it hits nothing or its
// hit is nearer than min_range or farther than max_range.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/geometry/point_set.hpp"
#include "sphereocc/sim/lidar.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc::sim {

struct lidar_options {
  lidar_pattern pattern{};
  double min_range = 0.0;                                       // metres, ≥ 0
  double max_range = 120.0;                                     // metres, > min_range; +Inf allowed
  pose3<double> scene_from_sensor = pose3<double>::Identity();  // finite
};

struct lidar_sweep {
  std::vector<float> points;         // 4 floats per point: x, y, z, intensity
  std::vector<std::uint8_t> labels;  // unified class 1..9 per point
  std::vector<std::uint32_t> rays;   // the ray index of each point
  std::size_t total_rays = 0;
  std::size_t misses = 0;  // total_rays − points

  std::size_t size() const { return labels.size(); }
};

// Returns: the reflectivity of a unified class, in [0, 1] (see the header).
// Throws std::out_of_range for an id outside 1..9.
inline double class_reflectivity(int label) {
  const rgb8 c = unified_class_by_id(label).colour;
  return (0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b) / 255.0;
}

// Returns: the sweep of `options.pattern` through the raycaster's scene.
// Throws std::invalid_argument for an invalid pattern (lidar_pattern::validate),
// ranges with !(0 ≤ min_range < max_range) or a pose with a NaN or ±Inf entry.
inline lidar_sweep simulate_lidar(const raycaster& rc, const lidar_options& options = {},
                                  thread_pool& pool = default_pool()) {
  if (!(options.min_range >= 0 && options.min_range < options.max_range))
    throw std::invalid_argument("simulate_lidar: need 0 <= min_range < max_range, got [" +
                                std::to_string(options.min_range) + ", " + std::to_string(options.max_range) + "]");
  options.pattern.validate();
  if (!options.scene_from_sensor.matrix().allFinite())
    throw std::invalid_argument("simulate_lidar: the sensor pose is not finite");
  // Rays in the scene's frame; an unrotated pose keeps the directions' bits
  // (R d̂ would turn a −0 component into +0).
  const Eigen::Matrix3d rotation = options.scene_from_sensor.linear();
  const bool rotated = rotation != Eigen::Matrix3d::Identity();
  const auto to_scene = [&](const xyz<double>& d) {
    if (!rotated) return d;
    const Eigen::Vector3d r = rotation * Eigen::Vector3d(d.x, d.y, d.z);
    return xyz<double>{r.x(), r.y(), r.z()};
  };
  const Eigen::Vector3d t = options.scene_from_sensor.translation();
  const std::size_t n = options.pattern.rays(), beams = options.pattern.beams;
  double reflectivity[256] = {};
  for (const auto& c : unified_classes) reflectivity[c.id] = class_reflectivity(c.id);
  // Every ray's point (or label 0) in place, in parallel; then compacted in
  // ray order.
  std::vector<float> all(4 * n);
  std::vector<std::uint8_t> label(n, 0);
  constexpr std::size_t block = 256;
  raycaster::round_robin(pool, (n + block - 1) / block, [&](std::size_t b) {
    for (std::size_t r = b * block, end = std::min(n, r + block); r < end; ++r) {
      // directions()[r], computed here rather than stored.
      const auto d = spherical_to_xyz(options.pattern.azimuth(r / beams), options.pattern.elevation(r % beams), 1.0);
      const xyz<double> world = to_scene(d);
      const ray_hit h = rc.cast({t.x(), t.y(), t.z()}, world, options.max_range);
      if (!h.hit() || h.distance < options.min_range) continue;
      const double cosine = std::abs(h.normal.x * world.x + h.normal.y * world.y + h.normal.z * world.z);
      float* q = &all[4 * r];
      q[0] = static_cast<float>(h.distance * d.x);
      q[1] = static_cast<float>(h.distance * d.y);
      q[2] = static_cast<float>(h.distance * d.z);
      q[3] = static_cast<float>(reflectivity[h.label] * cosine);
      label[r] = h.label;
    }
  });
  lidar_sweep out;
  out.total_rays = n;
  const auto hits =
      static_cast<std::size_t>(std::count_if(label.begin(), label.end(), [](std::uint8_t l) { return l != 0; }));
  out.points.resize(4 * hits);
  out.labels.resize(hits);
  out.rays.resize(hits);
  for (std::size_t r = 0, p = 0; r < n; ++r) {
    if (!label[r]) continue;
    std::copy_n(&all[4 * r], 4, &out.points[4 * p]);
    out.labels[p] = label[r];
    out.rays[p++] = static_cast<std::uint32_t>(r);
  }
  out.misses = out.total_rays - out.labels.size();
  return out;
}

}  // namespace sphereocc::sim
