// The ray casting of RayIoU (SparseOcc's loaders/ray_metrics.py and its
// lib/dvr/dvr.cu render_forward kernel, test phase): LiDAR-like rays from an
// origin through a label volume, each returning the label of the first
// occupied voxel and the distance at which the ray leaves it.
//
// Frames and units:
//   - Metric frame: the grid's frame (ego frame for Occ3D), metres, x, y, z as
//     the voxel_grid (docs/spec.md §3); volumes dense [x][y][z].
//   - Render frame (upstream's): voxel units g = (p − min) / s, per axis, with
//     min and the voxel size s rounded to float32 and g rounded to float32,
//     as upstream computes it (torch float32 offset and scaler applied to
//     float64 points, then .float()). The grid's voxels must be cubes.
//   - Ray directions: generate_lidar_rays, float32 unit vectors: pitch angles
//     −(π/2 − atan(k + 1)) for k = 0..9, then extended by the difference of
//     the last two until one is ≥ 0.21 rad (39 angles, −45° to +12.5°), each
//     at azimuths 0°, 1°, …, 359° from +x towards +y; 14,040 rays, pitch-major.
//   - A ray's end point is origin + direction (1 m away), both in the render
//     frame; the traversal direction is their difference, normalised in
//     double precision.
//
// Traversal (Amanatides–Woo in the render frame, double precision): start in
// voxel trunc(g_origin); step the axis with the smallest boundary distance,
// ties going to the later axis (x vs y → y, y vs z → z, x vs z → z); stop when
// the ray leaves the grid after having been inside, or after 1,001 voxels
// (upstream's MAX_STEP). The first visited voxel inside the grid whose label
// is not free is the hit; its depth is the distance, along the ray, at which
// the ray leaves that voxel (upstream records the exit distance), times the
// voxel size, in float32: float(float(d) · float(s)).
// A ray that meets no occupied voxel returns the last voxel it visited inside
// the grid (a free one) at its exit distance. A ray that never enters the
// grid (only possible from an origin outside it) returns upstream's initial
// values: voxel (0, 0, 0)'s label and depth −1 voxel (float(−1 · s)).
// Origins farther than 1,001 voxels from the grid on some axis (including
// ±Inf in float32) never enter it within the step limit: all their rays are
// of that kind. NaN origins are an error.
#pragma once

#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"

namespace sphereocc {

// Upstream's MAX_STEP: the traversal visits at most max_ray_steps + 1 voxels.
inline constexpr int max_ray_steps = 1000;
// Upstream's number of ray directions (39 pitch angles × 360 azimuths).
inline constexpr std::size_t lidar_ray_count = std::size_t{39} * 360;

using ray_direction = std::array<float, 3>;

// Returns: SparseOcc's 14,040 LiDAR-like ray directions (header), pitch-major,
// azimuth 0°..359° within a pitch.
inline const std::vector<ray_direction>& lidar_rays() {
  static const std::vector<ray_direction> rays = [] {
    std::vector<double> pitch;
    pitch.reserve(lidar_ray_count / 360);
    for (int k = 0; k < 10; ++k) pitch.push_back(-(std::numbers::pi / 2 - std::atan(static_cast<double>(k + 1))));
    // The nuScenes LiDAR's field of view ends at 0.2108 rad; upstream extends
    // to the first angle at or above 0.21.
    while (pitch.back() < 0.21) pitch.push_back(pitch.back() + (pitch.back() - pitch[pitch.size() - 2]));
    std::vector<ray_direction> out;
    out.reserve(lidar_ray_count);
    for (const double p : pitch) {
      for (int degrees = 0; degrees < 360; ++degrees) {
        const double azimuth = degrees * (std::numbers::pi / 180.0);  // numpy's deg2rad
        out.push_back({static_cast<float>(std::cos(p) * std::cos(azimuth)),
                       static_cast<float>(std::cos(p) * std::sin(azimuth)), static_cast<float>(std::sin(p))});
      }
    }
    return out;
  }();
  return rays;
}

// The first occupied voxel along a ray (header).
struct ray_hit {
  std::uint8_t label = 0;
  float depth = 0;  // metres, float32 as upstream
  friend bool operator==(const ray_hit&, const ray_hit&) = default;
};

// A grid as the ray caster sees it: extents and the float32 render frame.
class ray_grid {
 public:
  // Throws std::invalid_argument when the voxels are not cubes (sizes equal
  // within 1e-9 relative) or an extent exceeds 2^20.
  explicit ray_grid(const voxel_grid<>& grid) {
    const auto& s = grid.voxel_size();
    for (int a = 0; a < 3; ++a) {
      if (std::abs(s[a] - s[0]) > 1e-9 * s[0])
        throw std::invalid_argument("ray_grid: RayIoU needs cubic voxels, this grid's are " + std::to_string(s[0]) +
                                    " x " + std::to_string(s[1]) + " x " + std::to_string(s[2]) + " m");
      if (grid.extent(a) > (std::int64_t{1} << 20))
        throw std::invalid_argument("ray_grid: extent " + std::to_string(grid.extent(a)) + " exceeds 2^20");
      extents_[static_cast<std::size_t>(a)] = static_cast<int>(grid.extent(a));
      min_[static_cast<std::size_t>(a)] = static_cast<double>(static_cast<float>(grid.range().min[a]));
    }
    voxel_ = static_cast<float>(s[0]);
  }

