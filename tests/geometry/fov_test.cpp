#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>

#include "sphereocc/geometry/fov.hpp"

using namespace sphereocc;

namespace {
std::size_t count(const std::vector<std::uint8_t>& m) { return std::accumulate(m.begin(), m.end(), std::size_t{0}); }
}  // namespace

TEST_CASE("full FoV keeps every pixel", "[fov]") {
  const erp_camera camera{96, 40};
  CHECK(count(fov_mask(camera, {})) == 96 * 40);
}

TEST_CASE("horizontal FoVs keep the centred columns", "[fov]") {
  const erp_camera camera{720, 8};
  for (double h : paper_horizontal_fovs_deg) {
    const auto mask = fov_mask(camera, {h, 136.7});
    INFO("horizontal FoV " << h);
    // 720 columns of 0.5°: the FoV keeps h / 0.5 columns, centred on u = 360.
    const auto kept_columns = static_cast<std::size_t>(std::lround(h / 0.5));
    CHECK(count(mask) == kept_columns * 8);
    for (std::int64_t j = 0; j < camera.width; ++j) {
      const double centre_deg = (static_cast<double>(j) + 0.5) * 0.5 - 180.0;
      CHECK(mask[static_cast<std::size_t>(j)] == (std::abs(centre_deg) <= h / 2));
    }
  }
}

TEST_CASE("vertical FoVs keep the lower rows", "[fov]") {
  // 1367 rows of 0.1° from 90° down to -46.7°.
  const double fov = 136.7 * std::numbers::pi / 180;
  const erp_camera camera{4, 1367, std::numbers::pi / 2 - fov, std::numbers::pi / 2};
  for (double v : paper_vertical_fovs_deg) {
    const auto mask = fov_mask(camera, {360, v});
    INFO("vertical FoV " << v);
    const auto kept_rows = static_cast<std::size_t>(std::lround(v / 0.1));
    CHECK(count(mask) == kept_rows * 4);
    // The kept rows are the bottom ones.
    CHECK(mask.back() == 1);
    CHECK(mask.front() == (v >= 136.7));
  }
}

TEST_CASE("reduced FoV errors and NaN", "[fov]") {
  const erp_camera camera{32, 16};
  CHECK_THROWS_AS(fov_mask(camera, {0, 100}), std::invalid_argument);
  CHECK_THROWS_AS(fov_mask(camera, {361, 100}), std::invalid_argument);
  CHECK_THROWS_AS(fov_mask(camera, {180, -1}), std::invalid_argument);
  CHECK_THROWS_AS(fov_mask(camera, {std::nan(""), 100}), std::invalid_argument);
  CHECK_THROWS_AS(fov_mask(camera, {180, std::nan("")}), std::invalid_argument);
  CHECK_THROWS_AS(fov_mask(erp_camera{0, 16}, {}), std::invalid_argument);
  CHECK_FALSE(fov_keeps(camera, {}, std::nan(""), 0));
  CHECK_FALSE(fov_keeps(camera, {}, 0, std::nan("")));
}

TEST_CASE("apply_fov_mask zeroes the masked pixels of every channel", "[fov]") {
  const erp_camera camera{8, 4};
  const auto mask = fov_mask(camera, {180, 136.7});
  std::vector<std::uint8_t> image(8 * 4 * 3, 200);
  apply_fov_mask<std::uint8_t>(mask, image, 3);
  for (std::size_t p = 0; p < mask.size(); ++p)
    for (std::size_t c = 0; c < 3; ++c) CHECK(image[p * 3 + c] == (mask[p] ? 200 : 0));
  std::vector<std::uint8_t> wrong(8 * 4 * 3 - 1);
  CHECK_THROWS_AS(apply_fov_mask<std::uint8_t>(mask, wrong, 3), std::invalid_argument);
  CHECK_THROWS_AS(apply_fov_mask<std::uint8_t>(mask, image, 0), std::invalid_argument);
}
