// BEV semantic mapping metrics (paper appendix "Metrics", docs/spec.md §5): per-class
// IoU = TP / (TP + FP + FN) over a whole data set and mIoU over the C = 7
// classes of taxonomy/bev_classes.hpp, on a 200 × 200 grid by default.
//
// Maps are multi-label, as map-segmentation heads predict them (one binary
// mask per class, thresholded per class): a frame is C masks [c][i][j], the
// grid's x index i and y index j (grid/voxel_grid.hpp), nonzero = class c
// present; an optional valid mask [i][j] (nonzero = evaluated) leaves cells
// out. A class with TP + FP + FN = 0 has IoU NaN and is left out of the mean
// (NaN when all are). Counts are integers: accumulators merge exactly.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/taxonomy/bev_classes.hpp"

namespace sphereocc {

struct bev_frame {
  std::span<const std::uint8_t> gt;         // [C][X][Y]
  std::span<const std::uint8_t> pred;       // [C][X][Y]
  std::span<const std::uint8_t> mask = {};  // [X][Y]; empty: every cell
};

struct bev_class_counts {
  std::uint64_t tp = 0, fp = 0, fn = 0;
  friend bool operator==(const bev_class_counts&, const bev_class_counts&) = default;
};

// The paper's 7 BEV class names, in id order.
inline std::vector<std::string> bev_class_names() {
  std::vector<std::string> names;
  names.reserve(bev_classes.size());
  for (const auto& c : bev_classes) names.emplace_back(c.name);
  return names;
}

class bev_accumulator {
 public:
  // Throws std::invalid_argument unless 1 ≤ names.size() and both extents
  // are positive (their product not overflowing).
  explicit bev_accumulator(std::vector<std::string> names = bev_class_names(), std::int64_t x = 200,
                           std::int64_t y = 200)
      : names_(std::move(names)), x_(x), y_(y), counts_(names_.size()) {
    if (names_.empty()) throw std::invalid_argument("bev_accumulator: no classes");
    if (x <= 0 || y <= 0 || x > std::numeric_limits<std::int64_t>::max() / y / static_cast<std::int64_t>(names_.size()))
      throw std::invalid_argument("bev_accumulator: map of " + std::to_string(x) + " × " + std::to_string(y) +
                                  " cells is not positive or too large");
  }

  // Builds an accumulator holding counts (e.g. read back from JSON).
  // Throws std::invalid_argument when there is not one count per class.
  bev_accumulator(std::vector<std::string> names, std::int64_t x, std::int64_t y, std::int64_t frames,
                  std::vector<bev_class_counts> counts)
      : bev_accumulator(std::move(names), x, y) {
    if (counts.size() != names_.size())
      throw std::invalid_argument("bev_accumulator: " + std::to_string(counts.size()) + " counts for " +
                                  std::to_string(names_.size()) + " classes");
    frames_ = frames;
    counts_ = std::move(counts);
  }

  const std::vector<std::string>& class_names() const { return names_; }
  std::int64_t extent_x() const { return x_; }
  std::int64_t extent_y() const { return y_; }
  std::int64_t frames() const { return frames_; }
  const std::vector<bev_class_counts>& counts() const { return counts_; }

  // Accumulates one frame.
  // Throws std::invalid_argument, leaving the accumulator unchanged, when a
  // map does not have C · X · Y cells or the mask X · Y.
  void add(const bev_frame& f) {
    const auto cells = static_cast<std::size_t>(x_ * y_);
    const std::size_t maps = names_.size() * cells;
    if (f.gt.size() != maps || f.pred.size() != maps || (!f.mask.empty() && f.mask.size() != cells))
      throw std::invalid_argument("bev_accumulator: maps of " + std::to_string(f.gt.size()) + " and " +
                                  std::to_string(f.pred.size()) + " cells and a mask of " +
                                  std::to_string(f.mask.size()) + " for " + std::to_string(names_.size()) +
                                  " classes of " + std::to_string(cells));
    for (std::size_t c = 0; c < names_.size(); ++c) {
      const std::uint8_t* g = f.gt.data() + c * cells;
      const std::uint8_t* p = f.pred.data() + c * cells;
      std::uint64_t tp = 0, fp = 0, fn = 0;
      for (std::size_t i = 0; i < cells; ++i) {
        const bool seen = f.mask.empty() || f.mask[i] != 0, gi = g[i] != 0, pi = p[i] != 0;
        tp += seen & gi & pi;
        fp += seen & !gi & pi;
        fn += seen & gi & !pi;
      }
      counts_[c].tp += tp;
      counts_[c].fp += fp;
      counts_[c].fn += fn;
    }
    ++frames_;
  }

