#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "sphereocc/metrics/partitions.hpp"

using namespace sphereocc;

TEST_CASE("azimuth sectors: exact on the boundaries, atan2 elsewhere", "[partitions]") {
  // Boundary directions belong to the interval starting there.
  CHECK(azimuth_sector(1, 0) == 0);
  CHECK(azimuth_sector(2, 2) == 1);
  CHECK(azimuth_sector(0, 3) == 2);
  CHECK(azimuth_sector(-1, 1) == 3);
  CHECK(azimuth_sector(-1, 0) == 4);
  CHECK(azimuth_sector(-0.25, -0.25) == 5);
  CHECK(azimuth_sector(0, -1) == 6);
  CHECK(azimuth_sector(1, -1) == 7);
  CHECK(azimuth_sector(0, 0) == 0);
  CHECK(azimuth_sector(-0.0, 0.0) == 0);
  // On a boundary up to rounding, as computed voxel centres are.
  CHECK(azimuth_sector(1, std::nextafter(1.0, 0.0)) == 1);
  CHECK(azimuth_sector(-40 + 99.5 * 0.4, -40 + 100.5 * 0.4) == 3);
  CHECK(azimuth_sector(1, -1e-300) == 0);
  // Past the tolerance, counter-clockwise, and just before 360°.
  CHECK(azimuth_sector(1, 1 + 1e-9) == 1);
  CHECK(azimuth_sector(1, 1 - 1e-9) == 0);
  CHECK(azimuth_sector(1, -1e-9) == 7);
  CHECK(azimuth_sector(-1, -1e-9) == 4);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    CHECK_THROWS_WITH(azimuth_sector(bad, 1), Catch::Contains("not finite"));
    CHECK_THROWS(azimuth_sector(1, -bad));
  }
  const unsigned seed = 31;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-60, 60);
  for (int n = 0; n < 100'000; ++n) {
    const double x = u(rng), y = u(rng);
    long double deg =
        std::atan2(static_cast<long double>(y), static_cast<long double>(x)) * 180 / std::numbers::pi_v<long double>;
    if (deg < 0) deg += 360;
    const long double frac = deg / 45 - std::floor(deg / 45);
    if (frac < 1e-9L || frac > 1 - 1e-9L) continue;
    INFO("seed " << seed << ": (" << x << ", " << y << ")");
    REQUIRE(azimuth_sector(x, y) == static_cast<int>(deg / 45));
  }
}

TEST_CASE("azimuth sectors of a grid's columns", "[partitions]") {
  const voxel_grid<> grid({4, 4, 1}, {{-2, -2, 0}, {2, 2, 1}});
  // Column centres ±0.5, ±1.5: (1.5, 0.5) is in 0–45°, (-1.5, -0.5) in 180–225°.
  const auto heading = azimuth_sector_of_columns(grid, azimuth_origin::heading);
  const auto left = azimuth_sector_of_columns(grid, azimuth_origin::image_left);
  auto at = [&](const std::vector<std::uint8_t>& s, int i, int j) { return s[static_cast<std::size_t>(4 * i + j)]; };
  CHECK(at(heading, 3, 2) == 0);
  CHECK(at(heading, 2, 3) == 1);
  CHECK(at(heading, 0, 1) == 4);
  CHECK(at(heading, 3, 0) == 7);
  for (std::size_t c = 0; c < 16; ++c) CHECK(left[c] == (heading[c] + 4) % 8);
  // Occ3D's centres on the anti-diagonal are on it only up to rounding.
  const auto occ3d = azimuth_sector_of_columns(occ3d_grid(), azimuth_origin::heading);
  CHECK(occ3d[99 * 200 + 100] == 3);   // (-0.2, 0.2): 135°
  CHECK(occ3d[100 * 200 + 100] == 1);  // (0.2, 0.2): 45°
  // The centre column of an odd grid is on the z axis: sector 0.
  const voxel_grid<> odd({5, 5, 1}, {{-40, -40, 0}, {40, 40, 1}});
  CHECK(azimuth_sector_of_columns(odd, azimuth_origin::heading)[2 * 5 + 2] == 0);
  CHECK(azimuth_sector_name(0) == "0-45");
  CHECK(azimuth_sector_name(7) == "315-360");
}

TEST_CASE("layer groups", "[partitions]") {
  CHECK(paper_layer_groups(16) == std::vector<layer_group>{{12, 15}, {8, 11}, {4, 7}, {0, 3}});
  CHECK(paper_layer_groups(8) == std::vector<layer_group>{{6, 7}, {4, 5}, {2, 3}, {0, 1}});
  CHECK(paper_layer_groups(6).empty());
  CHECK(layer_group_name({12, 15}) == "12-15");
  const auto of = layer_group_of_layers({{12, 15}, {0, 3}}, 16);
  CHECK(of[13] == 0);
  CHECK(of[0] == 1);
  CHECK(of[7] == 2);  // in no group
  CHECK_THROWS_WITH(layer_group_of_layers({{3, 2}}, 16), Catch::Contains("3-2 is not within [0, 15]"));
  CHECK_THROWS_WITH(layer_group_of_layers({{0, 16}}, 16), Catch::Contains("not within"));
  CHECK_THROWS_WITH(layer_group_of_layers({{-1, 2}}, 16), Catch::Contains("not within"));
  CHECK_THROWS_WITH(layer_group_of_layers({{0, 4}, {4, 6}}, 16), Catch::Contains("4-6 overlaps another"));
}

TEST_CASE("reduced-FoV regions of voxels", "[partitions]") {
  const voxel_grid<> grid({20, 20, 8}, surroundocc_range);
  const erp_camera camera;
  for (const reduced_fov fov :
       {reduced_fov{360, 136.7}, reduced_fov{120, 136.7}, reduced_fov{360, 46.7}, reduced_fov{180, 76.7}}) {
    const auto region = fov_region(grid, camera, fov);
    std::size_t differ = 0, kept = 0;
    grid.for_each_voxel([&](const voxel_index& v) {
      // docs/spec.md §5 in long double: |θ| ≤ h / 2, φ_min ≤ φ ≤ φ_min + v.
      const auto c = grid.voxel_centre(v);
      const long double x = c[0], y = c[1], z = c[2], pi = std::numbers::pi_v<long double>;
      const long double theta = std::atan2(y, x), phi = std::atan2(z, std::hypot(x, y));
      const bool want = std::abs(theta) <= fov.horizontal_deg * pi / 360 && phi >= camera.phi_min &&
                        phi <= camera.phi_min + fov.vertical_deg * pi / 180;
      differ += region[static_cast<std::size_t>(grid.flat_index(v))] != want;
      kept += want;
    });
    INFO("FoV " << fov_name(fov));
    CHECK(differ == 0);
    CHECK(kept > 0);
  }
  CHECK(fov_name({360, 136.7}) == "h360-v136.7");
  CHECK_THROWS_WITH(fov_region(grid, camera, {0, 136.7}), Catch::Contains("outside (0, 360]"));
  CHECK_THROWS_WITH(fov_region(grid, camera, {360, -1}), Catch::Contains("not positive"));
  erp_camera bad;
  bad.width = 0;
  CHECK_THROWS(fov_region(grid, bad, {360, 136.7}));
}
