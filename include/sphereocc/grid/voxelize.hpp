// Voxelisation of labelled point clouds into dense label volumes (SPEC §3).
//
// Frame and orders: grid/voxel_grid.hpp; the volume is dense [x][y][z].
// A voxel takes the most frequent label of its points; ties go to the smaller
// label id; points labelled `ignore` (255) fall in their voxel but do not
// vote, so a voxel whose points are all ignored is `ignore`; a voxel without
// points is `empty` (0). A point is placed by world_to_voxel: its index is
// range-checked as an integer, so rounding onto the max edge drops the point
// instead of writing past the end. Every point is counted once:
// in_grid + outside + non_finite = number of points.
// The result depends on neither the order of the points nor the thread count:
// each voxel's vote is taken over the sorted multiset of its (voxel, label)
// keys.
#pragma once

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sphereocc/detail/parallel.hpp"
#include "sphereocc/grid/voxel_grid.hpp"

namespace sphereocc {

struct voxelization {
  std::vector<std::uint8_t> labels;  // dense [x][y][z], grid.size() voxels
  std::int64_t in_grid = 0;          // points inside the grid, ignored ones included
  std::int64_t outside = 0;          // finite points outside the grid
  std::int64_t non_finite = 0;       // points with a NaN or ±Inf coordinate
};

struct voxelize_options {
  std::uint8_t empty = 0;     // the label of voxels without points
  std::uint8_t ignore = 255;  // points with this label do not vote
};

namespace detail {
// Sorts keys < 2^bits ascending: least-significant-digit radix sort, 11-bit
// digits, stable; scratch is resized to keys.size().
inline void radix_sort(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& scratch, int bits) {
  constexpr int digit_bits = 11;
  constexpr std::size_t buckets = std::size_t{1} << digit_bits;
  scratch.resize(keys.size());
  std::vector<std::size_t> offsets(buckets);
  for (int shift = 0; shift < bits; shift += digit_bits) {
    std::fill(offsets.begin(), offsets.end(), 0);
    for (const std::uint64_t key : keys) ++offsets[(key >> shift) & (buckets - 1)];
    std::size_t sum = 0;
    for (auto& o : offsets) sum += std::exchange(o, sum);
    for (const std::uint64_t key : keys) scratch[offsets[(key >> shift) & (buckets - 1)]++] = key;
    keys.swap(scratch);
  }
}

// Writes into labels the vote of each run of equal voxels in the sorted keys
// (voxel << 8 | label).
inline void vote_sorted_keys(std::span<const std::uint64_t> keys, const voxelize_options& options,
                             std::span<std::uint8_t> labels) {
  std::size_t a = 0;
  while (a < keys.size()) {
    const std::uint64_t voxel = keys[a] >> 8;
    std::uint8_t best = options.ignore;
    std::size_t best_count = 0;
    std::size_t b = a;
    while (b < keys.size() && (keys[b] >> 8) == voxel) {
      const auto label = static_cast<std::uint8_t>(keys[b] & 0xff);
      std::size_t e = b;
      while (e < keys.size() && keys[e] == keys[b]) ++e;
      // Labels ascend within a voxel, so a strictly larger count is needed to
      // displace a smaller label: ties go to the smaller id.
      if (label != options.ignore && e - b > best_count) {
        best = label;
        best_count = e - b;
      }
      b = e;
    }
    labels[static_cast<std::size_t>(voxel)] = best;
    a = b;
  }
}
}  // namespace detail

// Returns: the dense label volume of the labelled points and the counts of the
// header. points holds floats_per_point values per point, x, y, z first (any
// further values, e.g. intensity, are not read); labels one label per point.
// Precondition (else std::invalid_argument): floats_per_point ≥ 3,
// points.size() = floats_per_point · labels.size().
// Throws std::invalid_argument, naming the first such point, when a label is
// outside [0, 255]; nothing is returned then.
template <std::floating_point P, std::integral L, std::int64_t X, std::int64_t Y, std::int64_t Z>
voxelization voxelize(const voxel_grid<X, Y, Z>& grid, std::span<const P> points, std::size_t floats_per_point,
                      std::span<const L> labels, const voxelize_options& options = {},
                      thread_pool& pool = default_pool()) {
  if (floats_per_point < 3)
    throw std::invalid_argument("voxelize: floats_per_point " + std::to_string(floats_per_point) + " is below 3");
  if (points.size() / floats_per_point != labels.size() || points.size() % floats_per_point != 0)
    throw std::invalid_argument("voxelize: " + std::to_string(points.size()) + " point values for " +
                                std::to_string(labels.size()) + " labels at " + std::to_string(floats_per_point) +
                                " values per point");
  // Keys are voxel << 8 | label below the two sentinels.
  if (grid.size() > (std::int64_t{1} << 55))
    throw std::invalid_argument("voxelize: grid of " + std::to_string(grid.size()) + " voxels is too large");
  const std::size_t n = labels.size();
  constexpr std::uint64_t dropped_outside = std::numeric_limits<std::uint64_t>::max();
  constexpr std::uint64_t dropped_non_finite = dropped_outside - 1;
  std::vector<std::uint64_t> keys(n);
  std::atomic<std::size_t> first_bad_label{n};
  pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const L label = labels[p];
      if (std::cmp_less(label, 0) || std::cmp_greater(label, 255)) {
        std::size_t seen = first_bad_label.load();
        while (p < seen && !first_bad_label.compare_exchange_weak(seen, p)) {
        }
        return;
      }
      const P* c = points.data() + p * floats_per_point;
      if (!(std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2]))) {
        keys[p] = dropped_non_finite;
        continue;
      }
      const auto v = grid.world_to_voxel(c[0], c[1], c[2]);
      keys[p] = v ? static_cast<std::uint64_t>(grid.flat_index(*v)) << 8 | static_cast<std::uint64_t>(label)
                  : dropped_outside;
    }
  });
  if (const std::size_t bad = first_bad_label.load(); bad < n)
    throw std::invalid_argument("voxelize: point " + std::to_string(bad) + " has label " +
                                std::to_string(static_cast<std::int64_t>(labels[bad])) + " outside [0, 255]");

  voxelization result;
  std::size_t kept = 0;
  for (const std::uint64_t key : keys) {
    if (key == dropped_outside) ++result.outside;
    else if (key == dropped_non_finite) ++result.non_finite;
    else keys[kept++] = key;
  }
  keys.resize(kept);
  result.in_grid = static_cast<std::int64_t>(kept);

  std::vector<std::uint64_t> scratch;
  const int bits = std::bit_width(static_cast<std::uint64_t>(grid.size() - 1)) + 8;
  detail::radix_sort(keys, scratch, bits);
  result.labels.assign(static_cast<std::size_t>(grid.size()), options.empty);
  detail::vote_sorted_keys(keys, options, result.labels);
  return result;
}

}  // namespace sphereocc
