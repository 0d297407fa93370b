// The complete ground truth of a scene: every voxel of a grid that the
// scene's geometry occupies, with its class (what SurroundOcc's densified
// multi-sweep ground truth approximates from LiDAR), and the voxels an ERP
// camera sees.
//
// Frames: the scene's (sim/synthetic_scene.hpp) and the grid's
// (grid/voxel_grid.hpp, dense [x][y][z]) are the same LiDAR frame.
//
// Occupancy is exact: a voxel is occupied when its cube and a primitive (a
// solid) overlap with positive volume, or when it is in the ground's top
// layer, the layer k = ⌈(ground_z − z_min) / Δz⌉ − 1 whose cube holds the
// ground plane's underside (the solid ground below it is not ground truth,
// as in SurroundOcc's). The tests per shape: box and voxel by separating
// axes (the box turns about z only); cylinder (circular, vertical) by the
// nearest point of the voxel's square to its axis; ellipsoid by the minimum
// of its quadratic form over the voxel, which separates into the xy rectangle
// (nearest point on an edge, or the centre inside) and the z interval.
// Labels: s³ samples at the centres of the voxel's sub-cubes (s = 4 by
// default) each take the label of the first primitive (smallest index, as
// the ray caster's ties) containing it, else, in the ground layer below the
// plane, the ground's label at the sample; the voxel takes the most frequent
// sampled label, ties to the smaller id. Geometry thinner than the samples'
// spacing can occupy a voxel without a labelled sample: such a voxel takes
// the smallest label id of what overlaps it (the ground's at the voxel
// centre). Empty voxels are 0.
//
// Visibility: a voxel is seen by the camera when a pixel's ray (through the
// pixel centre, from the camera pose's translation, along the rotated ray)
// passes through it before, or at, the first occupied voxel it meets. Rays
// are walked voxel by voxel (Amanatides and Woo's traversal) inside the grid.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/point_set.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"

