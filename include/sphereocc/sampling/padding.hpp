// Padding rules of the samplers: what a sample near or outside the edge of a
// feature map reads.
//
// Coordinates: continuous pixel-index coordinates on each axis of a map of n
// pixels, pixel i centred at i and covering [i − 0.5, i + 0.5] (PyTorch's
// grid_sample after unnormalising, mmcv's h_im / w_im). The docs/spec.md §1
// coordinate with centres at i + 0.5 is this one plus 0.5.
//
// Rules, per axis:
//   zeros       a tap outside [0, n) reads 0 (PyTorch "zeros", mmcv).
//   border      the coordinate is clamped to [0, n − 1] (PyTorch "border").
//   reflection  the coordinate is reflected at the pixel centres 0 and n − 1
//               (align_corners) or at the edges −0.5 and n − 0.5 (otherwise),
//               as often as needed, then clamped (PyTorch "reflection").
//   wrap        the map is periodic: index i reads i mod n (the 360° ERP
//               horizontal wrap; upstream has no such mode).
// Non-finite and huge coordinates never read out of bounds and never convert
// an out-of-range float to an integer:
//   NaN         reads nothing on every rule: the sample is 0.
//   ±Inf        zeros: 0; border: the edge pixel (the limit); reflection and
//               wrap: 0 (no limit exists).
//   huge finite zeros: 0; border: the edge pixel; reflection and wrap reduce
//               the coordinate exactly (fmod is exact), so the sample is that
//               of the exactly reduced coordinate. PyTorch instead loses the
//               reduction to rounding (and overflows int32 indices).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace sphereocc {

enum class edge_rule { zeros, border, reflection, wrap };

inline std::string to_string(edge_rule rule) {
  switch (rule) {
    case edge_rule::zeros: return "zeros";
    case edge_rule::border: return "border";
    case edge_rule::reflection: return "reflection";
    case edge_rule::wrap: return "wrap";
  }
  return "edge_rule(" + std::to_string(static_cast<int>(rule)) + ")";
}

// The padding of a 2-D sampler: one rule for x (columns) and one for y (rows).
// Invariant (checked by validate()): x == y ∈ {zeros, border, reflection}
// (PyTorch's three modes), or x == wrap with y ∈ {zeros, border} (wrap_x).
struct sampling_padding {
  edge_rule x = edge_rule::zeros;
  edge_rule y = edge_rule::zeros;

  static constexpr sampling_padding zeros() { return {edge_rule::zeros, edge_rule::zeros}; }
  static constexpr sampling_padding border() { return {edge_rule::border, edge_rule::border}; }
  static constexpr sampling_padding reflection() { return {edge_rule::reflection, edge_rule::reflection}; }
  // Horizontal 360° wrap for ERP maps; rows outside the map read zeros or the
  // border row.
  static constexpr sampling_padding wrap_x(edge_rule vertical = edge_rule::zeros) {
    return {edge_rule::wrap, vertical};
  }

  constexpr bool operator==(const sampling_padding&) const = default;

  // Throws std::invalid_argument when the invariant does not hold.
  void validate() const {
    const bool pytorch_mode = x == y && x != edge_rule::wrap;
    const bool wrap_mode = x == edge_rule::wrap && (y == edge_rule::zeros || y == edge_rule::border);
    if (!pytorch_mode && !wrap_mode)
      throw std::invalid_argument("sampling_padding: unsupported combination x = " + to_string(x) +
                                  ", y = " + to_string(y) +
                                  " (use zeros, border, reflection, or wrap_x with zeros or border rows)");
  }
};

}  // namespace sphereocc