  const std::array<int, 3>& extents() const { return extents_; }
  std::size_t size() const {
    return static_cast<std::size_t>(extents_[0]) * static_cast<std::size_t>(extents_[1]) *
           static_cast<std::size_t>(extents_[2]);
  }
  // The voxel size in float32, upstream's scaler.
  float voxel() const { return voxel_; }

  // Returns: a metric point's render coordinate on axis a (header), ±Inf
  // beyond float32's range (only origins far outside the grid get there).
  float render(double metres, int a) const {
    const double g = (metres - min_[static_cast<std::size_t>(a)]) / static_cast<double>(voxel_);
    constexpr float inf = std::numeric_limits<float>::infinity();
    if (std::abs(g) > std::numeric_limits<float>::max()) return g > 0 ? inf : -inf;
    return static_cast<float>(g);
  }

 private:
  std::array<int, 3> extents_{};
  std::array<double, 3> min_{};
  float voxel_ = 0;
};

// An origin of rays in the render frame.
struct ray_origin {
  std::array<double, 3> metres{};  // as given
  std::array<float, 3> render{};   // in the render frame
  bool outside = false;            // too far from the grid to enter it (header)
};

// Returns: the origin (metres) with its render coordinates.
// Throws std::invalid_argument for a NaN coordinate.
inline ray_origin make_ray_origin(const ray_grid& grid, const std::array<double, 3>& metres) {
  ray_origin o{metres, {}, false};
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    if (std::isnan(metres[i])) throw std::invalid_argument("ray origin: coordinate " + std::to_string(a) + " is NaN");
    o.render[i] = grid.render(metres[i], a);
    constexpr double limit = max_ray_steps + 1;
    if (!(o.render[i] > -limit && o.render[i] < grid.extents()[i] + limit)) o.outside = true;
  }
  return o;
}

// Casts one ray through several volumes in one traversal; volume v's hit
// goes to hits[v]. Occupied means a label other than free_label.
// Precondition: every volume has grid.size() voxels, [x][y][z];
// hits.size() == volumes.size() ≤ 32.
inline void cast_ray(const ray_grid& grid, std::span<const std::uint8_t* const> volumes, std::uint8_t free_label,
                     const ray_origin& origin, const ray_direction& direction, std::span<ray_hit> hits) {
  const std::size_t n = volumes.size();
  const float voxel = grid.voxel();
  for (std::size_t v = 0; v < n; ++v) hits[v] = {volumes[v][0], -1.0f * voxel};
  if (origin.outside) return;

  const auto& e = grid.extents();
  double o[3], r[3], t_max[3], t_delta[3];
  int at[3], step[3];
  for (int a = 0; a < 3; ++a) {
    o[a] = origin.render[a];
    // The end point 1 m along the ray, formed in float64 and rounded as upstream.
    r[a] = static_cast<double>(grid.render(static_cast<double>(direction[a]) + origin.metres[a], a)) - o[a];
  }
  const double length = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  for (int a = 0; a < 3; ++a) {
    const double d = r[a] / length;
    at[a] = static_cast<int>(o[a]);  // truncation, as upstream's int()
    step[a] = d >= 0 ? 1 : -1;
    const double boundary = at[a] + (step[a] < 0 ? 0 : 1);
    t_max[a] = d != 0 ? (boundary - o[a]) / d : DBL_MAX;
    t_delta[a] = d != 0 ? step[a] / d : DBL_MAX;
  }

  std::size_t pending = n;
  std::uint32_t found = 0;  // bit v: volume v has its hit
  bool was_inside = false;
  std::size_t last = 0;
  double last_exit = 0;
  for (int visited = 0; visited <= max_ray_steps; ++visited) {
    const bool inside = at[0] >= 0 && at[0] < e[0] && at[1] >= 0 && at[1] < e[1] && at[2] >= 0 && at[2] < e[2];
    if (!inside && was_inside) break;
    const std::size_t index =
        inside ? (static_cast<std::size_t>(at[0]) * static_cast<std::size_t>(e[1]) + static_cast<std::size_t>(at[1])) *
                         static_cast<std::size_t>(e[2]) +
                     static_cast<std::size_t>(at[2])
               : 0;
    const int axis = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    const double exit = t_max[axis];
    at[axis] += step[axis];
    t_max[axis] += t_delta[axis];
    if (!inside) continue;
    was_inside = true;
    last = index;
    last_exit = exit;
    for (std::size_t v = 0; v < n; ++v) {
      const std::uint8_t label = volumes[v][index];
      if (label == free_label || (found >> v & 1u)) continue;
      hits[v] = {label, static_cast<float>(exit) * voxel};
      found |= 1u << v;
      --pending;
    }
    if (pending == 0) return;
  }
  if (!was_inside) return;
  for (std::size_t v = 0; v < n; ++v)
    if (!(found >> v & 1u)) hits[v] = {volumes[v][last], static_cast<float>(last_exit) * voxel};
}

}  // namespace sphereocc