namespace sphereocc::sim {

struct scene_voxel_options {
  int samples_per_axis = 4;  // s, in [1, 16]
};

namespace detail {

// A primitive in the form the overlap tests use.
struct solid {
  shape kind;
  std::uint8_t label;
  double cx, cy, cz, hx, hy, hz, c, s;  // centre, half extents, cos and sin of the yaw
  std::array<double, 6> bounds;         // axis-aligned x0, x1, y0, y1, z0, z1
};

inline solid solid_of(const primitive& p) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  // The half extents of the turned footprint (a circle's for cylinders and,
  // conservatively, the ellipse's bounding rectangle for ellipsoids).
  const double ex = std::abs(c) * p.half.x + std::abs(s) * p.half.y;
  const double ey = std::abs(s) * p.half.x + std::abs(c) * p.half.y;
  return {p.kind,
          p.label,
          p.centre.x,
          p.centre.y,
          p.centre.z,
          p.half.x,
          p.half.y,
          p.half.z,
          c,
          s,
          {p.centre.x - ex, p.centre.x + ex, p.centre.y - ey, p.centre.y + ey, p.centre.z - p.half.z,
           p.centre.z + p.half.z}};
}

// Returns: whether point (x, y, z) is inside the solid (boundary included).
inline bool contains(const solid& p, double x, double y, double z) {
  const double dx = x - p.cx, dy = y - p.cy;
  const double lx = (p.c * dx + p.s * dy) / p.hx, ly = (-p.s * dx + p.c * dy) / p.hy, lz = (z - p.cz) / p.hz;
  switch (p.kind) {
    case shape::box: return std::abs(lx) <= 1 && std::abs(ly) <= 1 && std::abs(lz) <= 1;
    case shape::cylinder: return lx * lx + ly * ly <= 1 && std::abs(lz) <= 1;
    case shape::ellipsoid: return lx * lx + ly * ly + lz * lz <= 1;
  }
  return false;
}

// The squared distance from v to the interval [lo, hi].
inline double gap2(double v, double lo, double hi) {
  const double d = v < lo ? lo - v : v > hi ? v - hi : 0.0;
  return d * d;
}

// Returns: whether the solid and the box lo..hi overlap with positive volume.
inline bool overlaps(const solid& p, const std::array<double, 3>& lo, const std::array<double, 3>& hi) {
  if (!(p.cz - p.hz < hi[2] && p.cz + p.hz > lo[2])) return false;
  const double mx = (lo[0] + hi[0]) / 2, my = (lo[1] + hi[1]) / 2, rx = (hi[0] - lo[0]) / 2, ry = (hi[1] - lo[1]) / 2;
  switch (p.kind) {
    case shape::box: {
      // Separating axes of two rectangles: the voxel's x and y, the box's own two.
      const double dx = p.cx - mx, dy = p.cy - my, ac = std::abs(p.c), as = std::abs(p.s);
      if (std::abs(dx) >= rx + ac * p.hx + as * p.hy) return false;
      if (std::abs(dy) >= ry + as * p.hx + ac * p.hy) return false;
      if (std::abs(p.c * dx + p.s * dy) >= p.hx + ac * rx + as * ry) return false;
      return std::abs(-p.s * dx + p.c * dy) < p.hy + as * rx + ac * ry;
    }
    case shape::cylinder: return gap2(p.cx, lo[0], hi[0]) + gap2(p.cy, lo[1], hi[1]) < p.hx * p.hx;
    case shape::ellipsoid: {
      // q(x, y) = (u / hx)² + (w / hy)², (u, w) the point in the ellipse's axes;
      // its minimum over the rectangle is 0 inside, else on an edge.
      const auto q = [&](double x, double y) {
        const double dx = x - p.cx, dy = y - p.cy;
        const double u = (p.c * dx + p.s * dy) / p.hx, w = (-p.s * dx + p.c * dy) / p.hy;
        return u * u + w * w;
      };
      double best = 0;
      if (!(p.cx >= lo[0] && p.cx <= hi[0] && p.cy >= lo[1] && p.cy <= hi[1])) {
        // q along an edge from a to b is a quadratic in t ∈ [0, 1]; its minimum
        // is at the vertex, clamped.
        const auto edge = [&](double ax, double ay, double bx, double by) {
          const double q0 = q(ax, ay), q1 = q(bx, by), qm = q((ax + bx) / 2, (ay + by) / 2);
          const double a = 2 * (q0 + q1 - 2 * qm), b = q1 - q0 - a;  // q(t) = a t² + b t + q0
          const double t = a > 0 ? std::clamp(-b / (2 * a), 0.0, 1.0) : (q1 < q0 ? 1.0 : 0.0);
          return q0 + t * (b + a * t);
        };
        best = std::min({edge(lo[0], lo[1], hi[0], lo[1]), edge(hi[0], lo[1], hi[0], hi[1]),
                         edge(hi[0], hi[1], lo[0], hi[1]), edge(lo[0], hi[1], lo[0], lo[1])});
      }
      return best + gap2(p.cz, lo[2], hi[2]) / (p.hz * p.hz) < 1;
    }
  }
  return false;
}

}  // namespace detail

