// The elevation range of an ERP image, the part of an erp_camera
// (geometry/erp.hpp) that its pixels do not give.
#pragma once

#include <cstddef>
#include <cstdint>
#include <numbers>

#include "sphereocc/geometry/erp.hpp"

namespace sphereocc {

// Elevations of the top (v = 0) and bottom (v = H) edges of an ERP image, in
// radians. Invariant (checked by camera().validate()):
// −π/2 ≤ phi_min < phi_max ≤ π/2.
struct erp_range {
  double phi_min = -std::numbers::pi / 2;
  double phi_max = std::numbers::pi / 2;

  // The whole sphere, the range of an ordinary 360° panorama.
  static constexpr erp_range full_sphere() { return {}; }
  // The range of the Spheriverse camera and of the network input (docs/spec.md §1).
  static constexpr erp_range spheriverse() {
    return {erp_camera::spheriverse().phi_min, erp_camera::spheriverse().phi_max};
  }

  // Returns: the ERP camera of an image of width × height pixels with this range.
  constexpr erp_camera camera(std::size_t width, std::size_t height) const {
    return {static_cast<std::int64_t>(width), static_cast<std::int64_t>(height), phi_min, phi_max};
  }
  constexpr bool operator==(const erp_range&) const = default;
};

}  // namespace sphereocc
