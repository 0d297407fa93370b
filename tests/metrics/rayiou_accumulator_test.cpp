#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rayiou_check.hpp"
#include "sphereocc/metrics/rayiou_accumulator.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

TEST_CASE("lidar_rays are SparseOcc's generate_lidar_rays", "[metrics][oracle]") {
  auto r = test::run_python_oracle("tools/metrics_rayiou.py", "--case rays");
  const auto want = r["rays"].as<float>();
  const auto& rays = lidar_rays();
  REQUIRE(rays.size() == lidar_ray_count);
  REQUIRE(want.size() == 3 * rays.size());
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < rays.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a) wrong += rays[i][a] != want[3 * i + a];
  CHECK(wrong == 0);
  // Pitch −45° first, the last pitch at or above 0.21 rad; azimuth 0° on +x.
  CHECK(rays[0][2] == Approx(-std::sqrt(0.5)));
  CHECK(std::asin(rays.back()[2]) >= 0.2099);
  CHECK(rays[90][1] == Approx(std::sqrt(0.5)).epsilon(1e-6));
}

TEST_CASE("a single wall at a known depth", "[metrics][oracle]") {
  auto r = test::run_python_oracle("tools/metrics_rayiou.py", "--case wall --seed 3");
  const voxel_grid<> grid = grid_of(r);
  const auto wall = static_cast<int>(r["wall_index"].as<std::int64_t>()[0]);
  const origin_list o = origins_of(r["origins0"]);
  const auto gt = r["gt0"].as<std::uint8_t>();
  const std::size_t n = lidar_ray_count;
  std::vector<ray_hit> g(n);
  const std::uint8_t* volumes[1] = {gt.data()};
  const std::span<ray_hit> hits[1] = {g};
  cast_rays(ray_grid(grid), volumes, 17, o, lidar_rays(), hits);
  // A ray that reaches the wall's plane inside the grid stops in the wall
  // voxel it enters and reports the distance at which it leaves that voxel:
  // through the far x face, or a y or z face first.
  const double s = 0.4, entry_x = grid.range().min[0] + wall * s;
  std::size_t on_wall = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (g[i].label == 17) continue;
    REQUIRE(int(g[i].label) == 0);
    ++on_wall;
    const auto& d = lidar_rays()[i];
    const double t_in = (entry_x - o[0][0]) / d[0];
    double t_out = (entry_x + s - o[0][0]) / d[0];
    bool on_an_edge = false;  // entering through an edge of the voxel: either neighbour
    for (int a = 1; a < 3; ++a) {
      const double at = (o[0][a] + t_in * d[a] - grid.range().min[a]) / s;
      on_an_edge |= std::abs(at - std::round(at)) < 1e-6;
      const double face = grid.range().min[a] + (std::floor(at) + (d[a] > 0 ? 1 : 0)) * s;
      if (d[a] != 0) t_out = std::min(t_out, (face - o[0][a]) / d[a]);
    }
    INFO("ray " << i << " enters the wall at " << t_in);
    if (!on_an_edge) CHECK(g[i].depth == Approx(t_out).epsilon(1e-5));
  }
  CHECK(on_wall > 1000);
  check_result(r);
}

TEST_CASE("RayIoU matches the numpy re-implementation of SparseOcc", "[metrics][oracle]") {
  SECTION("random volumes with label 255, 1 to 8 origins, a small Occ3D-sized grid") {
    check_case("--case random --seed 5 --frames 4 --extents 60 50 16");
  }
  SECTION("origins outside the grid, beyond the step limit, at a corner, at 1e30") {
    check_case("--case far --seed 6 --extents 20 20 16");
  }
  SECTION("the surroundocc protocol on docs/spec.md §3's grid") {
    check_case("--case random --seed 7 --frames 2 --protocol surroundocc --grid surroundocc --extents 200 200 16");
  }
}