// Returns: the dense [x][y][z] labels of the voxels the scene occupies, as
// the header defines them, computed on the pool's threads (the result does
// not depend on the thread count).
// Throws std::invalid_argument for an invalid scene (synthetic_scene::validate)
// or samples_per_axis outside [1, 16].
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::uint8_t> voxelize_scene(const synthetic_scene& scene, const voxel_grid<X, Y, Z>& grid,
                                         const scene_voxel_options& options = {}, thread_pool& pool = default_pool()) {
  scene.validate();
  const int s = options.samples_per_axis;
  if (s < 1 || s > 16)
    throw std::invalid_argument("voxelize_scene: samples_per_axis " + std::to_string(s) + " is outside [1, 16]");
  const auto& lo = grid.range().min;
  const auto& size = grid.voxel_size();
  const std::int64_t nx = grid.extent(0), ny = grid.extent(1), nz = grid.extent(2);
  std::vector<detail::solid> solids;
  solids.reserve(scene.primitives.size());
  for (const auto& p : scene.primitives) solids.push_back(detail::solid_of(p));
  // The primitives whose bounds reach each column (i, j), in index order.
  std::vector<std::vector<std::uint32_t>> columns(static_cast<std::size_t>(nx * ny));
  const auto cell = [](double v, double origin, double step, std::int64_t n) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((v - origin) / step)), 0, n - 1);
  };
  for (std::size_t p = 0; p < solids.size(); ++p) {
    const auto& b = solids[p].bounds;
    if (b[1] <= lo[0] || b[0] >= grid.range().max[0] || b[3] <= lo[1] || b[2] >= grid.range().max[1] || b[5] <= lo[2] ||
        b[4] >= grid.range().max[2])
      continue;
    for (std::int64_t i = cell(b[0], lo[0], size[0], nx); i <= cell(b[1], lo[0], size[0], nx); ++i)
      for (std::int64_t j = cell(b[2], lo[1], size[1], ny); j <= cell(b[3], lo[1], size[1], ny); ++j)
        columns[static_cast<std::size_t>(i * ny + j)].push_back(static_cast<std::uint32_t>(p));
  }
  const double ground = scene.ground_z;
  const double layer = std::ceil((ground - lo[2]) / size[2]) - 1;
  const std::int64_t ground_k = layer >= 0 && layer < static_cast<double>(nz) ? static_cast<std::int64_t>(layer) : -1;

  std::vector<std::uint8_t> labels(static_cast<std::size_t>(grid.size()), 0);
  pool.parallel_for(static_cast<std::size_t>(nx * ny), [&](std::size_t begin, std::size_t end) {
    std::vector<std::uint32_t> hit;
    for (std::size_t column = begin; column < end; ++column) {
      const auto i = static_cast<std::int64_t>(column) / ny, j = static_cast<std::int64_t>(column) % ny;
      const auto& candidates = columns[column];
      if (candidates.empty() && ground_k < 0) continue;
      for (std::int64_t k = 0; k < nz; ++k) {
        const auto centre = grid.voxel_centre({i, j, k});
        const std::array<double, 3> a{lo[0] + i * size[0], lo[1] + j * size[1], lo[2] + k * size[2]};
        const std::array<double, 3> b{a[0] + size[0], a[1] + size[1], a[2] + size[2]};
        hit.clear();
        for (const std::uint32_t p : candidates)
          if (detail::overlaps(solids[p], a, b)) hit.push_back(p);
        const bool in_ground = k == ground_k;
        if (hit.empty() && !in_ground) continue;
        std::array<int, 256> votes{};
        for (int si = 0; si < s; ++si)
          for (int sj = 0; sj < s; ++sj)
            for (int sk = 0; sk < s; ++sk) {
              const double x = a[0] + (si + 0.5) * size[0] / s, y = a[1] + (sj + 0.5) * size[1] / s,
                           z = a[2] + (sk + 0.5) * size[2] / s;
              int label = 0;
              for (const std::uint32_t p : hit)
                if (detail::contains(solids[p], x, y, z)) {
                  label = solids[p].label;
                  break;
                }
              if (!label && in_ground && z < ground) label = scene.ground_label_at(x, y);
              ++votes[static_cast<std::size_t>(label)];
            }
        int best = 0, most = 0;  // strictly more votes: ties go to the smaller id
        for (int l = 1; l < 256; ++l)
          if (votes[static_cast<std::size_t>(l)] > most) best = l, most = votes[static_cast<std::size_t>(l)];
        if (best == 0) {
          best = in_ground ? scene.ground_label_at(centre[0], centre[1]) : 256;
          for (const std::uint32_t p : hit) best = std::min<int>(best, solids[p].label);
        }
        labels[static_cast<std::size_t>(grid.flat_index({i, j, k}))] = static_cast<std::uint8_t>(best);
      }
    }
  });
  return labels;
}

