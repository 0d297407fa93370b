// viz/gate_map.hpp: binning against the numpy oracle, bins on the documented pixels.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/viz/gate_map.hpp"
#include "support.hpp"
#include "support/python_oracle.hpp"

namespace viz = sphereocc::viz;
using sphereocc::rgb8;
using sphereocc::voxel_grid;
using sphereocc::test::require_invalid;

namespace {
constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

template <class T>
void put(std::ostringstream& os, const char* flag, const std::array<T, 3>& v) {
  os << ' ' << flag;
  for (const T d : v) os << ' ' << d;
}

// Bins whose mean is its own index r·A + a, so every bin has its own colour
// under the scale [0, A·R − 1].
viz::gate_bins indexed_bins(std::int64_t a_n, std::int64_t r_n, double max_range) {
  viz::gate_bins b{a_n, r_n, max_range};
  for (std::int64_t i = 0; i < a_n * r_n; ++i) b.mean.push_back(static_cast<double>(i)), b.columns.push_back(1);
  return b;
}
rgb8 indexed_colour(const viz::gate_bins& b, std::int64_t a, std::int64_t r) {
  return viz::colour_map(static_cast<double>(r * b.azimuth_bins + a) /
                         static_cast<double>(b.azimuth_bins * b.range_bins - 1));
}
}  // namespace

TEST_CASE("bin_gate matches the numpy oracle on random volumes with NaN, Inf and dead columns") {
  struct oracle_case {
    std::array<std::int64_t, 3> extents;
    sphereocc::grid_range range;
    viz::gate_binning binning;
  };
  const std::vector<oracle_case> cases{
      {{200, 200, 16}, sphereocc::surroundocc_range, {}},                                   // the output grid, defaults
      {{50, 50, 4}, sphereocc::surroundocc_range, {.azimuth_bins = 36, .range_bins = 25}},  // level 1
      {{30, 20, 3},
       {{-5, -12, -1}, {25, 8, 2}},
       {.azimuth_bins = 16, .range_bins = 8, .max_range = 20}},  // off-centre, some beyond
      {{7, 9, 1}, {{-3.5, -4.5, 0}, {3.5, 4.5, 1}}, {.azimuth_bins = 1, .range_bins = 1}},
      {{24, 18, 5},
       {{-12, -9, -2}, {12, 9, 3}},  // the model's query order [z][y][x]
       {.azimuth_bins = 24, .range_bins = 6, .max_range = 0, .order = sphereocc::voxel_order::query}},
  };
  int seed = 100;
  for (const auto& c : cases) {
    ++seed;
    const voxel_grid<> grid(c.extents, c.range);
    std::ostringstream os;
    os.precision(17);
    os << "--seed " << seed;
    put(os, "--extents", c.extents);
    put(os, "--lo", c.range.min);
    put(os, "--hi", c.range.max);
    os << " --azimuth-bins " << c.binning.azimuth_bins << " --range-bins " << c.binning.range_bins << " --max-range "
       << c.binning.max_range << " --order " << (c.binning.order == sphereocc::voxel_order::dense ? "dense" : "query");
    const std::string args = os.str();
    INFO("tools/viz_oracle.py " << args);
    const auto oracle = sphereocc::test::run_python_oracle("tools/viz_oracle.py", args);
    const auto gate = oracle.at("gate").as<float>();
    const auto mean = oracle.at("mean").as<double>();
    const auto columns = oracle.at("columns").as<std::int64_t>();
    const auto counts = oracle.at("counts").as<std::int64_t>();
    const auto bins = viz::bin_gate(gate, grid, c.binning);
    CHECK(bins.columns == columns);
    CHECK(bins.non_finite == counts[0]);
    CHECK(bins.beyond == counts[1]);
    CHECK(counts[0] > 0);
    REQUIRE(bins.mean.size() == mean.size());
    std::int64_t wrong = 0, filled = 0;
    for (std::size_t b = 0; b < mean.size(); ++b) {
      filled += !std::isnan(mean[b]);
      if (std::isnan(mean[b]) ? !std::isnan(bins.mean[b])
                              : !(std::abs(bins.mean[b] - mean[b]) <= 1e-12 * std::max(1.0, std::abs(mean[b]))))
        ++wrong;
    }
    CHECK(wrong == 0);
    CHECK(filled > 0);
  }
}

