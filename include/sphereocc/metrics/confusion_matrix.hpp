// A confusion matrix of voxel counts and the IoU figures derived from it
// (paper appendix "Metrics", docs/spec.md §5).
//
// Rows are ground-truth labels, columns predicted labels, indices
// 0..num_labels − 1 for the protocol's labels and num_labels for label 255
// (row: ignored ground truth; column: "occupied, no class"). Voxels outside a
// mask are in no cell. Counts are exact integers, so matrices add exactly
// and in any order.
//
// From the matrix, for label c:
//   TP_c = M[c][c],  GT_c = Σ_p M[c][p],  P_c = Σ_{g ≠ 255} M[g][c]
//   IoU_c = TP_c / (GT_c + P_c − TP_c), NaN when the denominator is 0
// and with "occupied" meaning a label other than the free one (255 included
// in predictions), over rows g ≠ 255:
//   GeoIoU = |occupied gt ∧ occupied pred| / |occupied gt ∨ occupied pred|
// mIoU = mean of IoU_c over the protocol's classes whose IoU is not NaN (NaN
// when all are). Figures are fractions; reports print percent.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/metrics/protocol.hpp"

namespace sphereocc {

class confusion_matrix {
 public:
  // Throws std::invalid_argument unless 1 ≤ num_labels ≤ 255.
  explicit confusion_matrix(int num_labels) : labels_(num_labels) {
    if (num_labels < 1 || num_labels > 255)
      throw std::invalid_argument("confusion_matrix: " + std::to_string(num_labels) + " labels is outside [1, 255]");
    counts_.assign(static_cast<std::size_t>(side()) * static_cast<std::size_t>(side()), 0);
  }

  int num_labels() const { return labels_; }
  // Returns: num_labels + 1, the rows and columns including the 255 slot.
  int side() const { return labels_ + 1; }

  // Precondition: 0 ≤ gt, pred ≤ num_labels (the last is the 255 slot).
  std::uint64_t operator()(int gt, int pred) const { return counts_[index(gt, pred)]; }
  std::uint64_t& operator()(int gt, int pred) { return counts_[index(gt, pred)]; }

  // Returns: the counts, row-major, side() × side().
  std::span<const std::uint64_t> counts() const { return counts_; }
  std::span<std::uint64_t> counts() { return counts_; }

  // Returns: the sum of all counts.
  std::uint64_t total() const {
    std::uint64_t t = 0;
    for (const auto c : counts_) t += c;
    return t;
  }

  // Adds other's counts.
  // Throws std::invalid_argument when the sizes differ and std::overflow_error
  // when a count would exceed 2^64 − 1; *this is unchanged then.
  confusion_matrix& operator+=(const confusion_matrix& other) {
    if (other.labels_ != labels_)
      throw std::invalid_argument("confusion_matrix: adding " + std::to_string(other.labels_) + " labels to " +
                                  std::to_string(labels_));
    for (std::size_t i = 0; i < counts_.size(); ++i)
      if (counts_[i] > std::numeric_limits<std::uint64_t>::max() - other.counts_[i])
        throw std::overflow_error("confusion_matrix: a count overflows 2^64 - 1");
    for (std::size_t i = 0; i < counts_.size(); ++i) counts_[i] += other.counts_[i];
    return *this;
  }

  friend bool operator==(const confusion_matrix&, const confusion_matrix&) = default;

 private:
  std::size_t index(int gt, int pred) const {
    return static_cast<std::size_t>(gt) * static_cast<std::size_t>(side()) + static_cast<std::size_t>(pred);
  }

  int labels_;
  std::vector<std::uint64_t> counts_;
};

// Fractions in [0, 1], NaN where undefined.
struct iou_figures {
  std::vector<double> iou;  // of the protocol's classes first_class..last_class
  double miou = 0;
  double geo_iou = 0;
};

// Returns: the IoU of label c (0 ≤ c < num_labels) as in the header.
inline double label_iou(const confusion_matrix& m, int c) {
  std::uint64_t gt = 0, pred = 0;
  for (int p = 0; p < m.side(); ++p) gt += m(c, p);
  for (int g = 0; g < m.num_labels(); ++g) pred += m(g, c);
  const std::uint64_t tp = m(c, c), union_ = gt + pred - tp;
  return union_ == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(tp) / static_cast<double>(union_);
}

// Returns: the GeoIoU of the header, occupied meaning ≠ free_label.
inline double geometry_iou(const confusion_matrix& m, int free_label) {
  std::uint64_t both = 0, gt = 0, pred = 0;
  for (int g = 0; g < m.num_labels(); ++g) {
    for (int p = 0; p < m.side(); ++p) {
      const std::uint64_t n = m(g, p);
      gt += g != free_label ? n : 0;
      pred += p != free_label ? n : 0;
      both += g != free_label && p != free_label ? n : 0;
    }
  }
  const std::uint64_t union_ = gt + pred - both;
  return union_ == 0 ? std::numeric_limits<double>::quiet_NaN()
                     : static_cast<double>(both) / static_cast<double>(union_);
}

// Returns: the protocol's per-class IoU, mIoU and GeoIoU of the matrix.
// Throws std::invalid_argument when the matrix and the protocol disagree on
// the number of labels.
inline iou_figures evaluate_iou(const confusion_matrix& m, const protocol_spec& p) {
  if (m.num_labels() != p.num_labels)
    throw std::invalid_argument("evaluate_iou: matrix of " + std::to_string(m.num_labels()) +
                                " labels for a protocol of " + std::to_string(p.num_labels));
  iou_figures f;
  double sum = 0;
  int present = 0;
  for (int c = p.first_class; c <= p.last_class; ++c) {
    f.iou.push_back(label_iou(m, c));
    if (!std::isnan(f.iou.back())) {
      sum += f.iou.back();
      ++present;
    }
  }
  f.miou = present == 0 ? std::numeric_limits<double>::quiet_NaN() : sum / present;
  f.geo_iou = geometry_iou(m, p.free_label);
  return f;
}

}  // namespace sphereocc
