// The temporal ray origins of RayIoU (SparseOcc's loaders/ego_pose_dataset.py,
// EgoPoseDataset.__getitem__): the LiDAR positions of the frames of the
// current frame's scene, seen from the current frame's ego frame.
//
// Frames: a frame's pose P = ego_to_global · lidar_to_ego (global from
// LiDAR, io/ego_poses.hpp). For the reference frame r and each frame f of the
// scene in time order (r included):
//   o_f = float32(translation of P_r⁻¹ · P_f)   (0 for f = r; upstream rounds
//                                                this LiDAR-frame position
//                                                to float32)
//   origin_f = lidar_to_ego_r · [o_f; 1]        (metres, reference ego frame,
//                                                the grid's frame)
// kept when it lies strictly inside the grid's x and y range shrunk by
// `margin` (upstream's |x| < 39 and |y| < 39 for the ±40 m Occ3D range: margin
// 1 m); z is not checked. When more than max_origins (8) remain, the ones at
// np.round(np.linspace(0, n − 1, max_origins)) are kept (round half to even).
// P_r⁻¹ is the rigid inverse [Rᵀ, −Rᵀt]; upstream's np.linalg.inv differs in
// the last bits only.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/io/ego_poses.hpp"

namespace sphereocc {

struct temporal_origin_options {
  std::size_t max_origins = 8;  // upstream's "select 8 origins"
  double margin = 1.0;          // metres inside the grid's x and y range
};

namespace detail {
using matrix4 = io::rigid_matrix;

inline matrix4 multiply(const matrix4& a, const matrix4& b) {
  matrix4 c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
      c[4 * i + j] = s;
    }
  return c;
}

inline matrix4 rigid_inverse(const matrix4& m) {
  matrix4 inv{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) inv[4 * i + j] = m[4 * j + i];
    inv[4 * i + 3] = -(m[i] * m[3] + m[4 + i] * m[7] + m[8 + i] * m[11]);
  }
  inv[15] = 1;
  return inv;
}
}  // namespace detail

// Returns: the origins of frame `ref` of a scene (header), in time order.
// Precondition: scene is in time order.
// Throws std::invalid_argument when ref is not an index of scene, max_origins
// is 0 or the margin is negative or not finite.
inline std::vector<std::array<double, 3>> temporal_origins(std::span<const io::ego_pose> scene, std::size_t ref,
                                                           const voxel_grid<>& grid,
                                                           const temporal_origin_options& options = {}) {
  if (ref >= scene.size())
    throw std::invalid_argument("temporal_origins: frame " + std::to_string(ref) + " of a scene of " +
                                std::to_string(scene.size()));
  if (options.max_origins == 0) throw std::invalid_argument("temporal_origins: max_origins is 0");
  if (!(options.margin >= 0 && std::isfinite(options.margin)))
    throw std::invalid_argument("temporal_origins: the margin is negative or not finite");
  using namespace detail;
  const matrix4& lidar = scene[ref].lidar_to_ego;
  const matrix4 ref_from_global = rigid_inverse(multiply(scene[ref].ego_to_global, lidar));
  const auto& range = grid.range();
  std::vector<std::array<double, 3>> kept;
  for (std::size_t f = 0; f < scene.size(); ++f) {
    std::array<double, 3> o{0, 0, 0};
    if (f != ref) {
      const matrix4 rel = multiply(ref_from_global, multiply(scene[f].ego_to_global, scene[f].lidar_to_ego));
      for (std::size_t a = 0; a < 3; ++a) o[a] = static_cast<float>(rel[4 * a + 3]);
    }
    std::array<double, 3> origin{};
    for (std::size_t a = 0; a < 3; ++a)
      origin[a] = lidar[4 * a] * o[0] + lidar[4 * a + 1] * o[1] + lidar[4 * a + 2] * o[2] + lidar[4 * a + 3];
    if (origin[0] > range.min[0] + options.margin && origin[0] < range.max[0] - options.margin &&
        origin[1] > range.min[1] + options.margin && origin[1] < range.max[1] - options.margin)
      kept.push_back(origin);
  }
  if (kept.size() <= options.max_origins) return kept;
  std::vector<std::array<double, 3>> thinned;
  const std::size_t n = kept.size(), m = options.max_origins;
  const double step = m > 1 ? static_cast<double>(n - 1) / static_cast<double>(m - 1) : 0;
  for (std::size_t i = 0; i < m; ++i) {
    // numpy's linspace: i · step, the last one exactly n − 1; np.round: half to even.
    const double x = i + 1 == m && m > 1 ? static_cast<double>(n - 1) : static_cast<double>(i) * step;
    thinned.push_back(kept[static_cast<std::size_t>(std::nearbyint(x))]);
  }
  return thinned;
}

// The frames of a pose file grouped by scene, in time order, to find any
// frame's origins by key.
class ego_pose_index {
 public:
  explicit ego_pose_index(std::vector<io::ego_pose> poses) {
    std::map<std::string, std::vector<io::ego_pose>> by_scene;
    for (auto& p : poses) by_scene[p.scene].push_back(std::move(p));
    for (auto& [name, frames] : by_scene) {
      std::sort(frames.begin(), frames.end(),
                [](const io::ego_pose& a, const io::ego_pose& b) { return a.timestamp < b.timestamp; });
      for (std::size_t f = 0; f < frames.size(); ++f) where_[frames[f].key] = {scenes_.size(), f};
      scenes_.push_back(std::move(frames));
    }
  }

  bool contains(const std::string& key) const { return where_.count(key) > 0; }

  // Returns: the origins of the frame `key` (temporal_origins over its scene).
  // Throws std::out_of_range when the key is not in the index.
  std::vector<std::array<double, 3>> origins(const std::string& key, const voxel_grid<>& grid,
                                             const temporal_origin_options& options = {}) const {
    const auto it = where_.find(key);
    if (it == where_.end()) throw std::out_of_range("no ego pose for frame '" + key + "'");
    return temporal_origins(scenes_[it->second.first], it->second.second, grid, options);
  }

 private:
  std::vector<std::vector<io::ego_pose>> scenes_;
  std::map<std::string, std::pair<std::size_t, std::size_t>> where_;
};

}  // namespace sphereocc
