// RayIoU (SparseOcc, loaders/ray_metrics.py main_rayiou and calc_rayiou):
// semantic occupancy scored along LiDAR-like rays instead of voxel by voxel.
//
// Per frame, every ray of lidar_rays() from each of the frame's origins
// (metrics/temporal_origins.hpp) is cast through the ground truth and the
// prediction (metrics/ray_casting.hpp), giving a first-hit label and depth in
// each. A ray is evaluated when its ground-truth hit is not free. Over all
// evaluated rays of all frames, per label c and distance threshold
// τ ∈ {1, 2, 4} m:
//   GT_c = rays with GT label c,   P_c = rays with predicted label c,
//   TP_c,τ = rays with both labels c and |depth_pred − depth_gt| < τ
//            (float32, as upstream)
//   IoU_c,τ = TP_c,τ / (GT_c + P_c − TP_c,τ), NaN when the denominator is 0
//   RayIoU@τ = nanmean over the protocol's classes, RayIoU = nanmean of all
//   IoU_c,τ (equal to the mean of the three: a class is NaN at every τ or at
//   none).
// Labels: occupied is any label but the protocol's free one (Occ3D's 17,
// surroundocc's 0), as upstream's binarisation (sem < 17 → 1, 17 → 0, and
// any label above 17 stays nonzero). Label 255 is therefore opaque: a ray
// stopping at it has label 255, which counts in no class (a GT hit of 255 is
// evaluated, so a prediction's class there counts in P_c). No camera mask:
// RayIoU scores every ray.
// Counts are integers, so accumulators of disjoint frame sets merge into
// exactly the accumulator of their union, in any order.
// Not thread-safe; add() can spread one frame's rays over a thread pool.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/metrics/protocol.hpp"
#include "sphereocc/metrics/ray_casting.hpp"

namespace sphereocc {

// Upstream's distance thresholds, metres.
inline constexpr std::array<float, 3> rayiou_thresholds{1.0f, 2.0f, 4.0f};

struct rayiou_frame {
  std::span<const std::uint8_t> gt;                // [x][y][z], grid().size() voxels
  std::span<const std::uint8_t> pred;              // likewise
  std::span<const std::array<double, 3>> origins;  // metres, the grid's frame
};

// The accumulated state: what serialises and merges.
struct rayiou_counts {
  std::int64_t frames = 0;
  std::int64_t origins = 0;                      // rays cast: origins · lidar_ray_count
  std::uint64_t evaluated_rays = 0;              // rays whose GT hit is not free
  std::vector<std::uint64_t> gt;                 // GT_c per label 0..num_labels − 1
  std::vector<std::uint64_t> pred;               // P_c per label
  std::array<std::vector<std::uint64_t>, 3> tp;  // TP_c,τ per threshold and label
  friend bool operator==(const rayiou_counts&, const rayiou_counts&) = default;
};

// Fractions in [0, 1], NaN where undefined.
struct rayiou_figures {
  std::array<std::vector<double>, 3> iou;  // per threshold, of classes first_class..last_class
  std::array<double, 3> rayiou_at{};       // RayIoU@1, @2, @4
  double rayiou = 0;
};

// Returns: the hits of every ray from every origin through each volume,
// origin-major (origin t, ray r at t · rays.size() + r), volume v's in
// hits[v]. The rays are spread over the pool's threads when one is given.
// Throws std::invalid_argument for a NaN origin coordinate.
// Precondition: every volume has grid.size() voxels; hits.size() ==
// volumes.size() ≤ 32, each of origins.size() · rays.size() entries.
inline void cast_rays(const ray_grid& grid, std::span<const std::uint8_t* const> volumes, std::uint8_t free_label,
                      std::span<const std::array<double, 3>> origins, std::span<const ray_direction> rays,
                      std::span<const std::span<ray_hit>> hits, thread_pool* pool = nullptr) {
  std::vector<ray_origin> o;
  for (const auto& p : origins) o.push_back(make_ray_origin(grid, p));
  const std::size_t n = o.size() * rays.size(), v = volumes.size();
  auto run = [&](std::size_t begin, std::size_t end) {
    std::array<ray_hit, 32> h;
    for (std::size_t i = begin; i < end; ++i) {
      cast_ray(grid, volumes, free_label, o[i / rays.size()], rays[i % rays.size()], std::span(h.data(), v));
      for (std::size_t k = 0; k < v; ++k) hits[k][i] = h[k];
    }
  };
  if (pool) pool->parallel_for(n, run);
  else run(0, n);
}

class rayiou_accumulator {
 public:
  // Throws std::invalid_argument for a protocol of more than 254 labels or a
  // grid the ray caster refuses (ray_grid).
  rayiou_accumulator(protocol_spec protocol, const voxel_grid<>& grid)
      : protocol_(std::move(protocol)), grid_(grid), rays_(grid) {
    if (protocol_.num_labels < 1 || protocol_.num_labels > 254)
      throw std::invalid_argument("rayiou_accumulator: " + std::to_string(protocol_.num_labels) +
                                  " labels is outside [1, 254]");
    counts_ = empty_counts();
  }

