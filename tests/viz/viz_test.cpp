// The umbrella header: the examples of docs/viz.md, end to end, written as
// PNG and read back.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "io/io_test_support.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/viz.hpp"

namespace viz = sphereocc::viz;

TEST_CASE("every picture of docs/viz.md is drawn from one small scene and reads back as written") {
  sphereocc::test::scratch_dir dir;
  // A ring of labelled points around the sensor, 1 m above the ground.
  std::vector<float> points;
  std::vector<std::uint8_t> labels;
  for (int a = 0; a < 360; ++a) {
    const double th = a * 3.141592653589793 / 180;
    points.insert(points.end(),
                  {static_cast<float>(12 * std::cos(th)), static_cast<float>(12 * std::sin(th)), -1.0f, 0.5f});
    labels.push_back(static_cast<std::uint8_t>(1 + a % 9));
  }
  const sphereocc::erp_camera camera{720, 256};
  const auto overlay = viz::overlay_points(viz::canvas(camera.width, camera.height, {90, 90, 90}), camera, points, 4,
                                           labels, {.radius = 1, .depth_shade = true, .fade = 0.5});
  CHECK(overlay.drawn == 360);

  const sphereocc::voxel_grid<> grid({40, 40, 8}, {{-20, -20, -2}, {20, 20, 2}});
  std::vector<std::uint8_t> gt(static_cast<std::size_t>(grid.size()), 0), prediction = gt;
  for (std::size_t p = 0; p < labels.size(); ++p) {
    const auto v = grid.world_to_voxel(points[4 * p], points[4 * p + 1], points[4 * p + 2]);
    REQUIRE(v);
    gt[static_cast<std::size_t>(grid.flat_index(*v))] = labels[p];
    prediction[static_cast<std::size_t>(grid.flat_index(*v))] = p % 4 ? labels[p] : 5;
  }
  const viz::bev_panel panels[] = {{gt, "ground truth"}, {prediction, "prediction"}};
  std::vector<float> gate(static_cast<std::size_t>(grid.size()));
  grid.for_each_voxel([&](sphereocc::voxel_index v) {
    const auto c = grid.voxel_centre(v);
    gate[static_cast<std::size_t>(grid.flat_index(v))] = static_cast<float>(std::hypot(c[0], c[1]));
  });
  const auto bins = viz::bin_gate(gate, grid, {.azimuth_bins = 36, .range_bins = 10});

  const std::vector<std::pair<std::string, viz::canvas>> pictures{
      {"overlay", overlay.image},
      {"bev", viz::bev_figure(std::span(panels, 1), grid)},
      {"compare", viz::bev_figure(panels, grid, {.view = {.scale = 2}, .agreement = true})},
      {"gate", viz::gate_map(bins)},
      {"gate_polar", viz::gate_map(bins, {.layout = viz::gate_layout::polar})},
  };
  for (const auto& [name, picture] : pictures) {
    INFO(name);
    viz::write_png(dir / (name + ".png"), picture);
    const auto back = sphereocc::io::read_png(dir / (name + ".png"));
    CHECK(back.width == static_cast<std::size_t>(picture.width()));
    CHECK(back.height == static_cast<std::size_t>(picture.height()));
    CHECK(back.pixels == picture.image().pixels);
  }
  // The gate grows with range: the colour bar's ends are the bins' extremes.
  const auto [lo, hi] = viz::gate_scale(bins);
  CHECK(lo < 3.0);
  CHECK(hi > 25.0);
}
