#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "oracle.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/sim/scene.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;

namespace {
using test::ambiguous;
using test::ld;
using test::oracle;
using test::oracle_hit;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double nan_d = std::numeric_limits<double>::quiet_NaN();

#ifdef NDEBUG
constexpr int rays_per_case = 20000;
#else
constexpr int rays_per_case = 2000;  // sanitizer builds
#endif

// Distances agree with the long-double oracle to this relative error; rays
// whose hit the oracle finds within `ambiguous` (relative) of an edge, a
// tangency or a second surface are compared only in distance.
constexpr double distance_rel_error = 1e-12;  // measured worst: 3.4e-14 (docs/sim.md)

xyz<double> random_direction(rng& r) {
  for (;;) {
    const double x = r.uniform(-1, 1), y = r.uniform(-1, 1), z = r.uniform(-1, 1);
    const double q = x * x + y * y + z * z;
    if (q > 1e-6 && q <= 1) return {x, y, z};
  }
}

void compare_with_oracle(const synthetic_scene& s, const raycaster& rc, const xyz<double>& origin,
                         const xyz<double>& dir, int& compared, int& ambiguous_rays) {
  const ray_hit h = rc.cast(origin, dir);
  const oracle_hit o = oracle(s, origin, dir);
  INFO("origin (" << origin.x << ", " << origin.y << ", " << origin.z << ") direction (" << dir.x << ", " << dir.y
                  << ", " << dir.z << ")");
  if (o.primitive == -2) {
    CHECK_FALSE(h.hit());
    return;
  }
  REQUIRE(h.hit());
  CHECK(std::abs(h.distance - static_cast<double>(o.t)) <=
        distance_rel_error * std::max(1.0, static_cast<double>(o.t)));
  if (o.margin < ambiguous) {
    ++ambiguous_rays;
    return;
  }
  ++compared;
  CHECK(h.primitive == std::max(o.primitive, -1));
  const std::uint8_t label =
      o.primitive >= 0
          ? s.primitives[static_cast<std::size_t>(o.primitive)].label
          : s.ground_label_at(
                origin.x + static_cast<double>(o.t) * dir.x / std::sqrt(dir.x * dir.x + dir.y * dir.y + dir.z * dir.z),
                origin.y + static_cast<double>(o.t) * dir.y / std::sqrt(dir.x * dir.x + dir.y * dir.y + dir.z * dir.z));
  CHECK(h.label == label);
  const double dot = h.normal.x * static_cast<double>(o.n[0]) + h.normal.y * static_cast<double>(o.n[1]) +
                     h.normal.z * static_cast<double>(o.n[2]);
  CHECK(dot >= 1 - 1e-9);
}
}  // namespace

TEST_CASE("raycast matches a brute-force long-double oracle on random rays", "[raycast]") {
  for (const scene_kind k : scene_kinds) {
    const std::uint64_t seed = 11 + static_cast<std::uint64_t>(k);
    INFO(name_of(k) << " seed " << seed);
    const synthetic_scene s = generate_scene(seed, k);
    const raycaster rc(s);
    rng r(seed);
    int compared = 0, ambiguous_rays = 0;
    // From the sensor, and from random points of the scene's box above the
    // ground: inside objects and in free space.
    for (int i = 0; i < rays_per_case; ++i)
      compare_with_oracle(s, rc, {0, 0, 0}, random_direction(r), compared, ambiguous_rays);
    // Origins inside objects apart: rays down from inside an object standing
    // on the ground leave through its bottom face, which is the ground plane,
    // a near tie every time.
    int inside_compared = 0, inside_ambiguous = 0;
    for (int i = 0; i < rays_per_case; ++i) {
      const xyz<double> origin{r.uniform(-45, 45), r.uniform(-45, 45), r.uniform(s.ground_z + 1e-3, 8)};
      const bool in = std::any_of(s.primitives.begin(), s.primitives.end(),
                                  [&](const primitive& p) { return test::inside(p, origin.x, origin.y, origin.z); });
      compare_with_oracle(s, rc, origin, random_direction(r), in ? inside_compared : compared,
                          in ? inside_ambiguous : ambiguous_rays);
    }
    CHECK(ambiguous_rays * 100 < compared);
    CHECK(inside_compared * 2 > inside_ambiguous);
    if (k == scene_kind::urban) CHECK(inside_compared * 100 > rays_per_case);  // buildings hold over 1% of origins
    // Below the ground, where rays up meet the ground and the bottoms of the
    // objects standing on it at once: near ties, so mostly distances compared.
    int below_compared = 0, below_ambiguous = 0;
    for (int i = 0; i < rays_per_case / 4; ++i) {
      const xyz<double> origin{r.uniform(-45, 45), r.uniform(-45, 45), r.uniform(s.ground_z - 1, s.ground_z - 1e-3)};
      compare_with_oracle(s, rc, origin, random_direction(r), below_compared, below_ambiguous);
    }
  }
}

