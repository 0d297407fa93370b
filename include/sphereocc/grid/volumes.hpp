// Per-voxel tensors of a grid that the network consumes: voxel centres in
// dense or query order and the descriptor volumes of CSRR and SER (docs/spec.md §2, §4).
//
// Frame and orders: grid/voxel_grid.hpp. Descriptors: geometry/descriptors.hpp.
// Layouts:
//   voxel_centres        [n][3] (x, y, z metres), n in dense or query order
//   descriptor_volume    [C][x][y][z], channel-first, C = descriptor_channels
// Values are computed in double and rounded once to T.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sphereocc/geometry/descriptors.hpp"
#include "sphereocc/grid/voxel_grid.hpp"

namespace sphereocc {

enum class voxel_order {
  dense,  // [x][y][z], z fastest
  query,  // (z, y, x), x fastest (the network's query order)
};

enum class descriptor_kind {
  csrr,       // [x, y, sin θ, cos θ, z, ρ]
  rtz,        // [ρ, z, sin θ, cos θ]
  cartesian,  // [x, y, z] (SER ablation)
};

constexpr std::size_t descriptor_channels(descriptor_kind kind) {
  return kind == descriptor_kind::csrr ? 6 : kind == descriptor_kind::rtz ? 4 : 3;
}

// Returns: docs/spec.md §2's scaling for a grid: half extent (max − min) / 2 in x and
// the grid's z range (50 m and [−5, 3] for the default grid).
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
descriptor_scaling descriptor_scaling_of(const voxel_grid<X, Y, Z>& grid) {
  const grid_range& r = grid.range();
  return {0.5 * (r.max[0] - r.min[0]), r.min[2], r.max[2]};
}

// Returns: the centres of all voxels, [n][3], n in the given order.
template <std::floating_point T, std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<T> voxel_centres(const voxel_grid<X, Y, Z>& grid, voxel_order order) {
  std::vector<T> out;
  out.reserve(3 * static_cast<std::size_t>(grid.size()));
  auto push = [&](const voxel_index& v) {
    for (const double c : grid.voxel_centre(v)) out.push_back(static_cast<T>(c));
  };
  if (order == voxel_order::dense) grid.for_each_voxel(push);
  else grid.for_each_voxel_query_order(push);
  return out;
}

// Returns: the descriptor of every voxel centre, [C][x][y][z].
// Throws std::invalid_argument when the scaling is invalid.
template <std::floating_point T, std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<T> descriptor_volume(const voxel_grid<X, Y, Z>& grid, descriptor_kind kind,
                                 const descriptor_scaling& scaling) {
  scaling.validate();
  const auto n = static_cast<std::size_t>(grid.size());
  const std::size_t channels = descriptor_channels(kind);
  std::vector<T> out(channels * n);
  std::size_t flat = 0;
  grid.for_each_voxel([&](const voxel_index& v) {
    const auto [x, y, z] = grid.voxel_centre(v);
    auto store = [&](const auto& d) {
      for (std::size_t c = 0; c < channels; ++c) out[c * n + flat] = static_cast<T>(d[c]);
    };
    if (kind == descriptor_kind::csrr) store(xyz_to_csrr(scaling, x, y, z));
    else if (kind == descriptor_kind::rtz) store(xyz_to_rtz(scaling, x, y, z));
    else store(xyz_to_cartesian_descriptor(scaling, x, y, z));
    ++flat;
  });
  return out;
}

// Returns: descriptor_volume with the grid's own scaling (descriptor_scaling_of).
template <std::floating_point T, std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<T> descriptor_volume(const voxel_grid<X, Y, Z>& grid, descriptor_kind kind) {
  return descriptor_volume<T>(grid, kind, descriptor_scaling_of(grid));
}

}  // namespace sphereocc
