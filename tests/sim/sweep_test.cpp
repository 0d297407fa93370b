#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <set>

#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/sim/render.hpp"
#include "sphereocc/sim/scene.hpp"
#include "sphereocc/sim/sweep.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;

namespace {
struct agreement {
  std::size_t points = 0, interior = 0, matching = 0;
};

// Projects every LiDAR point with the library's xyz_to_erp and compares its
// label with the class of the pixel it lands on, where that pixel's 3 × 3
// neighbourhood (wrapping in u; rows outside the image excluded) holds one
// class: "away from class boundaries".
agreement project_and_compare(const lidar_sweep& sweep, const rendering& view, const erp_camera& camera) {
  agreement a;
  const auto w = static_cast<std::int64_t>(camera.width), h = static_cast<std::int64_t>(camera.height);
  for (std::size_t p = 0; p < sweep.size(); ++p) {
    const float* q = &sweep.points[4 * p];
    const auto pr = xyz_to_erp(camera, static_cast<double>(q[0]), static_cast<double>(q[1]), static_cast<double>(q[2]));
    ++a.points;
    if (!pr.valid) continue;
    const auto j = static_cast<std::int64_t>(std::floor(pr.u)), i = static_cast<std::int64_t>(std::floor(pr.v));
    if (i < 1 || i + 1 >= h) continue;
    const std::uint8_t cls = view.classes[static_cast<std::size_t>(i * w + j)];
    bool uniform = true;
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        uniform &= view.classes[static_cast<std::size_t>((i + di) * w + (j + dj + w) % w)] == cls;
    if (!uniform) continue;
    ++a.interior;
    a.matching += cls == sweep.labels[p];
  }
  return a;
}
}  // namespace

TEST_CASE("LiDAR points projected with the library land on pixels of their own class (>= 99% away from boundaries)",
          "[sweep]") {
  struct run {
    std::uint64_t seed;
    scene_kind kind;
    erp_camera camera;
  };
  const std::vector<run> runs{
#ifdef NDEBUG
      {1, scene_kind::urban, erp_camera::spheriverse()},      {2, scene_kind::rural, erp_camera::spheriverse()},
      {3, scene_kind::structural, erp_camera{624, 128}},      {4, scene_kind::expressway, erp_camera{624, 128}},
      {5, scene_kind::functional, erp_camera::spheriverse()},
#else
      // Sanitizer builds: one default-size image, one small.
      {1, scene_kind::urban, erp_camera::spheriverse()},
      {3, scene_kind::structural, erp_camera{624, 128}},
#endif
  };
  for (const auto& [seed, kind, camera] : runs) {
    INFO(name_of(kind) << " seed " << seed << " image " << camera.width << "x" << camera.height);
    const synthetic_scene s = generate_scene(seed, kind);
    const raycaster rc(s);
    const rendering view = render_erp(rc, camera);
    const lidar_sweep sweep = simulate_lidar(rc);
    const agreement a = project_and_compare(sweep, view, camera);
    INFO(a.matching << " of " << a.interior << " interior points of " << a.points);
    // Every point is inside the camera's vertical FoV ([-46.7°, 90°] ⊃ [-25°, 15°]).
    CHECK(a.points == sweep.size());
    CHECK(a.interior * 2 > a.points);
    CHECK(a.matching >= a.interior * 99 / 100);
  }
}