  // Builds an accumulator holding counts (e.g. read back from JSON).
  // Throws std::invalid_argument when the counts do not have one entry per label.
  rayiou_accumulator(protocol_spec protocol, const voxel_grid<>& grid, rayiou_counts counts)
      : rayiou_accumulator(std::move(protocol), grid) {
    const auto l = static_cast<std::size_t>(protocol_.num_labels);
    if (counts.gt.size() != l || counts.pred.size() != l || counts.tp[0].size() != l || counts.tp[1].size() != l ||
        counts.tp[2].size() != l)
      throw std::invalid_argument("rayiou_accumulator: counts do not have one entry per label");
    counts_ = std::move(counts);
  }

  const protocol_spec& protocol() const { return protocol_; }
  const voxel_grid<>& grid() const { return grid_; }
  const rayiou_counts& counts() const { return counts_; }
  std::int64_t frames() const { return counts_.frames; }

  // Accumulates one frame; its rays run on the pool's threads when one is given.
  // Throws std::invalid_argument, and leaves the accumulator unchanged, when a
  // volume does not have grid().size() voxels, a voxel has a label outside
  // 0..num_labels − 1 and 255 (the message names the volume, the voxel and
  // the label; every voxel is checked, since any may be hit), or an origin
  // coordinate is NaN. A frame without origins counts as a frame without rays.
  void add(const rayiou_frame& frame, thread_pool* pool = nullptr) {
    check_volume(frame.gt, "ground truth");
    check_volume(frame.pred, "prediction");
    const auto& rays = lidar_rays();
    const std::size_t n = frame.origins.size() * rays.size();
    gt_hits_.resize(n);
    pred_hits_.resize(n);
    const std::uint8_t* volumes[2] = {frame.gt.data(), frame.pred.data()};
    const std::span<ray_hit> hits[2] = {gt_hits_, pred_hits_};
    cast_rays(rays_, volumes, protocol_.free_label, frame.origins, rays, hits, pool);

    rayiou_counts sum = counts_;
    const std::uint8_t free = protocol_.free_label;
    const auto labels = static_cast<std::size_t>(protocol_.num_labels);
    for (std::size_t i = 0; i < n; ++i) {
      const ray_hit g = gt_hits_[i], p = pred_hits_[i];
      if (g.label == free) continue;
      ++sum.evaluated_rays;
      if (g.label < labels) ++sum.gt[g.label];
      if (p.label < labels) ++sum.pred[p.label];
      if (g.label != p.label || g.label >= labels) continue;
      const float error = std::abs(p.depth - g.depth);
      for (std::size_t t = 0; t < rayiou_thresholds.size(); ++t) sum.tp[t][g.label] += error < rayiou_thresholds[t];
    }
    ++sum.frames;
    sum.origins += static_cast<std::int64_t>(frame.origins.size());
    counts_ = std::move(sum);
  }