// Returns: the dense [x][y][z] mask (1 seen, 0 not) of the voxels the camera
// sees through `labels` (0 = empty), as the header defines it; rays through
// masked-out pixels are not needed, so the whole image is cast.
// Throws std::invalid_argument when labels does not have grid.size()
// elements, the camera is invalid (erp_camera::validate) or the pose has a
// NaN or ±Inf entry.
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::uint8_t> camera_visibility(const voxel_grid<X, Y, Z>& grid, std::span<const std::uint8_t> labels,
                                            const erp_camera& camera,
                                            const pose3<double>& scene_from_camera = pose3<double>::Identity(),
                                            thread_pool& pool = default_pool()) {
  if (labels.size() != static_cast<std::size_t>(grid.size()))
    throw std::invalid_argument("camera_visibility: " + std::to_string(labels.size()) + " labels for a grid of " +
                                std::to_string(grid.size()) + " voxels");
  camera.validate();
  if (!scene_from_camera.matrix().allFinite())
    throw std::invalid_argument("camera_visibility: the camera pose is not finite");
  const Eigen::Matrix3d rotation = scene_from_camera.linear();
  const Eigen::Vector3d origin = scene_from_camera.translation();
  const std::array<std::int64_t, 3> n{grid.extent(0), grid.extent(1), grid.extent(2)};
  const auto& lo = grid.range().min;
  const auto& hi = grid.range().max;
  const auto& size = grid.voxel_size();
  std::vector<std::uint8_t> seen(labels.size(), 0);
  const auto w = static_cast<std::size_t>(camera.width), h = static_cast<std::size_t>(camera.height);
  pool.parallel_for(h, [&](std::size_t row_begin, std::size_t row_end) {
    for (std::size_t row = row_begin; row < row_end; ++row)
      for (std::size_t col = 0; col < w; ++col) {
        const auto r = erp_to_ray(camera, static_cast<double>(col) + 0.5, static_cast<double>(row) + 0.5);
        const Eigen::Vector3d d = rotation * Eigen::Vector3d(r.x, r.y, r.z);
        // The ray's span inside the grid's box (slabs), then the traversal.
        double t0 = 0, t1 = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) {
          if (d[a] == 0) {
            if (origin[a] < lo[a] || origin[a] >= hi[a]) t1 = -1;
            continue;
          }
          const double ta = (lo[a] - origin[a]) / d[a], tb = (hi[a] - origin[a]) / d[a];
          t0 = std::max(t0, std::min(ta, tb));
          t1 = std::min(t1, std::max(ta, tb));
        }
        if (!(t0 < t1)) continue;
        std::array<std::int64_t, 3> v{}, step{};
        std::array<double, 3> next{}, delta{};
        for (int a = 0; a < 3; ++a) {
          // The entry point lies on the box: clamping puts it in its voxel.
          const double p = (origin[a] + t0 * d[a] - lo[a]) / size[a];
          v[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(p)), 0, n[a] - 1);
          step[a] = d[a] > 0 ? 1 : -1;
          delta[a] = d[a] != 0 ? size[a] / std::abs(d[a]) : std::numeric_limits<double>::infinity();
          const double boundary = lo[a] + static_cast<double>(v[a] + (d[a] > 0 ? 1 : 0)) * size[a];
          next[a] = d[a] != 0 ? (boundary - origin[a]) / d[a] : std::numeric_limits<double>::infinity();
        }
        for (;;) {
          const auto flat = static_cast<std::size_t>(grid.flat_index({v[0], v[1], v[2]}));
          std::atomic_ref<std::uint8_t>(seen[flat]).store(1, std::memory_order_relaxed);
          if (labels[flat] != 0) break;
          const int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
          v[a] += step[a];
          if (v[a] < 0 || v[a] >= n[a]) break;
          next[a] += delta[a];
        }
      }
  });
  return seen;
}

}  // namespace sphereocc::sim
