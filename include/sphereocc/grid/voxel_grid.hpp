// Voxel grids over the LiDAR frame (docs/spec.md §3).
//
// Frame: the world/LiDAR frame of geometry/spherical.hpp: right-handed,
// x forward, y left, z up, metres.
// A grid of extents (X, Y, Z) covers [min, max) on each axis, max = min +
// extent · voxel size. Voxel (i, j, k) spans [min + i·Δ, min + (i + 1)·Δ) per
// axis and has its centre at min + (i + 0.5)·Δ.
// Orders of the voxels:
//   dense (the tensors, [x][y][z], z fastest): flat = (i·Y + j)·Z + k
//   query (the network's queries, docs/spec.md §4, (z, y, x), x fastest):
//                                               q = (k·Y + j)·X + i
// Extents are fixed at compile time (voxel_grid<200, 200, 16>: constexpr
// index maths, static checks) or chosen at run time (dynamic_extent on any
// axis; voxel_grid<> is dynamic on all three). One implementation serves
// both: an axis's extent is a template constant or a stored value.
// Range and voxel size are run-time values (double) either way.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

namespace sphereocc {

// The extent of an axis chosen at run time.
inline constexpr std::int64_t dynamic_extent = -1;

// The network's multi-scale levels (docs/spec.md §3): level l has the extents of the
// output grid divided by 2^(l + 1): 100×100×8, 50×50×4, 25×25×2 by default.
inline constexpr int network_levels = 3;

struct voxel_index {
  std::int64_t i, j, k;
  friend constexpr bool operator==(const voxel_index&, const voxel_index&) = default;
};

// The box a grid covers, metres: [min[a], max[a]) on axis a.
struct grid_range {
  std::array<double, 3> min;
  std::array<double, 3> max;
  friend constexpr bool operator==(const grid_range&, const grid_range&) = default;
};

// SurroundOcc's point-cloud range, the default of docs/spec.md §3 (our choice; the
// paper gives only size and resolution).
inline constexpr grid_range surroundocc_range{{-50.0, -50.0, -5.0}, {50.0, 50.0, 3.0}};
// Occ3D-nuScenes' range (200 × 200 × 16 voxels of 0.4 m).
inline constexpr grid_range occ3d_range{{-40.0, -40.0, -1.0}, {40.0, 40.0, 5.4}};

namespace detail {
// Finite without <cmath> so that it is usable in constant expressions.
constexpr bool finite_value(double v) { return v == v && v - v == 0; }

// The extent of one axis: nothing stored when static. The axis is part of the
// type so that three empty holders take no space.
template <int Axis, std::int64_t E>
struct extent_holder {
  static constexpr std::int64_t value() { return E; }
  constexpr void set(std::int64_t) {}
};

template <int Axis>
struct extent_holder<Axis, dynamic_extent> {
  std::int64_t v = 0;
  constexpr std::int64_t value() const { return v; }
  constexpr void set(std::int64_t e) { v = e; }
};

// Returns: a · b, or -1 when it overflows std::int64_t (a, b > 0).
constexpr std::int64_t checked_product(std::int64_t a, std::int64_t b) {
  return a > std::numeric_limits<std::int64_t>::max() / b ? -1 : a * b;
}

// Returns: floor((c − min) / size), the (not range-checked) index of
// coordinate c on an axis, as an integer-valued double; NaN for NaN or ±Inf.
inline double voxel_coordinate(double c, double min, double size) { return std::floor((c - min) / size); }

constexpr std::int64_t checked_volume(std::int64_t x, std::int64_t y, std::int64_t z) {
  const std::int64_t xy = checked_product(x, y);
  return xy < 0 ? -1 : checked_product(xy, z);
}
}  // namespace detail

template <std::int64_t X = dynamic_extent, std::int64_t Y = X, std::int64_t Z = X>
class voxel_grid {
  static_assert((X == dynamic_extent || X > 0) && (Y == dynamic_extent || Y > 0) && (Z == dynamic_extent || Z > 0),
                "voxel_grid: a static extent must be positive");
  static constexpr bool all_static = X != dynamic_extent && Y != dynamic_extent && Z != dynamic_extent;
  static_assert(!all_static || detail::checked_volume(X, Y, Z) > 0, "voxel_grid: X·Y·Z overflows std::int64_t");

 public:
  // The template extents, dynamic_extent where chosen at run time.
  static constexpr std::array<std::int64_t, 3> static_extents{X, Y, Z};
  static constexpr bool is_static = all_static;

  // A static grid over docs/spec.md §3's default range (surroundocc_range).
  constexpr voxel_grid()
    requires is_static
      : voxel_grid(surroundocc_range) {}

  // A static grid over range.
  // Throws std::invalid_argument unless every min < max and both are finite.
  constexpr explicit voxel_grid(const grid_range& range)
    requires is_static
      : voxel_grid({X, Y, Z}, range) {}

