// Voxelisation of labelled point clouds into dense label volumes (docs/spec.md §3).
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
#include <array>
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

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/simd.hpp"
#include "sphereocc/geometry/point_set.hpp"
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
// The placement of points: world_to_voxel's arithmetic, floor((c − min) /
// size) range-checked on the integer-valued result, written once for double
// and xsimd batches of double. flat is the dense index of inside points (exact
// in double below 2^53) and 0 for the others.
template <class T>
struct placement {
  T flat, inside, finite;  // inside and finite: 1 or 0
};

template <class T>
placement<T> place(T x, T y, T z, const std::array<double, 3>& lo, const std::array<double, 3>& size,
                   const std::array<double, 3>& extent, double largest) {
  using std::abs;
  using std::floor;
  const T fx = floor((x - T(lo[0])) / T(size[0])), fy = floor((y - T(lo[1])) / T(size[1])),
          fz = floor((z - T(lo[2])) / T(size[2]));
  // NaN fails every comparison, so it is neither inside nor finite.
  const auto inside =
      fx >= T(0) && fx < T(extent[0]) && fy >= T(0) && fy < T(extent[1]) && fz >= T(0) && fz < T(extent[2]);
  const auto finite = abs(x) <= T(largest) && abs(y) <= T(largest) && abs(z) <= T(largest);
  const T one(1), zero(0);
  return {select(inside, (fx * T(extent[1]) + fy) * T(extent[2]) + fz, zero), select(inside, one, zero),
          select(finite, one, zero)};
}

// Writes the key (voxel << 8 | label) of inside points [begin, end) with
// Stride values per point (0: stride at run time), and `outside` or
// `outside − 1` (non-finite) for the others. Chunks are copied to contiguous
// doubles and placed a batch at a time.
template <std::size_t Stride, class P, class L, std::int64_t X, std::int64_t Y, std::int64_t Z>
void key_points(const voxel_grid<X, Y, Z>& grid, const P* points, std::size_t stride, const L* labels,
                std::uint64_t* keys, std::size_t begin, std::size_t end, std::uint64_t outside) {
  const std::size_t step = Stride ? Stride : stride;
  const std::array<double, 3> extent{static_cast<double>(grid.extent(0)), static_cast<double>(grid.extent(1)),
                                     static_cast<double>(grid.extent(2))};
  constexpr double largest = std::numeric_limits<P>::max();
  constexpr std::size_t chunk = 256;
  alignas(64) double x[chunk], y[chunk], z[chunk], flat[chunk], inside[chunk], finite[chunk];
  for (std::size_t first = begin; first < end; first += chunk) {
    const std::size_t m = std::min(chunk, end - first);
    for (std::size_t q = 0; q < m; ++q) {
      const P* c = points + (first + q) * step;
      x[q] = c[0];
      y[q] = c[1];
      z[q] = c[2];
    }
    std::size_t q = 0;
#if SPHEREOCC_HAS_SIMD
    using B = xsimd::batch<double>;
    for (; q + B::size <= m; q += B::size) {
      const auto r = place(B::load_aligned(x + q), B::load_aligned(y + q), B::load_aligned(z + q), grid.range().min,
                           grid.voxel_size(), extent, largest);
      r.flat.store_aligned(flat + q);
      r.inside.store_aligned(inside + q);
      r.finite.store_aligned(finite + q);
    }
#endif
    for (; q < m; ++q) {
      const auto r = place(x[q], y[q], z[q], grid.range().min, grid.voxel_size(), extent, largest);
      flat[q] = r.flat;
      inside[q] = r.inside;
      finite[q] = r.finite;
    }
    for (q = 0; q < m; ++q) {
      const std::uint64_t key =
          static_cast<std::uint64_t>(flat[q]) << 8 | static_cast<std::uint64_t>(labels[first + q]);
      const std::uint64_t keep = std::uint64_t{0} - static_cast<std::uint64_t>(inside[q]);
      keys[first + q] = (key & keep) | ((outside - 1 + static_cast<std::uint64_t>(finite[q])) & ~keep);
    }
  }
}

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
// outside [0, 255] (only possible for label types other than uint8).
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
  // Keys are voxel << 8 | label below the two sentinels, and flat indices
  // are computed exactly in double.
  if (grid.size() > (std::int64_t{1} << 52))
    throw std::invalid_argument("voxelize: grid of " + std::to_string(grid.size()) + " voxels is too large");
  const std::size_t n = labels.size();
  constexpr std::uint64_t dropped_outside = std::numeric_limits<std::uint64_t>::max();
  constexpr std::uint64_t dropped_non_finite = dropped_outside - 1;
  // Labels first, so that a bad one leaves nothing half done.
  if constexpr (!std::same_as<L, std::uint8_t>) {
    for (std::size_t p = 0; p < n; ++p)
      if (std::cmp_less(labels[p], 0) || std::cmp_greater(labels[p], 255))
        throw std::invalid_argument("voxelize: point " + std::to_string(p) + " has label " +
                                    std::to_string(static_cast<std::int64_t>(labels[p])) + " outside [0, 255]");
  }
  std::vector<std::uint64_t> keys(n);
  pool.parallel_for(n, [&](std::size_t begin, std::size_t end) {
    // The usual strides at compile time, so that the loads vectorise.
    const P* xyz = points.data();
    if (floats_per_point == 4)
      detail::key_points<4>(grid, xyz, 4, labels.data(), keys.data(), begin, end, dropped_outside);
    else if (floats_per_point == 5)
      detail::key_points<5>(grid, xyz, 5, labels.data(), keys.data(), begin, end, dropped_outside);
    else detail::key_points<0>(grid, xyz, floats_per_point, labels.data(), keys.data(), begin, end, dropped_outside);
  });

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

// The same for an Eigen 3 × N point set (geometry/point_set.hpp), one label
// per column. A set whose columns are packed (outer stride 3) is read in
// place; any other is copied once.
// Precondition (else std::invalid_argument): labels.size() = N.
template <std::floating_point P, std::integral L, std::int64_t X, std::int64_t Y, std::int64_t Z>
voxelization voxelize(const voxel_grid<X, Y, Z>& grid, points3_ref<P> points, std::span<const L> labels,
                      const voxelize_options& options = {}, thread_pool& pool = default_pool()) {
  if (points.outerStride() == 3)
    return voxelize(grid, std::span<const P>(points.data(), static_cast<std::size_t>(3 * points.cols())), 3, labels,
                    options, pool);
  const points3<P> packed = points;
  return voxelize(grid, std::span<const P>(packed.data(), static_cast<std::size_t>(packed.size())), 3, labels, options,
                  pool);
}

// The same for points given in another frame a: grid_from_a maps them into
// the grid's frame first (p = R p_a + t). A point the pose makes non-finite
// (a NaN or ±Inf in the pose) counts as non_finite.
template <std::floating_point P, std::integral L, std::int64_t X, std::int64_t Y, std::int64_t Z>
voxelization voxelize(const voxel_grid<X, Y, Z>& grid, const pose3<P>& grid_from_a, points3_ref<P> points,
                      std::span<const L> labels, const voxelize_options& options = {},
                      thread_pool& pool = default_pool()) {
  const points3<P> mapped = grid_from_a * points;
  return voxelize(grid, points3_ref<P>(mapped), labels, options, pool);
}

}  // namespace sphereocc
