// The complete ground truth (sim/scene_voxels.hpp): the exact overlap tests
// against a fine-grid oracle with a Lipschitz bound, the properties the
// header promises on generated scenes, the one-sweep ground truth inside it,
// and the camera's visibility against rays marched in small steps.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "sphereocc/grid/voxelize.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/sim/scene.hpp"
#include "sphereocc/sim/scene_voxels.hpp"
#include "sphereocc/sim/sweep.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;

namespace {

// The shape's implicit function in its unit space: < 1 strictly inside.
double implicit(const sim::detail::solid& p, double x, double y, double z) {
  const double dx = x - p.cx, dy = y - p.cy;
  const double lx = (p.c * dx + p.s * dy) / p.hx, ly = (-p.s * dx + p.c * dy) / p.hy, lz = (z - p.cz) / p.hz;
  switch (p.kind) {
    case shape::box: return std::max({std::abs(lx), std::abs(ly), std::abs(lz)});
    case shape::cylinder: return std::max(std::hypot(lx, ly), std::abs(lz));
    case shape::ellipsoid: return std::sqrt(lx * lx + ly * ly + lz * lz);
  }
  return 0;
}

// Sanitizer (Debug) builds run a smaller share of each check.
#ifdef NDEBUG
constexpr int share = 1;
#else
constexpr int share = 5;
#endif

synthetic_scene one_primitive(const primitive& p) {
  synthetic_scene s;
  s.ground_z = -100;  // below the grid: no ground layer
  s.primitives.push_back(p);
  return s;
}

}  // namespace

TEST_CASE("overlap tests agree with a fine-grid minimum of the shape's implicit function", "[scene_voxels]") {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> centre(-1.5, 1.5), half(0.05, 1.2), yaw(-3.2, 3.2), unit(0, 1);
  constexpr int n = 24;  // grid points per axis of the voxel, faces included
  int decided = 0, overlapping = 0;
  for (int trial = 0; trial < 3000 / share; ++trial) {
    primitive q;
    q.kind = static_cast<shape>(trial % 3);
    q.label = 1;
    q.centre = {centre(rng), centre(rng), centre(rng)};
    q.half = {half(rng), half(rng), half(rng)};
    if (q.kind == shape::cylinder) q.half.y = q.half.x;  // the scenes' cylinders are circular and upright
    q.yaw = q.kind == shape::cylinder ? 0 : yaw(rng);
    const auto p = sim::detail::solid_of(q);
    const std::array<double, 3> lo{unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5};
    const std::array<double, 3> hi{lo[0] + 0.2 + unit(rng), lo[1] + 0.2 + unit(rng), lo[2] + 0.2 + unit(rng)};
    double best = std::numeric_limits<double>::infinity();
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int c = 0; c < n; ++c)
          best = std::min(best, implicit(p, lo[0] + (hi[0] - lo[0]) * a / (n - 1),
                                         lo[1] + (hi[1] - lo[1]) * b / (n - 1), lo[2] + (hi[2] - lo[2]) * c / (n - 1)));
    // The true minimum lies within half a grid cell's diagonal of a grid point;
    // the implicit function changes by at most 1 / min(half) per metre there.
    const double cell = std::hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / (n - 1) / 2;
    const double slack = cell / std::min({q.half.x, q.half.y, q.half.z});
    INFO("trial " << trial << " shape " << int(q.kind) << " min " << best << " slack " << slack);
    if (best < 1 - 1e-12) {
      CHECK(sim::detail::overlaps(p, lo, hi));
      ++decided, ++overlapping;
    } else if (best - slack > 1) {
      CHECK_FALSE(sim::detail::overlaps(p, lo, hi));
      ++decided;
    }
  }
  CHECK(decided > 2400 / share);
  CHECK(overlapping > 500 / share);
  CHECK(decided - overlapping > 500 / share);
}

TEST_CASE("complete ground truth: every primitive's centre voxel is occupied; threads do not change it",
          "[scene_voxels]") {
  const occupancy_grid grid;
  for (std::size_t kind_index = 0; kind_index < scene_kinds.size(); kind_index += share) {
    const scene_kind kind = scene_kinds[kind_index];
    INFO(name_of(kind));
    const synthetic_scene s = generate_scene(3, kind);
    const auto labels = voxelize_scene(s, grid);
    for (std::size_t p = 0; p < s.primitives.size(); ++p) {
      const auto& c = s.primitives[p].centre;
      if (const auto v = grid.world_to_voxel(c.x, c.y, c.z)) {
        INFO("primitive " << p);
        CHECK(labels[static_cast<std::size_t>(grid.flat_index(*v))] != 0);
      }
    }
    // The ground's top layer (k = 6 for the ground 1.8 m below the sensor) is all occupied.
    for (std::int64_t i = 0; i < 200; i += 7)
      for (std::int64_t j = 0; j < 200; j += 7)
        CHECK(labels[static_cast<std::size_t>(grid.flat_index({i, j, 6}))] != 0);
    thread_pool one(1), three(3);
    CHECK(voxelize_scene(s, grid, {}, one) == labels);
    CHECK(voxelize_scene(s, grid, {}, three) == labels);
  }
}