TEST_CASE("rays from inside a primitive report its exit; normals face the ray", "[raycast]") {
  synthetic_scene s;
  s.ground_z = -10;
  s.primitives.push_back({shape::box, classes::building, {5, 0, 0}, {2, 1, 3}, 0.3});
  s.primitives.push_back({shape::cylinder, classes::pole_barrier, {-5, 0, 0}, {0.5, 0.5, 2}, 0});
  s.primitives.push_back({shape::ellipsoid, classes::vegetation, {0, 6, 0}, {1, 2, 0.5}, 0});
  const raycaster rc(s);
  // Box centre towards its local +x face: 2 m; towards +z: 3 m.
  ray_hit h = rc.cast({5, 0, 0}, {std::cos(0.3), std::sin(0.3), 0});
  CHECK(h.label == classes::building);
  CHECK(h.distance == Approx(2).epsilon(1e-12));
  CHECK(h.normal.x * std::cos(0.3) + h.normal.y * std::sin(0.3) == Approx(-1).epsilon(1e-12));
  h = rc.cast({5, 0, 0}, {0, 0, 1});
  CHECK(h.distance == Approx(3).epsilon(1e-12));
  CHECK(h.normal.z == Approx(-1).epsilon(1e-12));
  // Cylinder axis, sideways: the radius; up: the cap.
  h = rc.cast({-5, 0, 1}, {0, -1, 0});
  CHECK(h.distance == Approx(0.5).epsilon(1e-12));
  CHECK(h.normal.y == Approx(1).epsilon(1e-12));
  h = rc.cast({-5, 0, 1}, {0, 0, 1});
  CHECK(h.distance == Approx(1).epsilon(1e-12));
  // Ellipsoid centre along y: the half extent 2.
  h = rc.cast({0, 6, 0}, {0, 1, 0});
  CHECK(h.distance == Approx(2).epsilon(1e-12));
  CHECK(h.label == classes::vegetation);
  // From outside: the entry, normal facing back.
  h = rc.cast({0, 0, 0}, {0, 1, 0});
  CHECK(h.distance == Approx(4).epsilon(1e-12));
  CHECK(h.normal.y == Approx(-1).epsilon(1e-12));
  // Below the ground, looking up: the ground from below.
  h = rc.cast({20, 20, -12}, {0, 0, 1});
  CHECK(h.primitive == -1);
  CHECK(h.distance == Approx(2).epsilon(1e-12));
  CHECK(h.normal.z == -1);
}

TEST_CASE("tangent and grazing rays: hit at the touching point, miss just outside", "[raycast]") {
  synthetic_scene s;
  s.ground_z = -50;
  const double R = 2, D = 10;
  s.primitives.push_back({shape::ellipsoid, classes::pedestrian, {D, 0, 0}, {R, R, R}, 0});
  s.primitives.push_back({shape::cylinder, classes::pole_barrier, {0, D, 0}, {R, R, 5}, 0});
  s.primitives.push_back({shape::box, classes::vehicle, {0, -D, 0}, {1, 1, 1}, 0});
  const raycaster rc(s);
  const double a = std::asin(R / D);
  for (const double delta : {1e-7, 1e-9}) {
    // The sphere's silhouette cone: inside hits near the tangent distance, outside misses.
    ray_hit h = rc.cast({0, 0, 0}, {std::cos(a - delta), std::sin(a - delta), 0});
    CHECK(h.label == classes::pedestrian);
    CHECK(h.distance == Approx(std::sqrt(D * D - R * R)).epsilon(1e-3));
    CHECK_FALSE(rc.cast({0, 0, 0}, {std::cos(a + delta), std::sin(a + delta), 0}).hit());
    // The cylinder's side, seen from the origin across the z axis.
    h = rc.cast({0, 0, 0}, {std::sin(a - delta), std::cos(a - delta), 0});
    CHECK(h.label == classes::pole_barrier);
    CHECK_FALSE(rc.cast({0, 0, 0}, {std::sin(a + delta), std::cos(a + delta), 0}).hit());
  }
  // Along the box's top face plane (z = 1) and just above it.
  ray_hit h = rc.cast({-5, -D, 1}, {1, 0, 0});
  CHECK(h.label == classes::vehicle);
  CHECK(h.distance == Approx(4).epsilon(1e-12));
  CHECK_FALSE(rc.cast({-5, -D, 1 + 1e-9}, {1, 0, 0}).hit());
  // Touching only the box's vertical edge (x, y) = (1, −D + 1), and just past it.
  h = rc.cast({2, -D, 0}, {-1, 1, 0});
  CHECK(h.label == classes::vehicle);
  CHECK(h.distance == Approx(std::sqrt(2.0)).epsilon(1e-12));
  CHECK_FALSE(rc.cast({2, -D + 1e-9, 0}, {-1, 1, 0}).hit());
}