  // A grid of the given extents over range; a static axis must be given its
  // template extent.
  // Throws std::invalid_argument when an extent is not positive, differs from
  // a static one, X·Y·Z overflows, or the range is not finite with min < max.
  constexpr voxel_grid(const std::array<std::int64_t, 3>& extents, const grid_range& range) : range_(range) {
    for (int a = 0; a < 3; ++a) {
      if (extents[a] <= 0)
        throw std::invalid_argument("voxel_grid: extent " + std::to_string(extents[a]) + " on axis " +
                                    std::to_string(a) + " is not positive");
      if (static_extents[a] != dynamic_extent && extents[a] != static_extents[a])
        throw std::invalid_argument("voxel_grid: extent " + std::to_string(extents[a]) + " on axis " +
                                    std::to_string(a) + " differs from the static extent " +
                                    std::to_string(static_extents[a]));
      if (!(detail::finite_value(range.min[a]) && detail::finite_value(range.max[a]) && range.min[a] < range.max[a]))
        throw std::invalid_argument("voxel_grid: range on axis " + std::to_string(a) + " is not finite with min < max");
      voxel_size_[a] = (range.max[a] - range.min[a]) / static_cast<double>(extents[a]);
    }
    if (detail::checked_volume(extents[0], extents[1], extents[2]) < 0)
      throw std::invalid_argument("voxel_grid: X·Y·Z overflows std::int64_t");
    x_.set(extents[0]);
    y_.set(extents[1]);
    z_.set(extents[2]);
  }

  // A grid of the given extents from min with the given voxel size per axis:
  // max = min + extent · voxel_size.
  // Throws std::invalid_argument as the range constructor, or when a voxel size
  // is not positive and finite.
  static constexpr voxel_grid from_voxel_size(const std::array<std::int64_t, 3>& extents,
                                              const std::array<double, 3>& min,
                                              const std::array<double, 3>& voxel_size) {
    grid_range range{min, min};
    for (int a = 0; a < 3; ++a) {
      if (!(detail::finite_value(voxel_size[a]) && voxel_size[a] > 0))
        throw std::invalid_argument("voxel_grid: voxel size on axis " + std::to_string(a) +
                                    " is not positive and finite");
      range.max[a] = min[a] + static_cast<double>(extents[a]) * voxel_size[a];
    }
    return voxel_grid(extents, range);
  }

  // The same grid with other (or no) static extents; implicit towards the
  // all-dynamic voxel_grid<>, which cannot fail.
  // Throws std::invalid_argument when a static extent of the target differs.
  template <std::int64_t X2, std::int64_t Y2, std::int64_t Z2>
  constexpr explicit(X != dynamic_extent || Y != dynamic_extent || Z != dynamic_extent)
      voxel_grid(const voxel_grid<X2, Y2, Z2>& other)
      : voxel_grid(other.extents(), other.range()) {}

  // Precondition: axis ∈ {0, 1, 2} (any other value reads the z extent).
  constexpr std::int64_t extent(int axis) const { return axis == 0 ? x_.value() : axis == 1 ? y_.value() : z_.value(); }
  constexpr std::array<std::int64_t, 3> extents() const { return {x_.value(), y_.value(), z_.value()}; }
  // Returns: X·Y·Z, the number of voxels (checked not to overflow).
  constexpr std::int64_t size() const { return x_.value() * y_.value() * z_.value(); }
  constexpr const grid_range& range() const { return range_; }
  // Returns: the edge lengths (max − min) / extent, metres.
  constexpr const std::array<double, 3>& voxel_size() const { return voxel_size_; }

  constexpr bool contains(const voxel_index& v) const {
    return v.i >= 0 && v.i < x_.value() && v.j >= 0 && v.j < y_.value() && v.k >= 0 && v.k < z_.value();
  }

  // Returns: the dense (x, y, z; z fastest) flat index of v.
  // Precondition: contains(v).
  constexpr std::int64_t flat_index(const voxel_index& v) const { return (v.i * y_.value() + v.j) * z_.value() + v.k; }
  // Returns: the voxel of a dense flat index. Inverse of flat_index.
  // Precondition: 0 ≤ flat < size().
  constexpr voxel_index from_flat_index(std::int64_t flat) const {
    const std::int64_t column = flat / z_.value();
    return {column / y_.value(), column % y_.value(), flat % z_.value()};
  }

  // Returns: the query-order ((z, y, x), x fastest) index of v.
  // Precondition: contains(v).
  constexpr std::int64_t query_index(const voxel_index& v) const { return (v.k * y_.value() + v.j) * x_.value() + v.i; }
  // Returns: the voxel of a query-order index. Inverse of query_index.
  // Precondition: 0 ≤ q < size().
  constexpr voxel_index from_query_index(std::int64_t q) const {
    const std::int64_t row = q / x_.value();
    return {q % x_.value(), row % y_.value(), row / y_.value()};
  }

  // Returns: the centre of voxel v, metres: min + (index + 0.5) · Δ. Indices
  // outside the grid give the centres of the voxels they would name.
  constexpr std::array<double, 3> voxel_centre(const voxel_index& v) const {
    return {centre_on(0, v.i), centre_on(1, v.j), centre_on(2, v.k)};
  }

