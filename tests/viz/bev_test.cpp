// viz/bev.hpp: voxels land on the documented BEV pixels in their colours.
#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "io/io_test_support.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/viz/bev.hpp"
#include "support.hpp"

namespace viz = sphereocc::viz;
using sphereocc::rgb8;
using sphereocc::voxel_grid;
using sphereocc::test::find_in;
using sphereocc::test::require_invalid;

namespace {
// 40 (x) × 30 (y) × 8 (z) voxels of 0.5 m over [-10, 10) × [-7.5, 7.5) × [-2, 2).
const voxel_grid<> grid({40, 30, 8}, {{-10, -7.5, -2}, {10, 7.5, 2}});
const viz::bev_options plain{.scale = 3, .height_shade = false, .mark_ego = false};

std::vector<std::uint8_t> empty_volume() { return std::vector<std::uint8_t>(static_cast<std::size_t>(grid.size()), 0); }
std::uint8_t& at(std::vector<std::uint8_t>& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  return v[static_cast<std::size_t>(grid.flat_index({i, j, k}))];
}

// Every pixel of c except the s × s block at (x, y) has colour `rest`; the block has `block`.
void check_single_block(const viz::canvas& c, std::int64_t x, std::int64_t y, std::int64_t s, rgb8 block, rgb8 rest) {
  std::int64_t wrong = 0;
  for (std::int64_t py = 0; py < c.height(); ++py)
    for (std::int64_t px = 0; px < c.width(); ++px) {
      const bool inside = px >= x && px < x + s && py >= y && py < y + s;
      wrong += c.at(px, py) != (inside ? block : rest);
    }
  CHECK(wrong == 0);
}
}  // namespace

TEST_CASE("a single voxel appears at the documented BEV pixel in its class colour") {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const std::int64_t i = rng() % 40, j = rng() % 30, k = rng() % 8;
    const int label = 1 + static_cast<int>(rng() % 9);
    INFO("seed 3, voxel (" << i << ", " << j << ", " << k << ") label " << label);
    auto v = empty_volume();
    at(v, i, j, k) = static_cast<std::uint8_t>(label);
    const auto c = viz::bev(v, grid, plain);
    REQUIRE(c.width() == 30 * 3);
    REQUIRE(c.height() == 40 * 3);
    const auto p = viz::bev_pixel(grid, i, j, 3);
    CHECK(p[0] == (30 - 1 - j) * 3);
    CHECK(p[1] == (40 - 1 - i) * 3);
    check_single_block(c, p[0], p[1], 3, viz::label_colour(label), viz::colours::empty);
  }
}

TEST_CASE("BEV axes: +x ahead is up, +y left is left, the ego at the centre") {
  // Points in the LiDAR frame, voxelised with the grid's own lookup.
  const auto block_of = [](double x, double y) {
    auto v = empty_volume();
    const auto voxel = grid.world_to_voxel(x, y, 0.1);
    REQUIRE(voxel);
    at(v, voxel->i, voxel->j, voxel->k) = 4;
    const auto c = viz::bev(v, grid, {.scale = 1, .height_shade = false, .mark_ego = false});
    return sphereocc::test::box_of(c, viz::colours::empty);
  };
  const auto ahead = block_of(9.0, 0.2), behind = block_of(-9.0, 0.2), left = block_of(0.2, 7.0),
             right = block_of(0.2, -7.0);
  // The ego (0, 0) sits at pixel column 15 (y = 0: 7.5 m / 0.5 m), row 20 (x = 0: 10 m / 0.5 m).
  CHECK(ahead.y0 == 40 - 1 - 38);  // x = 9 m is voxel row i = 38: near the top
  CHECK(behind.y0 == 40 - 1 - 2);  // i = 2: near the bottom
  CHECK(ahead.x0 == 30 - 1 - 15);  // y = 0.2 m is j = 15: just left of the centre line
  CHECK(left.x0 == 30 - 1 - 29);   // y = 7 m: j = 29, the leftmost column
  CHECK(right.x0 == 30 - 1 - 1);   // y = -7 m: j = 1, near the right edge
  CHECK(left.y0 == 40 - 1 - 20);
  CHECK(right.y0 == left.y0);

  // The ego cross: centred on pixel (15·s, 20·s), white, arms of 2 + s.
  const auto c = viz::bev(empty_volume(), grid, {.scale = 2});
  const std::int64_t cx = 30, cy = 40;
  for (std::int64_t d = -4; d <= 4; ++d) {
    CHECK(c.at(cx + d, cy) == viz::colours::unlabelled);
    CHECK(c.at(cx, cy + d) == viz::colours::unlabelled);
  }
  CHECK(c.at(cx + 5, cy) == viz::colours::empty);
  CHECK(c.at(cx + 1, cy + 1) == viz::colours::empty);
  // A grid that does not contain the ego has no cross.
  const voxel_grid<> away({10, 10, 2}, {{5, 5, 0}, {10, 10, 1}});
  const auto far = viz::bev(std::vector<std::uint8_t>(200, 0), away, {.scale = 2});
  CHECK(sphereocc::test::box_of(far, viz::colours::empty).width() == 0);
}