TEST_CASE("degenerate rays miss; max_distance bounds hits", "[raycast]") {
  const synthetic_scene s = generate_scene(3, scene_kind::urban);
  const raycaster rc(s);
  for (const xyz<double> d : {xyz<double>{nan_d, 0, -1},
                              {0, nan_d, -1},
                              {0, 0, nan_d},
                              {0, inf, -1},
                              {-inf, 0, -1},
                              {0, 0, -inf},
                              {0, 0, 0}}) {
    const ray_hit h = rc.cast({0, 0, 0}, d);
    CHECK_FALSE(h.hit());
    CHECK(h.distance == inf);
    CHECK(h.label == 0);
    CHECK(h.primitive == -1);
  }
  CHECK_FALSE(rc.cast({nan_d, 0, 0}, {0, 0, -1}).hit());
  CHECK_FALSE(rc.cast({0, inf, 0}, {0, 0, -1}).hit());
  // Huge finite origins: no conversion out of range, hits far away or none.
  for (const xyz<double> o : {xyz<double>{1e300, 0, 0}, {-1e300, 1e300, 5}, {0, 0, 1e300}, {1e20, 3, 0.5}}) {
    const ray_hit h = rc.cast(o, {-o.x, -o.y, -o.z - 1});
    CHECK((!h.hit() || h.distance > 1e19));
  }
  // Tiny and huge directions are directions.
  const ray_hit down = rc.cast({0, 0, 0}, {0, 0, -1});
  CHECK(down.distance == Approx(1.8).epsilon(1e-15));
  CHECK(rc.cast({0, 0, 0}, {0, 0, -1e-300}).distance == down.distance);
  CHECK(rc.cast({0, 0, 0}, {0, 0, -1e300}).distance == down.distance);
  CHECK(rc.cast({0, 0, 0}, {0, 0, -4.9e-324}).distance == down.distance);
  // max_distance: the ground at 1.8 m is hit at 1.8, not at 1.79; NaN and ≤ 0 hit nothing.
  CHECK(rc.cast({0, 0, 0}, {0, 0, -1}, 1.8).hit());
  CHECK_FALSE(rc.cast({0, 0, 0}, {0, 0, -1}, 1.79).hit());
  CHECK_FALSE(rc.cast({0, 0, 0}, {0, 0, -1}, nan_d).hit());
  CHECK_FALSE(rc.cast({0, 0, 0}, {0, 0, -1}, 0).hit());
  CHECK_FALSE(rc.cast({0, 0, 0}, {0, 0, -1}, -1).hit());
  // Up into an empty sky.
  CHECK_FALSE(rc.cast({0, 0, 0}, {0, 0, 1}).hit());
  // An empty scene has only the ground.
  const raycaster ground_only(synthetic_scene{});
  CHECK(ground_only.cast({0, 0, 0}, {1, 0, -1}).label == classes::surface);
  CHECK_FALSE(ground_only.cast({0, 0, 0}, {1, 0, 0}).hit());
  CHECK_THROWS_AS(raycaster(s, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(raycaster(s, nan_d), std::invalid_argument);
}

TEST_CASE("ties: the smaller primitive index wins, primitives beat the ground", "[raycast]") {
  synthetic_scene s;
  s.ground_z = -1;
  s.primitives.push_back({shape::box, classes::other, {5, 0, 0}, {1, 1, 1}, 0});
  s.primitives.push_back({shape::box, classes::vehicle, {5, 0, 0}, {1, 1, 1}, 0});
  // A box standing on the ground: its bottom face is the ground plane.
  s.primitives.push_back({shape::box, classes::building, {-5, 0, 0}, {1, 1, 1}, 0});
  const raycaster rc(s);
  CHECK(rc.cast({0, 0, 0}, {1, 0, 0}).label == classes::other);
  const ray_hit h = rc.cast({-5, 0, -3}, {0, 0, 1});  // from below, the ground and the box bottom at once
  CHECK(h.label == classes::building);
  CHECK(h.primitive == 2);
}

TEST_CASE("cast_all gives cast's result at any thread count", "[raycast]") {
  const synthetic_scene s = generate_scene(9, scene_kind::rural);
  const raycaster rc(s);
  rng r(9);
  std::vector<xyz<double>> dirs(3000);
  for (auto& d : dirs) d = random_direction(r);
  dirs[17] = {nan_d, 0, 0};
  for (const std::size_t threads : {1, 2, 3}) {
    thread_pool pool(threads);
    std::vector<ray_hit> hits(dirs.size());
    rc.cast_all({0, 0, 0}, dirs, hits, 80.0, pool);
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      const ray_hit one = rc.cast({0, 0, 0}, dirs[i], 80.0);
      REQUIRE(hits[i].label == one.label);
      REQUIRE(std::memcmp(&hits[i].distance, &one.distance, sizeof(double)) == 0);
    }
  }
  std::vector<ray_hit> short_out(2);
  CHECK_THROWS_AS(rc.cast_all({0, 0, 0}, dirs, short_out), std::invalid_argument);
}