TEST_CASE("complete ground truth of hand-made scenes: a box, a cylinder, an ellipsoid, the ground", "[scene_voxels]") {
  const voxel_grid<> grid({8, 8, 8}, {{0, 0, 0}, {4, 4, 4}});  // 0.5 m voxels
  // A box covering voxels 2..5 in x, 1..2 in y, 0..3 in z exactly (faces on voxel faces: no spill).
  const auto box = voxelize_scene(one_primitive({shape::box, 2, {2, 1, 1}, {1, 0.5, 1}, 0}), grid);
  for (std::int64_t i = 0; i < 8; ++i)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t k = 0; k < 8; ++k) {
        const bool inside = i >= 2 && i <= 5 && j >= 1 && j <= 2 && k <= 3;
        CHECK(box[static_cast<std::size_t>(grid.flat_index({i, j, k}))] == (inside ? 2 : 0));
      }
  // A pole 2 cm thick between sample points: occupied, labelled by the fallback.
  const auto pole = voxelize_scene(one_primitive({shape::cylinder, 6, {1.26, 1.26, 2}, {0.01, 0.01, 2}, 0}), grid);
  CHECK(std::count(pole.begin(), pole.end(), 6) == 8);
  CHECK(pole[static_cast<std::size_t>(grid.flat_index({2, 2, 3}))] == 6);
  // A ball of radius 0.6 at a voxel corner reaches the 8 voxels around it and no other.
  const auto ball = voxelize_scene(one_primitive({shape::ellipsoid, 5, {2, 2, 2}, {0.6, 0.6, 0.6}, 0}), grid);
  CHECK(std::count(ball.begin(), ball.end(), 5) == 8 + 6 * 4);  // and the 4 face neighbours of each axis side
  // The ground alone: its top layer, labelled by the patches.
  synthetic_scene flat;
  flat.ground_z = 1.2;  // inside layer k = 2 ([1, 1.5])
  flat.ground_label = 8;
  flat.patches.push_back({1, 1, 1, 1, 0, 7});  // road over [0, 2]²
  const auto ground = voxelize_scene(flat, grid);
  for (std::int64_t i = 0; i < 8; ++i)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t k = 0; k < 8; ++k) {
        const auto l = ground[static_cast<std::size_t>(grid.flat_index({i, j, k}))];
        CHECK(l == (k != 2 ? 0 : i < 4 && j < 4 ? 7 : 8));
      }
  flat.ground_z = 1.0;  // on a face: the layer below holds the plane's underside
  const auto face = voxelize_scene(flat, grid);
  CHECK(std::count(face.begin(), face.end(), 0) == 512 - 64);
  CHECK(face[static_cast<std::size_t>(grid.flat_index({7, 7, 1}))] == 8);
  flat.ground_z = 9;  // above the grid: no layer in it
  const auto none = voxelize_scene(flat, grid);
  CHECK(std::count(none.begin(), none.end(), 0) == 512);
}

TEST_CASE("one-sweep ground truth lies inside the complete one, but for points on voxel faces", "[scene_voxels]") {
  const occupancy_grid grid;
  std::size_t sweep_voxels = 0, outside = 0, agree = 0;
  for (std::size_t kind_index = 0; kind_index < scene_kinds.size(); kind_index += share) {
    const scene_kind kind = scene_kinds[kind_index];
    const synthetic_scene s = generate_scene(5, kind);
    const raycaster rc(s);
    const lidar_sweep sweep = simulate_lidar(rc);
    const auto complete = voxelize_scene(s, grid);
    const auto one =
        voxelize(grid, std::span<const float>(sweep.points), 4, std::span<const std::uint8_t>(sweep.labels));
    for (std::size_t v = 0; v < one.labels.size(); ++v)
      if (one.labels[v]) ++sweep_voxels, outside += complete[v] == 0, agree += complete[v] == one.labels[v];
    // Every point in a voxel the complete truth calls empty sits on a face of
    // that voxel, up to the float32 rounding of the point (and so belongs to
    // the occupied neighbour).
    for (std::size_t p = 0; p < sweep.size(); ++p) {
      const float* q = &sweep.points[4 * p];
      const auto v = grid.world_to_voxel(q[0], q[1], q[2]);
      if (!v || complete[static_cast<std::size_t>(grid.flat_index(*v))] != 0) continue;
      const auto c = grid.voxel_centre(*v);
      double face = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) face = std::min(face, 0.25 - std::abs(double{q[a]} - c[static_cast<std::size_t>(a)]));
      INFO(name_of(kind) << " point " << p << " (" << q[0] << ", " << q[1] << ", " << q[2] << ")");
      CHECK(face <= 1e-4);
    }
  }
  INFO(sweep_voxels << " sweep voxels, " << outside << " empty in the complete truth, " << agree << " same label");
  WARN("one-sweep voxels outside the complete truth: " << outside << " of " << sweep_voxels
                                                       << "; same label: " << agree);
  CHECK(outside * 100 < sweep_voxels);
}

