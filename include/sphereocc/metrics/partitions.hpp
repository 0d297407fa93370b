// The spatial partitions the paper reports occupancy metrics over (docs/spec.md §5,
// paper "Angular and Vertical Region Analysis" and "Robustness under Reduced
// Spherical FoVs").
//
// Frame: grid/voxel_grid.hpp; a voxel belongs to a partition by its centre.
// Azimuth: eight 45° intervals [0°, 45°), …, [315°, 360°) of the voxel
//   column's azimuth. The origin is the paper's (its class-composition figure:
//   "0° aligned with the ego-vehicle heading", the image centre): θ = 0 on +x,
//   counter-clockwise towards +y (left), as geometry/spherical.hpp, taken
//   modulo 360°. azimuth_origin::image_left measures from the ERP image's left
//   edge instead (θ + 180°, the u/W · 360° of the ERP camera), for tables
//   made that way. A centre on a boundary belongs to the interval that starts
//   there; a column on the z axis has θ = 0.
// Vertical: groups of voxel layers by index k; the paper's are 12–15 (top),
//   8–11, 4–7 and 0–3 (bottom) of 16 layers.
// Reduced FoV: the voxels whose centre direction, seen from the origin, lies
//   in a reduced field of view of the ERP camera (geometry/fov.hpp). The
//   paper's robustness table evaluates the whole grid of predictions made
//   from masked images; these regions are an extra view of the same numbers.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/grid/voxel_grid.hpp"

namespace sphereocc {

inline constexpr int azimuth_sectors = 8;

enum class azimuth_origin {
  heading,     // 0° = +x (ego heading, image centre), counter-clockwise
  image_left,  // 0° = the ERP image's left edge (θ = −180°)
};

constexpr auto enum_names(azimuth_origin) {
  using namespace std::string_view_literals;
  return std::array{std::pair{azimuth_origin::heading, "heading"sv},
                    std::pair{azimuth_origin::image_left, "image_left"sv}};
}

// Layers first..last (inclusive) of voxel index k.
struct layer_group {
  std::int64_t first, last;
  friend bool operator==(const layer_group&, const layer_group&) = default;
};

struct partition_options {
  azimuth_origin origin = azimuth_origin::heading;
  // nullopt: paper_layer_groups of the grid.
  std::optional<std::vector<layer_group>> layer_groups;
  // Regions of voxels inside these reduced FoVs (none by default).
  std::vector<reduced_fov> fovs;
  erp_camera camera = erp_camera::spheriverse();
};

// Directions within this relative distance of a sector boundary are on it
// (our choice): voxel centres computed in floating point sit on the
// diagonals only up to rounding (−40 + 99.5 · 0.4 is not −(−40 + 100.5 · 0.4)),
// and a centre ideally on a boundary must go to the interval starting there.
// Real centres off a boundary are farther from it by orders of magnitude.
inline constexpr double azimuth_boundary_tolerance = 1e-12;

// Returns: the sector [0, 8) of direction (x, y) from the origin, as in the
// header (heading origin); (0, 0) is sector 0. Directions within
// azimuth_boundary_tolerance · (|x| + |y|) of a boundary line are on it; the
// others are placed by sign and magnitude comparisons, which are exact.
// Throws std::invalid_argument when x or y is NaN or ±Inf.
inline int azimuth_sector(double x, double y) {
  if (!std::isfinite(x) || !std::isfinite(y))
    throw std::invalid_argument("azimuth_sector: the direction is not finite");
  if (x == 0 && y == 0) return 0;
  const double tolerance = azimuth_boundary_tolerance * (std::abs(x) + std::abs(y));
  auto on = [&](double a, double b) { return std::abs(a - b) <= tolerance; };
  if (on(y, 0)) return x < 0 ? 4 : 0;
  if (on(x, 0)) return y > 0 ? 2 : 6;
  if (on(x, y)) return x > 0 ? 1 : 5;
  if (on(x, -y)) return y > 0 ? 3 : 7;
  if (y > 0) {  // θ ∈ (0°, 180°)
    if (x > 0) return y < x ? 0 : 1;
    return y > -x ? 2 : 3;
  }
  if (x < 0) return y > x ? 4 : 5;  // θ ∈ (180°, 270°)
  return y < -x ? 6 : 7;            // θ ∈ (270°, 360°)
}

// Returns: the name of sector s, e.g. "45-90" (any s, no check).
inline std::string azimuth_sector_name(int s) { return std::to_string(45 * s) + "-" + std::to_string(45 * (s + 1)); }

// Returns: the paper's four groups, top first, for a grid of Z layers: four
// equal groups when 4 divides Z (12–15, 8–11, 4–7, 0–3 for Z = 16), else none.
inline std::vector<layer_group> paper_layer_groups(std::int64_t z) {
  if (z % 4 != 0) return {};
  const std::int64_t n = z / 4;
  return {{3 * n, 4 * n - 1}, {2 * n, 3 * n - 1}, {n, 2 * n - 1}, {0, n - 1}};
}

inline std::string layer_group_name(const layer_group& g) {
  return std::to_string(g.first) + "-" + std::to_string(g.last);
}

// Returns: the name of a reduced FoV, e.g. "h180-v136.7".
inline std::string fov_name(const reduced_fov& f) {
  auto text = [](double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
    return s;
  };
  // Appended piecewise: GCC 12 warns (-Wrestrict, a false positive) on
  // "literal" + std::string.
  std::string name("h");
  name.append(text(f.horizontal_deg)).append("-v").append(text(f.vertical_deg));
  return name;
}

// Returns: the sector of every column (i, j) of the grid, [x][y].
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::uint8_t> azimuth_sector_of_columns(const voxel_grid<X, Y, Z>& grid, azimuth_origin origin) {
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<std::size_t>(grid.extent(0) * grid.extent(1)));
  for (std::int64_t i = 0; i < grid.extent(0); ++i) {
    for (std::int64_t j = 0; j < grid.extent(1); ++j) {
      const auto c = grid.voxel_centre({i, j, 0});
      // The centre column of an odd grid over a symmetric range is on the z
      // axis up to rounding.
      const bool axis = std::abs(c[0]) <= 1e-9 * grid.voxel_size()[0] && std::abs(c[1]) <= 1e-9 * grid.voxel_size()[1];
      const int s = axis ? 0 : azimuth_sector(c[0], c[1]);
      out.push_back(static_cast<std::uint8_t>(origin == azimuth_origin::heading ? s : (s + 4) % azimuth_sectors));
    }
  }
  return out;
}