TEST_CASE("bin_gate: the documented conventions on hand-made volumes") {
  // 4 × 4 × 2 voxels of 1 m around the ego: column centres at ±0.5, ±1.5.
  const voxel_grid<> grid({4, 4, 2}, {{-2, -2, 0}, {2, 2, 2}});
  std::vector<float> g(32, std::numeric_limits<float>::quiet_NaN());
  const auto set = [&](std::int64_t i, std::int64_t j, float lo, float hi) {
    g[static_cast<std::size_t>(grid.flat_index({i, j, 0}))] = lo;
    g[static_cast<std::size_t>(grid.flat_index({i, j, 1}))] = hi;
  };
  set(3, 2, 1, 3);                                       // (1.5, 0.5): θ = 18.4°, ρ = 1.58 m; mean over height 2
  set(2, 3, 5, 7);                                       // (0.5, 1.5): θ = 71.6°, same ρ; 6
  set(0, 1, 4, std::numeric_limits<float>::infinity());  // (-1.5, -0.5): θ = -161.6°; only the finite 4 counts
  const auto bins = viz::bin_gate(g, grid, {.azimuth_bins = 4, .range_bins = 2, .max_range = 2});
  // Azimuth bins of 90° from -180°: [0, 90) is bin 2; range bins of 1 m: 1.58 m is bin 1.
  CHECK(bins.columns == std::vector<std::int64_t>{0, 0, 0, 0, 1, 0, 2, 0});
  CHECK(bins.mean[6] == 4.0);  // (2 + 6) / 2: the mean of the columns' means
  CHECK(bins.mean[4] == 4.0);  // the -161.6° column: bin 0
  CHECK(std::isnan(bins.mean[0]));
  CHECK(bins.non_finite == 32 - 6 + 1);
  CHECK(bins.beyond == 0);
  // max_range 0 picks the farthest corner, hypot(2, 2).
  CHECK(viz::bin_gate(g, grid).max_range == std::hypot(2.0, 2.0));
  // Columns at ρ ≥ max_range are left out and counted.
  const auto near = viz::bin_gate(g, grid, {.azimuth_bins = 4, .range_bins = 2, .max_range = 1.5});
  CHECK(near.beyond == 3);
  CHECK(near.columns == std::vector<std::int64_t>(8, 0));
  // θ = π (a column centre on the -x axis, y = 0) falls in bin 0, as θ = -π.
  const voxel_grid<> line({2, 1, 1}, {{-2, -0.5, 0}, {0, 0.5, 1}});  // centres (-1.5, 0), (-0.5, 0)
  const std::vector<float> two{1, 2};
  const auto seam = viz::bin_gate(two, line, {.azimuth_bins = 8, .range_bins = 1, .max_range = 2});
  CHECK(seam.columns[0] == 2);
}

TEST_CASE("the rectangular heat map puts bin (a, r) at columns a·p, rows (R - 1 - r)·p") {
  const auto bins = indexed_bins(6, 3, 10);
  const auto map = viz::gate_heatmap(bins, {.bin_pixels = 4});
  REQUIRE(map.width() == 24);
  REQUIRE(map.height() == 12);
  for (std::int64_t r = 0; r < 3; ++r)
    for (std::int64_t a = 0; a < 6; ++a)
      for (std::int64_t y = 0; y < 4; ++y)
        for (std::int64_t x = 0; x < 4; ++x) CHECK(map.at(a * 4 + x, (2 - r) * 4 + y) == indexed_colour(bins, a, r));
}

TEST_CASE("the polar heat map reads like the BEV: ahead up, left to the left") {
  const std::int64_t a_n = 8, r_n = 4, p = 5, radius = r_n * p;
  const auto bins = indexed_bins(a_n, r_n, 40);
  const auto map = viz::gate_heatmap(bins, {.layout = viz::gate_layout::polar, .bin_pixels = p});
  REQUIRE(map.width() == 2 * radius);
  REQUIRE(map.height() == 2 * radius);
  // Bins of 45° from -180°. Pixels half a pixel off each axis, on the side
  // that puts θ just past the axis's angle: ahead (0°+) bin 4, left (90°+)
  // bin 6, right (-90°+) bin 2, behind (-180°+) bin 0 and (180°-) bin 7.
  for (std::int64_t r = 0; r < r_n; ++r) {
    const std::int64_t d = r * p + p / 2;  // pixels from the centre, inside range bin r
    INFO("range bin " << r);
    CHECK(map.at(radius - 1, radius - 1 - d) == indexed_colour(bins, 4, r));  // up, a hair left
    CHECK(map.at(radius - 1 - d, radius) == indexed_colour(bins, 6, r));      // left, a hair behind
    CHECK(map.at(radius + d, radius - 1) == indexed_colour(bins, 2, r));      // right, a hair ahead
    CHECK(map.at(radius, radius + d) == indexed_colour(bins, 0, r));          // behind, a hair right
    CHECK(map.at(radius - 1, radius + d) == indexed_colour(bins, 7, r));      // behind, a hair left
  }
  CHECK(map.at(0, 0) == viz::colours::background);  // outside the disc
  CHECK(map.at(2 * radius - 1, 2 * radius - 1) == viz::colours::background);
}