TEST_CASE("a column shows its highest class voxel; ignore only where there is no class") {
  auto v = empty_volume();
  at(v, 5, 5, 0) = 7, at(v, 5, 5, 3) = 255, at(v, 5, 5, 5) = 2;  // 2 on top, ignore below it
  at(v, 6, 6, 1) = 255, at(v, 6, 6, 7) = 255;                    // ignore only
  at(v, 7, 7, 7) = 255, at(v, 7, 7, 2) = 9;                      // ignore above a class: the class
  const auto top = viz::top_view(v, grid);
  CHECK(top.label[5 * 30 + 5] == 2);
  CHECK(top.height[5 * 30 + 5] == 5);
  CHECK(top.label[6 * 30 + 6] == 255);
  CHECK(top.height[6 * 30 + 6] == -1);
  CHECK(top.label[7 * 30 + 7] == 9);
  CHECK(top.height[7 * 30 + 7] == 2);
  CHECK(top.label[0] == 0);
  const auto c = viz::bev(v, grid, plain);
  const auto p = viz::bev_pixel(grid, 6, 6, 3);
  CHECK(c.at(p[0], p[1]) == viz::colours::ignore);

  // Height shading: × (0.55 + 0.45 · k / 7).
  const auto shaded = viz::bev(v, grid, {.scale = 1, .height_shade = true, .mark_ego = false});
  const rgb8 c2 = viz::label_colour(2), c9 = viz::label_colour(9);
  const auto q = viz::bev_pixel(grid, 5, 5, 1), r = viz::bev_pixel(grid, 7, 7, 1);
  const auto f5 = 0.55 + 0.45 * 5 / 7, f2 = 0.55 + 0.45 * 2 / 7;
  CHECK(shaded.at(q[0], q[1]) == rgb8{std::uint8_t(std::lround(f5 * c2.r)), std::uint8_t(std::lround(f5 * c2.g)),
                                      std::uint8_t(std::lround(f5 * c2.b))});
  CHECK(shaded.at(r[0], r[1]) == rgb8{std::uint8_t(std::lround(f2 * c9.r)), std::uint8_t(std::lround(f2 * c9.g)),
                                      std::uint8_t(std::lround(f2 * c9.b))});
}

TEST_CASE("the agreement panel colours each column by how GT and prediction compare") {
  auto gt = empty_volume(), pred = empty_volume();
  at(gt, 1, 1, 2) = 5, at(pred, 1, 1, 4) = 5;    // same class on top (at different heights)
  at(gt, 2, 2, 2) = 5, at(pred, 2, 2, 2) = 4;    // other class
  at(gt, 3, 3, 0) = 1;                           // missed
  at(pred, 4, 4, 0) = 1;                         // spurious
  at(gt, 5, 5, 0) = 255, at(pred, 5, 5, 0) = 3;  // GT ignore: not judged
  at(gt, 6, 6, 0) = 8, at(pred, 6, 6, 0) = 255;  // prediction ignore counts as empty: missed
  const auto c = viz::bev_agreement(gt, pred, grid, plain);
  const auto colour_at = [&](std::int64_t i) {
    const auto p = viz::bev_pixel(grid, i, i, 3);
    return c.at(p[0], p[1]);
  };
  CHECK(colour_at(1) == viz::agreement_colours::same);
  CHECK(colour_at(2) == viz::agreement_colours::other);
  CHECK(colour_at(3) == viz::agreement_colours::missed);
  CHECK(colour_at(4) == viz::agreement_colours::spurious);
  CHECK(colour_at(5) == viz::colours::ignore);
  CHECK(colour_at(6) == viz::agreement_colours::missed);
  CHECK(colour_at(7) == viz::colours::empty);
}

