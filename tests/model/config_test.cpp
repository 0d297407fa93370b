// The configuration's presets, JSON round trip and the errors of invalid
// InternImage and preprocessing knobs (the reference's rules).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "sphereocc/model/config.hpp"

using namespace sphereocc;

TEST_CASE("presets by name validate and round-trip through JSON", "[model][config]") {
  for (const char* name : {"sphereocc", "baseline", "full", "tiny", "tiny_sphereocc"}) {
    INFO(name);
    const auto c = model::config::preset(name);
    REQUIRE(c);
    CHECK_NOTHROW(c->validate());
    CHECK(model::config::from_json(c->to_json()).to_json() == c->to_json());
  }
  CHECK_FALSE(model::config::preset("resnet"));
  CHECK_FALSE(model::config::preset(""));
  CHECK(model::config::preset("full")->to_json() == model::config::baseline().to_json());
}

TEST_CASE("the sphereocc preset is InternImage-T with ImageNet RGB input", "[model][config]") {
  const auto c = model::config::sphereocc();
  CHECK(c.internimage());
  CHECK(c.internimage_channels == 64);
  CHECK(c.internimage_depths == std::vector<std::int64_t>{4, 4, 18, 4});
  CHECK(c.internimage_groups == std::vector<std::int64_t>{4, 8, 16, 32});
  CHECK(c.internimage_post_norm);
  CHECK_FALSE(c.internimage_layer_scale);
  CHECK(c.backbone_channels() == std::array<std::int64_t, 3>{128, 256, 512});
  CHECK(c.pixel_order == "rgb");
  CHECK(c.pixel_mean == std::array<double, 3>{123.675, 116.28, 103.53});
  CHECK(c.pixel_std == std::array<double, 3>{58.395, 57.12, 57.375});
  const auto b = model::config::baseline();
  CHECK_FALSE(b.internimage());
  CHECK(b.pixel_order == "bgr");
  CHECK(b.backbone_channels() == std::array<std::int64_t, 3>{512, 1024, 2048});
}

TEST_CASE("layer_scale is null or a number in JSON", "[model][config]") {
  auto c = model::config::tiny_sphereocc();
  c.internimage_layer_scale = 0.5;
  c.internimage_post_norm = false;
  const auto back = model::config::from_json(c.to_json());
  REQUIRE(back.internimage_layer_scale);
  CHECK(*back.internimage_layer_scale == 0.5);
  CHECK_FALSE(back.internimage_post_norm);
  CHECK_THROWS_WITH(model::config::from_json(R"({"internimage_layer_scale": "big"})"),
                    Catch::Contains("internimage_layer_scale"));
  CHECK_THROWS_WITH(model::config::from_json(R"({"pixel_mean": [1, 2]})"), Catch::Contains("pixel_mean"));
}

TEST_CASE("invalid InternImage and preprocessing knobs name themselves", "[model][config]") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto expect = [](model::config c, const char* word) {
    INFO(word);
    CHECK_THROWS_WITH(c.validate(), Catch::Contains(word));
  };
  auto c = model::config::tiny_sphereocc();
  auto t = c;
  t.internimage_groups = {2, 3, 8, 16};
  expect(t, "internimage_groups[1]");
  t = c;
  t.internimage_out_indices = {0, 1, 2};
  expect(t, "internimage_out_indices");
  t = c;
  t.internimage_out_indices = {1, 2, 4};
  expect(t, "internimage_out_indices");
  t = c;
  t.internimage_depths = {1, 1, 2};
  expect(t, "internimage_depths");
  t = c;
  t.internimage_depths = {1, 0, 2, 1};
  expect(t, "internimage_depths");
  t = c;
  t.internimage_channels = 15;
  expect(t, "internimage_channels");
  t = c;
  t.internimage_mlp_ratio = nan;
  expect(t, "internimage_mlp_ratio");
  // Found by network_fuzz: a ratio of 4e300 overflowed the hidden width's
  // conversion to an integer (undefined behaviour) before any check.
  for (double ratio : {4e300, 1e30, 1e-3, -4.0}) {
    t = c;
    t.internimage_mlp_ratio = ratio;
    expect(t, "internimage_mlp_ratio");
  }
  t = c;
  t.internimage_channels = std::int64_t{1} << 40;
  expect(t, "internimage_channels");
  // Found by network_fuzz: a grid level of 2^63 - 1 overflowed the check
  // that it is half of the level before (2 · level, undefined behaviour).
  t = c;
  t.grid_levels[1][0] = std::numeric_limits<std::int64_t>::max();
  expect(t, "grid level 1 must be half of level 0");
  t = c;
  t.internimage_layer_scale = inf;
  expect(t, "internimage_layer_scale");
  t = c;
  t.internimage_offset_scale = nan;
  expect(t, "internimage_offset_scale");
  t = c;
  t.backbone = "vit";
  expect(t, "backbone 'vit'");
  t = c;
  t.pixel_order = "rgba";
  expect(t, "pixel_order");
  t = c;
  t.pixel_std = {1, 0, 1};
  expect(t, "pixel_std");
  t = c;
  t.pixel_mean = {nan, 0, 0};
  expect(t, "pixel_mean");
}