// Returns: the group index of every layer k, or groups.size() for a layer in
// none.
// Throws std::invalid_argument when a group is empty, leaves [0, Z) or
// overlaps another.
inline std::vector<std::uint8_t> layer_group_of_layers(const std::vector<layer_group>& groups, std::int64_t z) {
  if (groups.size() > 254) throw std::invalid_argument("layer groups: more than 254 groups");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(z), static_cast<std::uint8_t>(groups.size()));
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const auto [first, last] = groups[g];
    if (first < 0 || first > last || last >= z)
      throw std::invalid_argument("layer group " + layer_group_name(groups[g]) + " is not within [0, " +
                                  std::to_string(z - 1) + "]");
    for (std::int64_t k = first; k <= last; ++k) {
      if (out[static_cast<std::size_t>(k)] != groups.size())
        throw std::invalid_argument("layer group " + layer_group_name(groups[g]) + " overlaps another");
      out[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(g);
    }
  }
  return out;
}

// Returns: 1 for every voxel (dense order) whose centre direction is in the
// reduced FoV, else 0.
// Throws std::invalid_argument for an invalid camera or FoV.
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::uint8_t> fov_region(const voxel_grid<X, Y, Z>& grid, const erp_camera& camera,
                                     const reduced_fov& fov) {
  camera.validate();
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<std::size_t>(grid.size()));
  grid.for_each_voxel([&](const voxel_index& v) {
    const auto c = grid.voxel_centre(v);
    const auto s = xyz_to_spherical(c[0], c[1], c[2]);
    out.push_back(fov_keeps(camera, fov, s.azimuth, s.elevation) ? 1 : 0);
  });
  return out;
}

}  // namespace sphereocc
