// CSRR's region gate and gated channel residual (paper §CSRR, docs/spec.md §4):
//   R = AvgPool_r(S)                     non-overlapping regions of r voxels
//   A = softmax over all N regions of R
//   G = N · Up_nearest(A)                 back at voxel resolution
//   F̄ = F + G ⊙ b                        b broadcast over the voxels
//
// Volumes are X × Y × Z voxels indexed [x][y][z], z fastest (docs/spec.md §3).
// Region (i, j, k) covers x ∈ [i·r_x, (i+1)·r_x), likewise y and z; regions
// are indexed [i][j][k] the same way. A region size must divide the volume
// (our choice: an error, no ceil mode). Sums are taken in double.
//
// Non-finite scores follow PyTorch's softmax: a NaN or +Inf pooled score, or
// every score −Inf, makes every region weight NaN; a −Inf region gets weight
// 0 otherwise.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/sampling/detail/checks.hpp"
#include "sphereocc/sampling/feature_map.hpp"

namespace sphereocc {

struct volume_extent {
  std::int64_t x = 1;
  std::int64_t y = 1;
  std::int64_t z = 1;
};

namespace detail {

// Returns: the region grid (X / r_x, Y / r_y, Z / r_z).
// Throws std::invalid_argument for negative volume extents, region extents
// that are not positive or do not divide the volume, or a voxel count that
// overflows int64.
inline volume_extent region_grid(const volume_extent& volume, const volume_extent& region, const char* fn) {
  checked_product({volume.x, volume.y, volume.z}, fn, "volume");
  require_positive(region.x, fn, "region x");
  require_positive(region.y, fn, "region y");
  require_positive(region.z, fn, "region z");
  if (volume.x % region.x || volume.y % region.y || volume.z % region.z)
    throw std::invalid_argument(std::string(fn) + ": region " + std::to_string(region.x) + " x " +
                                std::to_string(region.y) + " x " + std::to_string(region.z) +
                                " does not divide the volume " + std::to_string(volume.x) + " x " +
                                std::to_string(volume.y) + " x " + std::to_string(volume.z));
  return {volume.x / region.x, volume.y / region.y, volume.z / region.z};
}

}  // namespace detail

// Writes R: the mean of the scores over each region, regions [i][j][k].
// NaN or ±Inf scores propagate into their region's mean (Inf − Inf is NaN).
// An empty volume writes nothing.
// Throws std::invalid_argument as detail::region_grid does, or when a span
// size does not match; the output is then untouched.
template <std::floating_point T>
void region_average_pool(std::span<const T> scores, const volume_extent& volume, const volume_extent& region,
                         std::span<T> pooled) {
  constexpr const char* fn = "region_average_pool";
  const auto grid = detail::region_grid(volume, region, fn);
  detail::require_size(scores, volume.x * volume.y * volume.z, fn, "scores");
  detail::require_size(pooled, grid.x * grid.y * grid.z, fn, "pooled");
  const double count = static_cast<double>(region.x * region.y * region.z);
  for (std::int64_t i = 0; i < grid.x; ++i)
    for (std::int64_t j = 0; j < grid.y; ++j)
      for (std::int64_t k = 0; k < grid.z; ++k) {
        double sum = 0;
        for (std::int64_t x = i * region.x; x < (i + 1) * region.x; ++x)
          for (std::int64_t y = j * region.y; y < (j + 1) * region.y; ++y) {
            const T* row = scores.data() + (x * volume.y + y) * volume.z + k * region.z;
            for (std::int64_t z = 0; z < region.z; ++z) sum += static_cast<double>(row[z]);
          }
        pooled[static_cast<std::size_t>((i * grid.y + j) * grid.z + k)] = static_cast<T>(sum / count);
      }
}

// Writes the region weights A = softmax(R) (N of them, [i][j][k]) and the
// voxel gate G = N · A[region of the voxel] (X · Y · Z, [x][y][z]).
// Non-finite scores: see the header. An empty volume writes nothing.
// Throws std::invalid_argument as region_average_pool does; the outputs are
// then untouched.
template <std::floating_point T>
void region_softmax_gate(std::span<const T> scores, const volume_extent& volume, const volume_extent& region,
                         std::span<T> region_weights, std::span<T> gate) {
  constexpr const char* fn = "region_softmax_gate";
  const auto grid = detail::region_grid(volume, region, fn);
  const std::int64_t n = grid.x * grid.y * grid.z;
  detail::require_size(gate, volume.x * volume.y * volume.z, fn, "gate");
  detail::require_size(region_weights, n, fn, "region_weights");
  region_average_pool(scores, volume, region, region_weights);
  if (n == 0) return;
  // max that propagates NaN, as PyTorch's reduction does
  T max = -std::numeric_limits<T>::infinity();
  for (const T r : region_weights) max = (r != r || r > max) ? r : max;
  double sum = 0;
  for (T& r : region_weights) {
    r = std::exp(r - max);
    sum += static_cast<double>(r);
  }
  for (T& r : region_weights) r = static_cast<T>(static_cast<double>(r) / sum);
  const T scale = static_cast<T>(n);
  for (std::int64_t x = 0; x < volume.x; ++x)
    for (std::int64_t y = 0; y < volume.y; ++y) {
      const T* weights = region_weights.data() + ((x / region.x) * grid.y + y / region.y) * grid.z;
      T* out = gate.data() + (x * volume.y + y) * volume.z;
      for (std::int64_t z = 0; z < volume.z; ++z) out[z] = scale * weights[z / region.z];
    }
}

// Writes F̄ = F + G ⊙ b, one fused multiply-add per element: features and
// output are [C, V] (channels_first) or [V, C] (channels_last) for V voxels,
// gate is [V], residual b is [C]. output may be features itself (in place).
// NaN and Inf propagate element by element. Empty inputs write nothing.
// Throws std::invalid_argument when a span size does not match; the output
// is then untouched.
template <std::floating_point T>
void gated_channel_residual(std::span<const T> features, std::span<const T> gate, std::span<const T> residual,
                            channel_layout layout, std::span<T> output, thread_pool& pool = default_pool()) {
  constexpr const char* fn = "gated_channel_residual";
  const auto voxels = static_cast<std::int64_t>(gate.size()), channels = static_cast<std::int64_t>(residual.size());
  const std::int64_t total = detail::checked_product({voxels, channels}, fn, "features");
  detail::require_size(features, total, fn, "features");
  detail::require_size(output, total, fn, "output");
  constexpr std::int64_t task = 4096;  // voxels per parallel task
  const T* f = features.data();
  const T* g = gate.data();
  const T* b = residual.data();
  T* out = output.data();
  pool.parallel_for(static_cast<std::size_t>((voxels + task - 1) / task), [&](std::size_t t0, std::size_t t1) {
    const auto v0 = static_cast<std::int64_t>(t0) * task;
    const std::int64_t v1 = std::min(voxels, static_cast<std::int64_t>(t1) * task);
    if (layout == channel_layout::channels_last) {
      for (std::int64_t v = v0; v < v1; ++v)
        for (std::int64_t c = 0; c < channels; ++c) out[v * channels + c] = std::fma(g[v], b[c], f[v * channels + c]);
    } else {
      for (std::int64_t c = 0; c < channels; ++c)
        for (std::int64_t v = v0; v < v1; ++v) out[c * voxels + v] = std::fma(g[v], b[c], f[c * voxels + v]);
    }
  });
}

}  // namespace sphereocc