TEST_CASE("a sensor and camera moved to the same pose still agree, and the points are in the sensor's frame",
          "[sweep]") {
  const synthetic_scene s = generate_scene(8, scene_kind::urban);
  const raycaster rc(s);
  // 3 m forward, 1 m left, 0.5 m up, turned 30° left and tilted 5°.
  pose3<double> pose = pose3<double>::Identity();
  pose.translate(Eigen::Vector3d(3, 1, 0.5));
  pose.rotate(Eigen::AngleAxisd(0.5235987755982988, Eigen::Vector3d::UnitZ()));
  pose.rotate(Eigen::AngleAxisd(0.08726646259971647, Eigen::Vector3d::UnitY()));
  const erp_camera camera{1248, 256};
  render_options ro;
  ro.scene_from_camera = pose;
  lidar_options lo;
  lo.scene_from_sensor = pose;
  const lidar_sweep sweep = simulate_lidar(rc, lo);
  const agreement a = project_and_compare(sweep, render_erp(rc, camera, ro), camera);
  INFO(a.matching << " of " << a.interior << " interior points of " << a.points);
  CHECK(a.interior * 2 > a.points);
  CHECK(a.matching >= a.interior * 99 / 100);
  // A point maps into the scene by the pose, where the ray from the pose's
  // origin hits (the wrong direction of the pose would miss it).
  const auto directions = lo.pattern.directions();
  for (std::size_t p = 0; p < sweep.size(); p += 499) {
    const float* q = &sweep.points[4 * p];
    const Eigen::Vector3d world = pose * Eigen::Vector3d(q[0], q[1], q[2]);
    const Eigen::Vector3d d = pose.linear() * Eigen::Vector3d(directions[sweep.rays[p]].x, directions[sweep.rays[p]].y,
                                                              directions[sweep.rays[p]].z);
    const ray_hit h = rc.cast({3, 1, 0.5}, {d.x(), d.y(), d.z()}, lo.max_range);
    REQUIRE(h.hit());
    CHECK(h.label == sweep.labels[p]);
    CHECK((world - (Eigen::Vector3d(3, 1, 0.5) + h.distance * d)).norm() <= 1e-5 * h.distance);
  }
  // The identity pose is the default, bit for bit.
  lidar_options identity;
  identity.scene_from_sensor = pose3<double>::Identity();
  CHECK(simulate_lidar(rc, identity).points == simulate_lidar(rc).points);
  lo.scene_from_sensor.translation().x() = std::nan("");
  CHECK_THROWS_WITH(simulate_lidar(rc, lo), Catch::Contains("pose is not finite"));
  ro.scene_from_camera.linear()(0, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(render_erp(rc, camera, ro), Catch::Contains("pose is not finite"));
}

TEST_CASE("simulate_lidar: counts, labels, ranges, intensities, and rays match cast", "[sweep]") {
  const synthetic_scene s = generate_scene(6, scene_kind::urban);
  const raycaster rc(s);
  lidar_options o;
  const lidar_sweep sweep = simulate_lidar(rc, o);
  REQUIRE(sweep.total_rays == 230400);
  CHECK(sweep.size() + sweep.misses == sweep.total_rays);
  CHECK(sweep.points.size() == 4 * sweep.size());
  CHECK(sweep.rays.size() == sweep.size());
  const auto directions = o.pattern.directions();
  for (std::size_t p = 0; p < sweep.size(); ++p) {
    REQUIRE(sweep.labels[p] >= 1);
    REQUIRE(sweep.labels[p] <= 9);
    if (p > 0) REQUIRE(sweep.rays[p] > sweep.rays[p - 1]);
    const float* q = &sweep.points[4 * p];
    const double r = std::sqrt(double{q[0]} * q[0] + double{q[1]} * q[1] + double{q[2]} * q[2]);
    REQUIRE(r <= o.max_range * (1 + 1e-6));
    REQUIRE(q[3] >= 0);
    REQUIRE(q[3] <= 1);
    if (p % 997 == 0) {
      const ray_hit h = rc.cast({0, 0, 0}, directions[sweep.rays[p]], o.max_range);
      CHECK(h.label == sweep.labels[p]);
      CHECK(std::abs(r - h.distance) <= 1e-5 * h.distance);
      CHECK(q[3] == Approx(class_reflectivity(h.label) * std::abs(h.normal.x * directions[sweep.rays[p]].x +
                                                                  h.normal.y * directions[sweep.rays[p]].y +
                                                                  h.normal.z * directions[sweep.rays[p]].z))
                        .epsilon(1e-6));
    }
  }
  // Rays that miss: the upper beams into the open sky.
  CHECK(sweep.misses > 0);
  // A shorter range drops the far points (they become misses), a minimum drops the near ones.
  lidar_options near_only = o;
  near_only.max_range = 10;
  const lidar_sweep short_sweep = simulate_lidar(rc, near_only);
  CHECK(short_sweep.size() < sweep.size());
  CHECK(short_sweep.size() + short_sweep.misses == short_sweep.total_rays);
  for (std::size_t p = 0; p < short_sweep.size(); ++p) {
    const float* q = &short_sweep.points[4 * p];
    REQUIRE(std::sqrt(double{q[0]} * q[0] + double{q[1]} * q[1] + double{q[2]} * q[2]) <= 10 * (1 + 1e-6));
  }
  lidar_options far_only = o;
  far_only.min_range = 10;
  const lidar_sweep far_sweep = simulate_lidar(rc, far_only);
  CHECK(far_sweep.size() + short_sweep.size() >= sweep.size());
  // A small pattern: one beam of 360 columns.
  lidar_options one_beam;
  one_beam.pattern = {1, -10, -10, 1.0};
  const lidar_sweep ring = simulate_lidar(rc, one_beam);
  CHECK(ring.total_rays == 360);
  CHECK(ring.misses == 0);  // every ray 10° down meets the ground within 11 m
  // Invalid settings.
  lidar_options bad = o;
  bad.max_range = 0;
  CHECK_THROWS_WITH(simulate_lidar(rc, bad), Catch::Contains("min_range < max_range"));
  bad.max_range = std::nan("");
  CHECK_THROWS_AS(simulate_lidar(rc, bad), std::invalid_argument);
  bad = o;
  bad.min_range = -1;
  CHECK_THROWS_AS(simulate_lidar(rc, bad), std::invalid_argument);
  bad = o;
  bad.pattern.azimuth_step_deg = 0.7;
  CHECK_THROWS_WITH(simulate_lidar(rc, bad), Catch::Contains("divide 360"));
  CHECK_THROWS_AS(class_reflectivity(0), std::out_of_range);
}

TEST_CASE("every unified class appears in the sweeps and images of the five categories", "[sweep]") {
  std::set<int> in_sweeps, in_images;
  for (const scene_kind k : scene_kinds) {
    const synthetic_scene s = generate_scene(1, k);
    const raycaster rc(s);
    const lidar_sweep sweep = simulate_lidar(rc);
    std::set<int> here(sweep.labels.begin(), sweep.labels.end());
    INFO(name_of(k));
    CHECK(here.size() >= 6);
    in_sweeps.insert(here.begin(), here.end());
    const rendering view = render_erp(rc, erp_camera{624, 128});
    in_images.insert(view.classes.begin(), view.classes.end());
  }
  for (int c = 1; c <= num_unified_classes; ++c) {
    INFO("class " << c << " " << unified_class_by_id(c).name);
    CHECK(in_sweeps.count(c) == 1);
    CHECK(in_images.count(c) == 1);
  }
  CHECK(in_images.count(0) == 1);  // sky
}