  // Adds the counts of another accumulator of the same protocol and grid.
  // Throws std::invalid_argument when they differ, std::overflow_error when
  // a count would overflow; *this is unchanged then.
  void merge(const rayiou_accumulator& other) {
    if (!(other.protocol_ == protocol_) || !other.grid_.same_as(grid_))
      throw std::invalid_argument("rayiou_accumulator: merging accumulators of different protocols or grids");
    rayiou_counts sum = counts_;
    auto add = [](auto& to, auto from) {
      if (from > std::numeric_limits<std::remove_reference_t<decltype(to)>>::max() - to)
        throw std::overflow_error("rayiou_accumulator: a count overflows");
      to += from;
    };
    add(sum.frames, other.counts_.frames);
    add(sum.origins, other.counts_.origins);
    add(sum.evaluated_rays, other.counts_.evaluated_rays);
    for (std::size_t c = 0; c < sum.gt.size(); ++c) {
      add(sum.gt[c], other.counts_.gt[c]);
      add(sum.pred[c], other.counts_.pred[c]);
      for (std::size_t t = 0; t < sum.tp.size(); ++t) add(sum.tp[t][c], other.counts_.tp[t][c]);
    }
    counts_ = std::move(sum);
  }

  // Returns: the figures of the counts (header).
  rayiou_figures figures() const {
    rayiou_figures f;
    double all = 0;
    int all_present = 0;
    for (std::size_t t = 0; t < rayiou_thresholds.size(); ++t) {
      double sum = 0;
      int present = 0;
      for (int c = protocol_.first_class; c <= protocol_.last_class; ++c) {
        const auto i = static_cast<std::size_t>(c);
        const std::uint64_t tp = counts_.tp[t][i], union_ = counts_.gt[i] + counts_.pred[i] - tp;
        const double iou = union_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                                       : static_cast<double>(tp) / static_cast<double>(union_);
        f.iou[t].push_back(iou);
        if (std::isnan(iou)) continue;
        sum += iou;
        ++present;
      }
      f.rayiou_at[t] = present == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / present;
      all += sum;
      all_present += present;
    }
    f.rayiou = all_present == 0 ? std::numeric_limits<double>::quiet_NaN() : all / all_present;
    return f;
  }

 private:
  rayiou_counts empty_counts() const {
    const std::vector<std::uint64_t> zero(static_cast<std::size_t>(protocol_.num_labels), 0);
    return {0, 0, 0, zero, zero, {zero, zero, zero}};
  }

  void check_volume(std::span<const std::uint8_t> v, const char* what) const {
    if (v.size() != rays_.size())
      throw std::invalid_argument(std::string("rayiou_accumulator: ") + what + " has " + std::to_string(v.size()) +
                                  " voxels, the grid " + std::to_string(rays_.size()));
    const auto labels = static_cast<std::uint8_t>(protocol_.num_labels);
    std::uint8_t worst = 0;
    for (const std::uint8_t l : v) worst = std::max<std::uint8_t>(worst, l == 255 ? 0 : l);
    if (worst < labels) return;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] < labels || v[i] == 255) continue;
      const auto z = static_cast<std::size_t>(rays_.extents()[2]), y = static_cast<std::size_t>(rays_.extents()[1]);
      throw std::invalid_argument(std::string("rayiou_accumulator: ") + what + " voxel (" +
                                  std::to_string(i / (y * z)) + ", " + std::to_string(i / z % y) + ", " +
                                  std::to_string(i % z) + ") has label " + std::to_string(v[i]) + ", outside 0.." +
                                  std::to_string(protocol_.num_labels - 1) + " and 255");
    }
  }

  protocol_spec protocol_;
  voxel_grid<> grid_;
  ray_grid rays_;
  rayiou_counts counts_;
  std::vector<ray_hit> gt_hits_, pred_hits_;  // the frame's, reused
};

}  // namespace sphereocc
