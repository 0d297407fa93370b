// Colours of the paper's figures and tables, as the paper defines them
// (\definecolor): 8-bit sRGB triples for classes, unit triples for scenes.
#pragma once

#include <cstdint>

namespace sphereocc {

struct rgb8 {
  std::uint8_t r, g, b;
  friend constexpr bool operator==(const rgb8&, const rgb8&) = default;
};

// Components in [0, 1].
struct rgb_unit {
  double r, g, b;
  friend constexpr bool operator==(const rgb_unit&, const rgb_unit&) = default;
};

}  // namespace sphereocc