TEST_CASE("camera visibility: everything a marched ray passes before its first occupied voxel is seen",
          "[scene_voxels]") {
  const occupancy_grid grid;
  const synthetic_scene s = generate_scene(2, scene_kind::urban);
  const auto labels = voxelize_scene(s, grid);
  const erp_camera camera{624, 128};
  pose3<double> pose = pose3<double>::Identity();
  pose.translate(Eigen::Vector3d(1, -2, 0.3));
  const auto seen = camera_visibility(grid, labels, camera, pose);
  CHECK(std::count(seen.begin(), seen.end(), 1) > 10000);
  // Rays of every 37th pixel, marched in 2 mm steps. A step can jump over
  // the corner of a voxel, so a ray stops being checked at the first step
  // that is in, or within a step of, an occupied voxel; points within 1e-3 m
  // of a face may be counted in either voxel and are not checked.
  const auto occupied_near = [&](double x, double y, double z) {
    for (const double ex : {-0.002, 0.0, 0.002})
      for (const double ey : {-0.002, 0.0, 0.002})
        for (const double ez : {-0.002, 0.0, 0.002})
          if (const auto v = grid.world_to_voxel(x + ex, y + ey, z + ez))
            if (labels[static_cast<std::size_t>(grid.flat_index(*v))] != 0) return true;
    return false;
  };
  std::size_t checked = 0;
  for (std::size_t px = 0; px < 624 * 128; px += 37 * share) {
    const auto r = erp_to_ray(camera, static_cast<double>(px % 624) + 0.5, static_cast<double>(px / 624) + 0.5);
    for (double t = 0; t < 150; t += 0.002) {
      const double x = 1 + t * r.x, y = -2 + t * r.y, z = 0.3 + t * r.z;
      const auto v = grid.world_to_voxel(x, y, z);
      if (!v) break;
      const auto c = grid.voxel_centre(*v);
      const double face = std::min({0.25 - std::abs(x - c[0]), 0.25 - std::abs(y - c[1]), 0.25 - std::abs(z - c[2])});
      if (face > 1e-3) {
        INFO("pixel " << px << " t " << t);
        REQUIRE(seen[static_cast<std::size_t>(grid.flat_index(*v))] == 1);
        ++checked;
      }
      if (occupied_near(x, y, z)) break;
    }
  }
  CHECK(checked > 100000 / share);
  // Behind a wall nothing is seen: a box filling x ∈ [2, 3] in front of the camera.
  const voxel_grid<> small({10, 4, 4}, {{0, -1, -1}, {5, 1, 1}});
  const auto wall = voxelize_scene(one_primitive({shape::box, 4, {2.5, 0, 0}, {0.5, 5, 5}, 0}), small);
  const auto behind = camera_visibility(small, wall, erp_camera{360, 180, -std::numbers::pi / 2, std::numbers::pi / 2});
  for (std::int64_t i = 0; i < 10; ++i)
    for (std::int64_t j = 0; j < 4; ++j)
      for (std::int64_t k = 0; k < 4; ++k)
        CHECK(behind[static_cast<std::size_t>(small.flat_index({i, j, k}))] ==
              (i <= 4 ? 1 : 0));  // i = 4 is the wall's face
}

TEST_CASE("complete ground truth and visibility reject what they cannot use", "[scene_voxels]") {
  const occupancy_grid grid;
  synthetic_scene bad;
  bad.primitives.push_back({shape::box, 12, {0, 0, 0}, {1, 1, 1}, 0});
  CHECK_THROWS_WITH(voxelize_scene(bad, grid), Catch::Contains("label 12"));
  const synthetic_scene s = generate_scene(1, scene_kind::rural);
  CHECK_THROWS_WITH(voxelize_scene(s, grid, {0}), Catch::Contains("samples_per_axis 0"));
  CHECK_THROWS_WITH(voxelize_scene(s, grid, {17}), Catch::Contains("outside [1, 16]"));
  const std::vector<std::uint8_t> short_labels(10, 0);
  CHECK_THROWS_WITH(camera_visibility(grid, short_labels, erp_camera::spheriverse()), Catch::Contains("10 labels"));
  const std::vector<std::uint8_t> labels(static_cast<std::size_t>(grid.size()), 0);
  pose3<double> pose = pose3<double>::Identity();
  pose.translation().y() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(camera_visibility(grid, labels, erp_camera::spheriverse(), pose), Catch::Contains("not finite"));
  CHECK_THROWS_AS(camera_visibility(grid, labels, erp_camera{0, 10}), std::invalid_argument);
  // A camera outside an empty grid sees it along the rays that cross it.
  pose.translation() << 100, 0, 0;
  const auto from_outside = camera_visibility(grid, labels, erp_camera{64, 32}, pose);
  CHECK(std::count(from_outside.begin(), from_outside.end(), 1) > 0);  // the rays towards -x cross it
}
