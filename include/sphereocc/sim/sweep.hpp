// A simulated LiDAR sweep: the rays of a lidar_pattern (sim/lidar.hpp) cast
// through a scene from its origin.
//
// Points: in the LiDAR frame, metres, hit = distance · d̂ for the ray's unit
// direction d̂, as float32 (x, y, z, intensity), KITTI's layout, in ray order
// (a · beams + b). Intensity ∈ [0, 1]: the class's reflectivity (the Rec. 709
// luma of its taxonomy colour / 255) times |n · d̂|, so grazing hits are dim.
// A ray counts as a miss, and gives no point, when it hits nothing or its
// hit is nearer than min_range or farther than max_range.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/detail/parallel.hpp"
#include "sphereocc/sim/lidar.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc::sim {

struct lidar_options {
  lidar_pattern pattern{};
  double min_range = 0.0;    // metres, ≥ 0
  double max_range = 120.0;  // metres, > min_range; +Inf allowed
};

struct lidar_sweep {
  std::vector<float> points;          // 4 floats per point: x, y, z, intensity
  std::vector<std::uint8_t> labels;   // unified class 1..9 per point
  std::vector<std::uint32_t> rays;    // the ray index of each point
  std::size_t total_rays = 0;
  std::size_t misses = 0;             // total_rays − points

  std::size_t size() const { return labels.size(); }
};

// Returns: the reflectivity of a unified class, in [0, 1] (see the header).
// Throws std::out_of_range for an id outside 1..9.
inline double class_reflectivity(int label) {
  const rgb8 c = unified_class_by_id(label).colour;
  return (0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b) / 255.0;
}

// Returns: the sweep of `options.pattern` through the raycaster's scene.
// Throws std::invalid_argument for an invalid pattern (lidar_pattern::validate)
// or ranges with !(0 ≤ min_range < max_range).
inline lidar_sweep simulate_lidar(const raycaster& rc, const lidar_options& options = {},
                                  thread_pool& pool = default_pool()) {
  if (!(options.min_range >= 0 && options.min_range < options.max_range))
    throw std::invalid_argument("simulate_lidar: need 0 <= min_range < max_range, got [" +
                                std::to_string(options.min_range) + ", " + std::to_string(options.max_range) + "]");
  const auto directions = options.pattern.directions();
  std::vector<ray_hit> hits(directions.size());
  rc.cast_all({0, 0, 0}, directions, hits, options.max_range, pool);
  lidar_sweep out;
  out.total_rays = directions.size();
  double reflectivity[256] = {};
  for (const auto& c : unified_classes) reflectivity[c.id] = class_reflectivity(c.id);
  for (std::size_t r = 0; r < hits.size(); ++r) {
    const ray_hit& h = hits[r];
    if (!h.hit() || h.distance < options.min_range) continue;
    const auto& d = directions[r];
    const double cosine = std::abs(h.normal.x * d.x + h.normal.y * d.y + h.normal.z * d.z);
    out.points.insert(out.points.end(), {static_cast<float>(h.distance * d.x), static_cast<float>(h.distance * d.y),
                                         static_cast<float>(h.distance * d.z),
                                         static_cast<float>(reflectivity[h.label] * cosine)});
    out.labels.push_back(h.label);
    out.rays.push_back(static_cast<std::uint32_t>(r));
  }
  out.misses = out.total_rays - out.labels.size();
  return out;
}

}  // namespace sphereocc::sim
