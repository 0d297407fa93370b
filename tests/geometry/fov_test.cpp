#include <catch2/catch.hpp>

#include "sphereocc/geometry/spherical.hpp"

TEST_CASE("smoke") {
  auto s = sphereocc::xyz_to_spherical(1.0, 1.0, 0.0);
  CHECK(s.azimuth == Approx(0.7853981633974483));
}