TEST_CASE("rayiou_accumulator rejects hostile frames and stays unchanged", "[metrics]") {
  const voxel_grid<> grid({10, 10, 4}, {{-2, -2, -0.8}, {2, 2, 0.8}});
  rayiou_accumulator acc(occ3d_protocol(), grid);
  std::vector<std::uint8_t> gt(400, 17), pred(400, 17);
  gt[0] = 3;  // voxel (0, 0, 0): the hit of rays that never enter the grid
  const std::vector<std::array<double, 3>> origin{{0.1, 0.1, 0.1}};
  acc.add({gt, pred, origin});
  const rayiou_counts before = acc.counts();
  CHECK(before.origins == 1);

  auto rejects = [&](std::span<const std::uint8_t> g, std::span<const std::uint8_t> p,
                     std::vector<std::array<double, 3>> o, const std::string& message) {
    CHECK_THROWS_WITH(acc.add({g, p, o}), Catch::Contains(message));
    CHECK(acc.counts() == before);
  };
  std::vector<std::uint8_t> bad = gt;
  bad[(3 * 10 + 4) * 4 + 2] = 18;
  rejects(bad, pred, origin, "ground truth voxel (3, 4, 2) has label 18");
  bad[(3 * 10 + 4) * 4 + 2] = 254;
  rejects(gt, bad, origin, "prediction voxel (3, 4, 2) has label 254");
  rejects(std::vector<std::uint8_t>(399, 17), pred, origin, "ground truth has 399 voxels");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  rejects(gt, pred, {{0, 0, 0}, {0, nan, 0}}, "NaN");

  // Label 255 is opaque and counts in no class; no origins: a frame without rays.
  std::vector<std::uint8_t> ignore(400, 255);
  acc.add({ignore, pred, {}});
  CHECK(acc.frames() == 2);
  CHECK(acc.counts().origins == 1);
  rayiou_accumulator opaque(occ3d_protocol(), grid);
  opaque.add({ignore, pred, origin});
  CHECK(opaque.counts().evaluated_rays == lidar_ray_count);  // every GT hit is 255
  CHECK(opaque.counts().gt == std::vector<std::uint64_t>(18, 0));
  CHECK(opaque.counts().pred[17] == lidar_ray_count);  // the prediction misses everything
  CHECK(std::isnan(opaque.figures().rayiou));          // no class is present

  // Origins at ±Inf and 1e300 never enter: voxel (0, 0, 0)'s label at −1 voxel.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<ray_hit> hits(3 * lidar_ray_count);
  const std::uint8_t* volumes[1] = {gt.data()};
  const std::span<ray_hit> out[1] = {hits};
  const std::vector<std::array<double, 3>> far{{inf, 0, 0}, {0, -inf, 0}, {0, 0, 1e300}};
  cast_rays(ray_grid(grid), volumes, 17, far, lidar_rays(), out);
  for (const auto& h : hits) CHECK(h == ray_hit{3, -0.4f});

  // Grids whose voxels are not cubes, protocols and merges that do not fit.
  CHECK_THROWS_WITH(rayiou_accumulator(occ3d_protocol(), voxel_grid<>({10, 10, 4}, {{-2, -2, -1}, {2, 2, 1}})),
                    Catch::Contains("cubic voxels"));
  protocol_spec too_many = surroundocc_protocol(9);
  too_many.num_labels = 255;  // label 255 would be a class
  CHECK_THROWS_AS(rayiou_accumulator(too_many, grid), std::invalid_argument);
  rayiou_accumulator other(surroundocc_protocol(9), grid);
  CHECK_THROWS_AS(acc.merge(other), std::invalid_argument);
  rayiou_accumulator smaller(occ3d_protocol(), voxel_grid<>({5, 10, 4}, {{-2, -2, -0.8}, {0, 2, 0.8}}));
  CHECK_THROWS_AS(acc.merge(smaller), std::invalid_argument);
  CHECK(acc.frames() == 2);
}
