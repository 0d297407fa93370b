// The per-level geometry SphereOcc uses, computed once from the config:
// voxel centres projected to ERP reference points, their visibility, and the
// CSRR and SER descriptors, all in query order.
//
// Frames and conventions: docs/spec.md §1–§3 (geometry/erp.hpp, grid/voxel_grid.hpp).
// Query order: (z, y, x) flattened, x fastest (upstream's volume queries);
// the runtime's volumes are channels-last in the same order, [Z][Y][X][C].
// Values are computed in double and rounded once to float, as the reference.
#pragma once

#include <cstdint>
#include <vector>

#include "sphereocc/geometry/descriptors.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/grid/volumes.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/model/config.hpp"

namespace sphereocc::model {

struct level_geometry {
  std::int64_t voxels = 0;
  std::vector<float> reference;       // [N][2] (s_x, s_y) normalised
  std::vector<std::int64_t> visible;  // query indices with 0 < s_x < 1 and 0 < s_y < 1
  std::vector<float> csrr;            // [N][6] [x, y, sin θ, cos θ, z, ρ], scaled (docs/spec.md §2)
  std::vector<float> ser;             // [N][4] RTZ or [N][3] xyz, scaled
};

inline voxel_grid<> grid_of(const config& c, std::size_t level) {
  const auto& r = c.point_cloud_range;
  return voxel_grid<>(c.grid_levels[level], grid_range{{r[0], r[1], r[2]}, {r[3], r[4], r[5]}});
}

// Returns: the geometry of grid level `level`.
// s_x is wrapped into [0, 1); with content_size and upstream_normalisation
// off, s is scaled by content / input size after visibility is decided (the
// reference's rule).
inline level_geometry make_level_geometry(const config& c, std::size_t level) {
  const auto grid = grid_of(c, level);
  const auto centres = voxel_centres<double>(grid, voxel_order::query);
  const erp_camera camera{1, 1, c.phi_min, c.phi_max};
  const descriptor_scaling scaling = descriptor_scaling_of(grid);
  level_geometry g;
  g.voxels = grid.size();
  for (std::int64_t q = 0; q < g.voxels; ++q) {
    const double x = centres[3 * q], y = centres[3 * q + 1], z = centres[3 * q + 2];
    const auto p = xyz_to_erp_normalized(camera, x, y, z);
    float sx = static_cast<float>(p.u), sy = static_cast<float>(p.v);
    if (sx >= 1.0f) sx = 0.0f;  // rounding to float can reach 1, which is 0 on the circle
    if (sx > 0 && sx < 1 && sy > 0 && sy < 1) g.visible.push_back(q);
    if (c.content_size && !c.upstream_normalisation) {
      sx = static_cast<float>(static_cast<double>(sx) * static_cast<double>((*c.content_size)[0]) /
                              static_cast<double>(c.image_width));
      sy = static_cast<float>(static_cast<double>(sy) * static_cast<double>((*c.content_size)[1]) /
                              static_cast<double>(c.image_height));
    }
    g.reference.push_back(sx);
    g.reference.push_back(sy);
    for (double v : xyz_to_csrr(scaling, x, y, z)) g.csrr.push_back(static_cast<float>(v));
    if (c.ser_descriptor == "rtz")
      for (double v : xyz_to_rtz(scaling, x, y, z)) g.ser.push_back(static_cast<float>(v));
    else
      for (double v : xyz_to_cartesian_descriptor(scaling, x, y, z)) g.ser.push_back(static_cast<float>(v));
  }
  return g;
}

}  // namespace sphereocc::model