TEST_CASE("colour scale: extremes of the bins unless given; empty bins neutral; one value mid-ramp") {
  auto bins = indexed_bins(2, 1, 5);
  bins.mean = {not_a_number, 3.0};
  bins.columns = {0, 4};
  const auto map = viz::gate_heatmap(bins, {.bin_pixels = 1});
  CHECK(map.at(0, 0) == viz::colours::no_data);
  CHECK(map.at(1, 0) == viz::colour_map(0.5));  // max = min
  CHECK(viz::gate_scale(bins) == std::pair{3.0, 3.0});
  const auto fixed = viz::gate_heatmap(bins, {.bin_pixels = 1, .min = 1.0, .max = 4.0});
  CHECK(fixed.at(1, 0) == viz::colour_map(2.0 / 3.0));
  // Every bin empty: the whole map neutral, the scale NaN, the figure still drawn.
  bins.mean = {not_a_number, not_a_number};
  bins.columns = {0, 0};
  const auto [lo, hi] = viz::gate_scale(bins);
  CHECK(std::isnan(lo));
  CHECK(std::isnan(hi));
  CHECK(viz::gate_heatmap(bins, {.bin_pixels = 1}).at(1, 0) == viz::colours::no_data);
  CHECK(viz::gate_map(bins).width() > 0);
}

TEST_CASE("the gate map figure holds the heat map, its axis labels and the colour bar") {
  const auto bins = indexed_bins(36, 10, 70.7);
  for (const auto layout : {viz::gate_layout::rectangular, viz::gate_layout::polar}) {
    const viz::gate_map_options options{.layout = layout, .bin_pixels = 4};
    const auto fig = viz::gate_map(bins, options);
    const auto map = viz::gate_heatmap(bins, options);
    const auto at = sphereocc::test::find_in(fig, map);
    INFO("layout " << static_cast<int>(layout));
    REQUIRE(at.first >= 0);
    const auto bar = sphereocc::test::find_in(fig, viz::colour_bar(map.height(), 0, 359));
    CHECK(bar.first > at.first + map.width());
    CHECK(bar.second == at.second);
    CHECK(sphereocc::test::find_in(fig, viz::text_canvas(options.title)).second == 8);
    if (layout == viz::gate_layout::rectangular) {
      CHECK(sphereocc::test::find_in(fig, viz::text_canvas("range (m)")).first == 8);
      CHECK(sphereocc::test::find_in(fig, viz::text_canvas("azimuth (deg): 0 ahead (+x), 90 left (+y)")).second >
            at.second + map.height());
      const auto zero = sphereocc::test::find_in(fig, viz::text_canvas("0"));
      CHECK(zero.first >= 0);
    } else {
      CHECK(sphereocc::test::find_in(
                fig, viz::text_canvas("up: +x (ahead), left: +y; radius 0 .. 70.7 m; azimuth 0 = up, 90 = left"))
                .second > at.second + map.height());
    }
  }
}

TEST_CASE("bad gate input is rejected with a clear message") {
  const voxel_grid<> grid({4, 4, 2}, {{-2, -2, 0}, {2, 2, 2}});
  const std::vector<float> g(32, 1.0f), short_g(31, 1.0f);
  require_invalid([&] { viz::bin_gate(short_g, grid); }, "31 values for a grid of 4 x 4 x 2 = 32 voxels");
  require_invalid([&] { viz::bin_gate(g, grid, {.azimuth_bins = 0}); }, "bin count 0");
  require_invalid([&] { viz::bin_gate(g, grid, {.range_bins = 5000}); }, "bin count 5000");
  require_invalid([&] { viz::bin_gate(g, grid, {.max_range = -1}); }, "max_range");
  require_invalid([&] { viz::bin_gate(g, grid, {.max_range = not_a_number}); }, "max_range");
  auto bins = viz::bin_gate(g, grid);
  require_invalid([&] { viz::gate_heatmap(bins, {.bin_pixels = 0}); }, "bin_pixels 0");
  require_invalid([&] { viz::gate_heatmap(bins, {.bin_pixels = 1000}); }, "bin_pixels 1000");
  bins.mean.pop_back();
  require_invalid([&] { viz::gate_heatmap(bins); }, "malformed");
  require_invalid([&] { viz::gate_map(viz::gate_bins{}); }, "malformed");
}