  // Returns: the voxel containing (x, y, z), or nullopt when the point is not
  // in the grid. The index floor((c − min) / Δ) is computed in double and
  // range-checked as an integer, so a coordinate that rounds onto the max
  // edge (index = extent) is outside, never an index past the end. NaN, ±Inf
  // and values too large for an index give nullopt (nothing is cast to an
  // integer before the check).
  std::optional<voxel_index> world_to_voxel(double x, double y, double z) const {
    const std::int64_t i = index_on(0, x), j = index_on(1, y), k = index_on(2, z);
    if (i < 0 || j < 0 || k < 0) return std::nullopt;
    return voxel_index{i, j, k};
  }

  // Returns: the index along axis a of coordinate c, or -1 outside [0, extent)
  // or for NaN/±Inf.
  // Precondition: axis ∈ {0, 1, 2}.
  std::int64_t index_on(int axis, double c) const {
    const double f = detail::voxel_coordinate(c, range_.min[axis], voxel_size_[axis]);
    // NaN fails both comparisons; f is an integer-valued double, so comparing
    // it with the extent in double is exact for any extent below 2^53.
    if (!(f >= 0 && f < static_cast<double>(extent(axis)))) return -1;
    return static_cast<std::int64_t>(f);
  }

  // Returns: the grid of network level l ∈ [0, network_levels): the same
  // range with the extents divided by 2^(l + 1).
  // Throws std::invalid_argument when l is out of range or an extent is not
  // divisible.
  voxel_grid<> network_level(int l) const {
    if (l < 0 || l >= network_levels)
      throw std::invalid_argument("voxel_grid: network level " + std::to_string(l) + " is not in [0, " +
                                  std::to_string(network_levels) + ")");
    return coarsened(std::int64_t{2} << l);
  }

  // Returns: network_level(L) with static extents when this grid's are static.
  template <int L>
  constexpr auto network_level() const {
    static_assert(L >= 0 && L < network_levels, "voxel_grid: network level out of range");
    constexpr std::int64_t f = std::int64_t{2} << L;
    static_assert((X == dynamic_extent || X % f == 0) && (Y == dynamic_extent || Y % f == 0) &&
                      (Z == dynamic_extent || Z % f == 0),
                  "voxel_grid: a static extent is not divisible by the level's factor");
    using level_grid =
        voxel_grid<X == dynamic_extent ? X : X / f, Y == dynamic_extent ? Y : Y / f, Z == dynamic_extent ? Z : Z / f>;
    return level_grid(coarsened(f));
  }

  // Returns: the grid over the same range with every extent divided by factor.
  // Throws std::invalid_argument when factor < 1 or does not divide an extent.
  constexpr voxel_grid<> coarsened(std::int64_t factor) const {
    std::array<std::int64_t, 3> e = extents();
    for (int a = 0; a < 3; ++a) {
      if (factor < 1 || e[a] % factor != 0)
        throw std::invalid_argument("voxel_grid: factor " + std::to_string(factor) + " does not divide extent " +
                                    std::to_string(e[a]));
      e[a] /= factor;
    }
    return voxel_grid<>(e, range_);
  }

  // Calls fn(voxel_index) for every voxel in dense order (flat 0, 1, ...).
  template <class F>
  constexpr void for_each_voxel(F&& fn) const {
    for (std::int64_t i = 0; i < x_.value(); ++i)
      for (std::int64_t j = 0; j < y_.value(); ++j)
        for (std::int64_t k = 0; k < z_.value(); ++k) fn(voxel_index{i, j, k});
  }

  // Calls fn(voxel_index) for every voxel in query order (q = 0, 1, ...).
  template <class F>
  constexpr void for_each_voxel_query_order(F&& fn) const {
    for (std::int64_t k = 0; k < z_.value(); ++k)
      for (std::int64_t j = 0; j < y_.value(); ++j)
        for (std::int64_t i = 0; i < x_.value(); ++i) fn(voxel_index{i, j, k});
  }

  template <std::int64_t X2, std::int64_t Y2, std::int64_t Z2>
  constexpr bool same_as(const voxel_grid<X2, Y2, Z2>& other) const {
    return extents() == other.extents() && range_ == other.range();
  }

 private:
  constexpr double centre_on(int axis, std::int64_t index) const {
    return range_.min[axis] + (static_cast<double>(index) + 0.5) * voxel_size_[axis];
  }

  [[no_unique_address]] detail::extent_holder<0, X> x_;
  [[no_unique_address]] detail::extent_holder<1, Y> y_;
  [[no_unique_address]] detail::extent_holder<2, Z> z_;
  grid_range range_;
  std::array<double, 3> voxel_size_{};
};

// The output grid of SurroundOcc and SphereOcc (docs/spec.md §3): 200 × 200 × 16
// voxels of 0.5 m over surroundocc_range.
using occupancy_grid = voxel_grid<200, 200, 16>;

// Returns: Occ3D-nuScenes' grid, 200 × 200 × 16 voxels of 0.4 m.
constexpr occupancy_grid occ3d_grid() { return occupancy_grid(occ3d_range); }

}  // namespace sphereocc