TEST_CASE("the figure holds each titled BEV, the legend asked, the agreement panel and a caption") {
  auto gt = empty_volume(), pred = empty_volume();
  for (std::int64_t i = 0; i < 40; ++i) at(gt, i, 3, 0) = 7, at(pred, i, 4, 0) = 7;
  at(gt, 30, 20, 4) = 2;
  const viz::bev_panel panels[] = {{gt, "ground truth"}, {pred, "prediction"}};
  viz::bev_figure_options options{.view = {.scale = 2}, .legend = {7, 2}, .agreement = true};
  const auto fig = viz::bev_figure(panels, grid, options);
  const auto g = find_in(fig, viz::titled(viz::bev(gt, grid, options.view), "ground truth"));
  const auto p = find_in(fig, viz::titled(viz::bev(pred, grid, options.view), "prediction"));
  const auto a = find_in(fig, viz::titled(viz::bev_agreement(gt, pred, grid, options.view), "agreement"));
  CHECK(g.first == 8);                  // inside the 8-pixel border
  CHECK(p.first == g.first + 71 + 12);  // "ground truth" is wider than the panel
  CHECK(a.first == p.first + 60 + 12);
  CHECK(g.second == p.second);
  const std::vector<int> asked{7, 2};
  CHECK(find_in(fig, viz::class_legend(asked)).first > a.first);
  CHECK(find_in(fig, viz::legend(viz::agreement_colours::legend_entries)).first > a.first);
  const std::vector<int> all(viz::all_classes.begin(), viz::all_classes.end());
  CHECK(find_in(fig, viz::class_legend(all)).first == -1);  // only the classes asked
  CHECK(find_in(fig, viz::text_canvas("up: +x (forward), left: +y; cross: ego; 1 voxel = 0.5 m = 2 px")).first == 8);

  // Without a legend and agreement: the panel and the caption only.
  const viz::bev_panel one[] = {{gt, "ground truth"}};
  const auto single = viz::bev_figure(one, grid, {.view = {.scale = 1}, .legend = {}});
  CHECK(single.width() ==
        8 +
            std::max<std::int64_t>(
                viz::measure_text("ground truth").width,
                viz::measure_text("up: +x (forward), left: +y; cross: ego; 1 voxel = 0.5 m = 1 px").width) +
            8);

  // Written as PNG and read back: identical pixels.
  sphereocc::test::scratch_dir dir;
  viz::write_png(dir / "bev.png", fig);
  const auto back = sphereocc::io::read_png(dir / "bev.png");
  CHECK(back.width == static_cast<std::size_t>(fig.width()));
  CHECK(back.pixels == fig.image().pixels);
}

TEST_CASE("an empty grid is all empty columns; bad input is rejected with a clear message") {
  const auto c = viz::bev(empty_volume(), grid, plain);
  CHECK(sphereocc::test::box_of(c, viz::colours::empty).width() == 0);

  auto v = empty_volume();
  const std::vector<std::uint8_t> short_volume(100);
  require_invalid([&] { viz::bev(short_volume, grid); }, "100 labels for a grid of 40 x 30 x 8 = 9600 voxels");
  at(v, 2, 3, 4) = 10;
  require_invalid([&] { viz::bev(v, grid); }, "label 10 at dense index " + std::to_string(grid.flat_index({2, 3, 4})));
  require_invalid([&] { viz::bev(empty_volume(), grid, {.scale = 0}); }, "scale 0");
  require_invalid([&] { viz::bev(empty_volume(), grid, {.scale = 1000}); }, "scale 1000");
  require_invalid([&] { viz::bev_agreement(empty_volume(), short_volume, grid); }, "100 labels");
  require_invalid([&] { viz::bev_figure({}, grid); }, "no panels");
  const auto e = empty_volume();
  const viz::bev_panel one[] = {{e, "gt"}};
  require_invalid([&] { viz::bev_figure(one, grid, {.agreement = true}); }, "exactly two panels");
  require_invalid([&] { viz::bev_figure(one, grid, {.legend = {3, 77}}); }, "label 77");
}
