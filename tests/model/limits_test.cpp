// Memory limits: a configuration declaring absurd sizes is rejected, with the
// estimate named, before anything it sizes is allocated.
#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <vector>

#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/model/sphereocc.hpp"

using namespace sphereocc;

namespace {

// A weights file with no tensors: any build that got past the limit would
// fail on the first missing weight instead.
rt::weight_store empty_weights() {
  const auto bytes = io::serialize_safetensors({}, {});
  return rt::weight_store(io::parse_safetensors(std::vector<std::byte>(bytes), "empty.safetensors"));
}

}  // namespace

TEST_CASE("configurations declaring absurd sizes are rejected before they are built", "[model][limits]") {
  auto huge_image = model::config::baseline();
  huge_image.image_width = 1 << 20;
  huge_image.image_height = 1024;  // 10^9 pixels
  auto huge_grid = model::config::baseline();
  huge_grid.grid_levels = {{1000000, 1000000, 1000000}, {500000, 500000, 500000}, {250000, 250000, 250000}};
  // Found by network_fuzz: a count that sizes only a weight (the camera
  // embeddings) overflowed the shape of that weight.
  auto many_cameras = model::config::tiny();
  many_cameras.num_cams = std::numeric_limits<std::int64_t>::max();
  for (const auto* c : {&huge_image, &huge_grid, &many_cameras}) {
    REQUIRE_NOTHROW(c->validate());
    CHECK(c->estimated_bytes() > static_cast<double>(model::options::default_max_bytes));
    auto weights = empty_weights();
    CHECK_THROWS_AS(model::network(*c, weights), model::model_error);
    CHECK_THROWS_WITH(model::network(*c, weights), Catch::Contains("GiB, more than the limit"));
  }
  // 10^5 classes cannot be labelled in uint8: invalid before any estimate.
  auto many_classes = model::config::baseline();
  many_classes.num_classes = 100000;
  CHECK_THROWS_WITH(many_classes.validate(), Catch::Contains("num_classes must be at most 255"));
  auto weights_of_many = empty_weights();
  CHECK_THROWS_AS(model::network(many_classes, weights_of_many), model::config_error);
  // The paper's configuration fits the default; the limit is the caller's to set.
  CHECK(model::config::baseline().estimated_bytes() < static_cast<double>(model::options::default_max_bytes));
  auto weights = empty_weights();
  CHECK_THROWS_WITH(model::network(model::config::tiny(), weights, {.max_bytes = 1000}),
                    Catch::Contains("more than the limit"));
  // Under the limit the build proceeds (and here fails on the missing weights).
  CHECK_THROWS_AS(model::network(model::config::tiny(), weights), rt::weights_error);
}

TEST_CASE("the executor checks its plan against the limit before it allocates", "[runtime][limits]") {
  rt::graph g;
  const auto x = g.input("x", rt::dtype::f32, {1 << 20, 1 << 12});  // 16 GiB of input
  g.output(g.relu(g.relu(x, "a"), "b"), "y");
  CHECK_THROWS_AS(rt::executor(g, default_pool(), std::uint64_t{1} << 30), std::length_error);
  CHECK_THROWS_WITH(rt::executor(g, default_pool(), std::uint64_t{1} << 30), Catch::Contains("more than the limit"));
}

TEST_CASE("configurations with negative or zero sizes are invalid", "[model][limits]") {
  auto negative = model::config::tiny();
  negative.embed_dims = {-16, 32, 64};
  CHECK_THROWS_AS(negative.validate(), model::config_error);
  auto zero_grid = model::config::tiny();
  zero_grid.grid_levels = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  CHECK_THROWS_WITH(zero_grid.validate(), Catch::Contains("grid levels must be positive"));
  auto fpn = model::config::tiny();
  fpn.fpn_channels = -64;
  CHECK_THROWS_WITH(fpn.validate(), Catch::Contains("channel counts must be positive"));
}
