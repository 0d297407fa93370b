// Helpers shared by the tests of sphereocc::viz.
#pragma once

#include <catch2/catch.hpp>

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>

#include "sphereocc/viz/canvas.hpp"

namespace sphereocc::test {

// Requires fn() to throw std::invalid_argument whose message contains `part`.
inline void require_invalid(const std::function<void()>& fn, const std::string& part) {
  try {
    fn();
  } catch (const std::invalid_argument& e) {
    INFO("message: " << e.what());
    CHECK(std::string(e.what()).find(part) != std::string::npos);
    return;
  }
  FAIL("no std::invalid_argument (expected one mentioning \"" << part << "\")");
}

// The smallest box holding every pixel of c that differs from `ground`;
// width 0 when there is none.
struct pixel_box {
  std::int64_t x0, y0, x1, y1;  // [x0, x1) × [y0, y1)
  std::int64_t width() const { return x1 - x0; }
};

inline pixel_box box_of(const viz::canvas& c, rgb8 ground) {
  pixel_box b{c.width(), c.height(), 0, 0};
  for (std::int64_t y = 0; y < c.height(); ++y)
    for (std::int64_t x = 0; x < c.width(); ++x)
      if (c.at(x, y) != ground)
        b = {std::min(b.x0, x), std::min(b.y0, y), std::max(b.x1, x + 1), std::max(b.y1, y + 1)};
  return b.x1 == 0 ? pixel_box{0, 0, 0, 0} : b;
}

// Returns: whether `part` appears in `whole` with its top-left pixel at (x, y).
inline bool contains_at(const viz::canvas& whole, const viz::canvas& part, std::int64_t x, std::int64_t y) {
  if (x < 0 || y < 0 || x + part.width() > whole.width() || y + part.height() > whole.height()) return false;
  for (std::int64_t py = 0; py < part.height(); ++py)
    for (std::int64_t px = 0; px < part.width(); ++px)
      if (whole.at(x + px, y + py) != part.at(px, py)) return false;
  return true;
}

}  // namespace sphereocc::test

namespace sphereocc {
// Catch2 prints colours of failed comparisons through this.
inline std::ostream& operator<<(std::ostream& os, const rgb8& c) {
  return os << "rgb(" << int(c.r) << ", " << int(c.g) << ", " << int(c.b) << ")";
}
}  // namespace sphereocc

namespace sphereocc::test {
// Returns: the first offset (x, y), row by row, at which `part` appears in
// `whole`, or (-1, -1).
inline std::pair<std::int64_t, std::int64_t> find_in(const viz::canvas& whole, const viz::canvas& part) {
  for (std::int64_t y = 0; y + part.height() <= whole.height(); ++y)
    for (std::int64_t x = 0; x + part.width() <= whole.width(); ++x)
      if (contains_at(whole, part, x, y)) return {x, y};
  return {-1, -1};
}
}  // namespace sphereocc::test