  // Adds another accumulator's counts.
  // Throws std::invalid_argument when classes or extents differ.
  void merge(const bev_accumulator& other) {
    if (other.names_ != names_ || other.x_ != x_ || other.y_ != y_)
      throw std::invalid_argument("bev_accumulator: merging accumulators of different classes or maps");
    for (std::size_t c = 0; c < counts_.size(); ++c) {
      counts_[c].tp += other.counts_[c].tp;
      counts_[c].fp += other.counts_[c].fp;
      counts_[c].fn += other.counts_[c].fn;
    }
    frames_ += other.frames_;
  }

  // Returns: the IoU of class index c (0-based), NaN when it never occurs.
  // Throws std::out_of_range for c ≥ the number of classes.
  double iou(std::size_t c) const {
    const auto& k = counts_.at(c);
    const std::uint64_t union_ = k.tp + k.fp + k.fn;
    return union_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                       : static_cast<double>(k.tp) / static_cast<double>(union_);
  }

  // Returns: the mean of the IoUs that are not NaN, NaN when none is.
  double miou() const {
    double sum = 0;
    int present = 0;
    for (std::size_t c = 0; c < counts_.size(); ++c)
      if (const double i = iou(c); !std::isnan(i)) {
        sum += i;
        ++present;
      }
    return present == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / present;
  }

 private:
  std::vector<std::string> names_;
  std::int64_t x_, y_;
  std::int64_t frames_ = 0;
  std::vector<bev_class_counts> counts_;
};

// Returns: the multi-label masks [C][X][Y] of a single-label map [X][Y]
// (0 = background, c = class c, 255 = none of the classes; mask such cells
// out with bev_frame::mask to ignore them).
// Throws std::invalid_argument, naming the first cell, for a label outside
// 0..C and 255.
inline std::vector<std::uint8_t> bev_masks_from_labels(std::span<const std::uint8_t> labels, int num_classes) {
  std::vector<std::uint8_t> masks(static_cast<std::size_t>(num_classes) * labels.size(), 0);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint8_t l = labels[i];
    if (l == 0 || l == 255) continue;
    if (l > num_classes)
      throw std::invalid_argument("bev_masks_from_labels: cell " + std::to_string(i) + " has label " +
                                  std::to_string(l) + ", outside 0.." + std::to_string(num_classes) + " and 255");
    masks[static_cast<std::size_t>(l - 1) * labels.size() + i] = 1;
  }
  return masks;
}

// Returns: the 7 BEV masks [7][X][Y] of a unified-class occupancy volume
// [x][y][z] (our choice; the paper does not say how its BEV ground truth is
// made): class b is present in column (i, j) when some voxel of the column
// has a unified class mapping to b (unified_to_bev). Empty (0) and ignored
// (255) voxels mark nothing.
// Throws std::invalid_argument for a volume of another size or, naming the
// voxel, a label outside 0..9 and 255.
template <std::int64_t X, std::int64_t Y, std::int64_t Z>
std::vector<std::uint8_t> bev_masks_from_occupancy(const voxel_grid<X, Y, Z>& grid,
                                                   std::span<const std::uint8_t> labels) {
  if (static_cast<std::int64_t>(labels.size()) != grid.size())
    throw std::invalid_argument("bev_masks_from_occupancy: " + std::to_string(labels.size()) +
                                " labels for a grid of " + std::to_string(grid.size()) + " voxels");
  const auto columns = static_cast<std::size_t>(grid.extent(0) * grid.extent(1));
  const auto z = static_cast<std::size_t>(grid.extent(2));
  std::vector<std::uint8_t> masks(num_bev_classes * columns, 0);
  for (std::size_t v = 0; v < labels.size(); ++v) {
    const std::uint8_t l = labels[v];
    if (l == 0 || l == 255) continue;
    if (l > num_unified_classes) {
      const auto at = grid.from_flat_index(static_cast<std::int64_t>(v));
      throw std::invalid_argument("bev_masks_from_occupancy: voxel (" + std::to_string(at.i) + ", " +
                                  std::to_string(at.j) + ", " + std::to_string(at.k) + ") has label " +
                                  std::to_string(l) + ", outside 0..9 and 255");
    }
    masks[static_cast<std::size_t>(unified_to_bev(l) - 1) * columns + v / z] = 1;
  }
  return masks;
}

}  // namespace sphereocc
