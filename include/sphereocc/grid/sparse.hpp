// SurroundOcc's sparse occupancy ↔ dense label volumes (docs/spec.md §7).
//
// Sparse: N rows [i, j, k, label] of voxel indices (not metres) and a label,
// one row per occupied voxel, empty voxels absent; stored by SurroundOcc as
// an (N, 4) array (int64 or float). In those files label 0 means "ignore":
// upstream's loader (LoadOccupancy) turns it into 255, and so does
// sparse_to_dense unless told otherwise.
// Dense: grid.size() uint8 labels, [x][y][z] (grid/voxel_grid.hpp), 0 = empty.
#pragma once

#include <cmath>
#include <concepts>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"

namespace sphereocc {

struct sparse_options {
  bool zero_is_ignore = true;  // label 0 → 255, as upstream's loader does for ground truth
};

namespace detail {
// Returns: v as an integer in [0, limit), or -1 when it is not one (NaN, ±Inf,
// fractional, out of range).
template <class T>
std::int64_t integral_in_range(T v, std::int64_t limit) {
  if constexpr (std::floating_point<T>) {
    if (!(v >= 0 && v < static_cast<T>(limit)) || std::trunc(v) != v) return -1;
    return static_cast<std::int64_t>(v);
  } else {
    return std::cmp_less_equal(0, v) && std::cmp_less(v, limit) ? static_cast<std::int64_t>(v) : -1;
  }
}
}  // namespace detail

// Returns: the dense volume of sparse rows [i, j, k, label]; voxels without a
// row are 0, label 0 becomes 255 when options.zero_is_ignore. A voxel named by
// several rows with the same label is fine.
// Throws std::invalid_argument, naming the row, when rows.size() is not a
// multiple of 4, an index is not an integer inside the grid, a label is not an
// integer in [0, 255], or two rows give one voxel different labels; nothing is
// returned then. No rows give an all-empty volume.
template <class T, std::int64_t X, std::int64_t Y, std::int64_t Z>
  requires std::integral<T> || std::floating_point<T>
std::vector<std::uint8_t> sparse_to_dense(const voxel_grid<X, Y, Z>& grid, std::span<const T> rows,
                                          const sparse_options& options = {}) {
  if (rows.size() % 4 != 0)
    throw std::invalid_argument("sparse_to_dense: " + std::to_string(rows.size()) +
                                " values are not rows of [i, j, k, label]");
  std::vector<std::uint8_t> dense(static_cast<std::size_t>(grid.size()), 0);
  // Marks the voxels already written, to tell duplicates from conflicts.
  std::vector<bool> written(dense.size(), false);
  for (std::size_t r = 0; r < rows.size() / 4; ++r) {
    const T* row = rows.data() + 4 * r;
    const voxel_index v{detail::integral_in_range(row[0], grid.extent(0)),
                        detail::integral_in_range(row[1], grid.extent(1)),
                        detail::integral_in_range(row[2], grid.extent(2))};
    const std::int64_t label = detail::integral_in_range(row[3], 256);
    auto where = [&] { return "sparse_to_dense: row " + std::to_string(r) + ": "; };
    if (!grid.contains(v)) throw std::invalid_argument(where() + "voxel index is not an integer inside the grid");
    if (label < 0) throw std::invalid_argument(where() + "label is not an integer in [0, 255]");
    const auto value = static_cast<std::uint8_t>(label == 0 && options.zero_is_ignore ? 255 : label);
    const auto flat = static_cast<std::size_t>(grid.flat_index(v));
    if (written[flat] && dense[flat] != value)
      throw std::invalid_argument(where() + "voxel (" + std::to_string(v.i) + ", " + std::to_string(v.j) + ", " +
                                  std::to_string(v.k) + ") already has label " + std::to_string(dense[flat]));
    written[flat] = true;
    dense[flat] = value;
  }
  return dense;
}

// Returns: rows [i, j, k, label] of every non-empty (≠ 0) voxel in dense
// order; label 255 is written as 0, SurroundOcc's file convention, so
// sparse_to_dense(dense_to_sparse(d)) == d for every volume d.
// Throws std::invalid_argument when dense.size() ≠ grid.size().
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::int64_t> dense_to_sparse(const voxel_grid<X, Y, Z>& grid, std::span<const std::uint8_t> dense) {
  if (static_cast<std::int64_t>(dense.size()) != grid.size())
    throw std::invalid_argument("dense_to_sparse: " + std::to_string(dense.size()) + " labels for a grid of " +
                                std::to_string(grid.size()) + " voxels");
  std::vector<std::int64_t> rows;
  for (std::size_t flat = 0; flat < dense.size(); ++flat) {
    if (dense[flat] == 0) continue;
    const voxel_index v = grid.from_flat_index(static_cast<std::int64_t>(flat));
    rows.insert(rows.end(), {v.i, v.j, v.k, dense[flat] == 255 ? 0 : std::int64_t{dense[flat]}});
  }
  return rows;
}

}  // namespace sphereocc
