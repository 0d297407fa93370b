#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "oracle.hpp"
#include "sphereocc/sim/scene.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;

namespace {
using test::inside;

bool same_bytes(const synthetic_scene& a, const synthetic_scene& b) {
  if (a.primitives.size() != b.primitives.size() || a.patches.size() != b.patches.size()) return false;
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    const auto &p = a.primitives[i], &q = b.primitives[i];
    const double pv[] = {p.centre.x, p.centre.y, p.centre.z, p.half.x, p.half.y, p.half.z, p.yaw};
    const double qv[] = {q.centre.x, q.centre.y, q.centre.z, q.half.x, q.half.y, q.half.z, q.yaw};
    if (p.kind != q.kind || p.label != q.label || std::memcmp(pv, qv, sizeof pv) != 0) return false;
  }
  for (std::size_t i = 0; i < a.patches.size(); ++i) {
    const auto &p = a.patches[i], &q = b.patches[i];
    const double pv[] = {p.x, p.y, p.half_x, p.half_y, p.yaw}, qv[] = {q.x, q.y, q.half_x, q.half_y, q.yaw};
    if (p.label != q.label || std::memcmp(pv, qv, sizeof pv) != 0) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("scene kinds name the taxonomy's five major categories", "[scene]") {
  CHECK(scene_category_by_id(scene_kind_category(scene_kind::urban)).short_name == "Urban");
  CHECK(scene_category_by_id(scene_kind_category(scene_kind::expressway)).short_name == "Expre.");
  CHECK(scene_category_by_id(scene_kind_category(scene_kind::functional)).short_name == "Funct.");
  CHECK(scene_category_by_id(scene_kind_category(scene_kind::structural)).short_name == "Struc.");
  CHECK(scene_category_by_id(scene_kind_category(scene_kind::rural)).short_name == "Rural");
  for (const scene_kind k : scene_kinds) {
    CHECK(scene_kind_by_name(name_of(k)) == k);
    CHECK(scene_kind_by_name(scene_category_by_id(scene_kind_category(k)).name) == k);
    CHECK(scene_kind_by_name(scene_category_by_id(scene_kind_category(k)).short_name) == k);
  }
  CHECK(scene_kind_by_name("URBAN") == scene_kind::urban);
  CHECK_FALSE(scene_kind_by_name("suburban"));
  CHECK_FALSE(scene_kind_by_name(""));
  // The class constants are the taxonomy's ids.
  CHECK(unified_class_by_id(classes::pedestrian).benchmark_name == "Person");
  CHECK(unified_class_by_id(classes::pole_barrier).benchmark_name == "Pillar");
  CHECK(unified_class_by_id(classes::other).benchmark_name == "Others");
}

TEST_CASE("a seed and a category give one scene; other seeds and categories give others", "[scene]") {
  for (const scene_kind k : scene_kinds) {
    for (const std::uint64_t seed : {0ull, 1ull, 0xffffffffffffffffull}) {
      INFO(name_of(k) << " seed " << seed);
      const synthetic_scene a = generate_scene(seed, k), b = generate_scene(seed, k);
      CHECK(same_bytes(a, b));
      CHECK_FALSE(same_bytes(a, generate_scene(seed + 1, k)));
      CHECK(a.seed == seed);
      CHECK(a.kind == k);
    }
  }
  CHECK_FALSE(same_bytes(generate_scene(5, scene_kind::urban), generate_scene(5, scene_kind::structural)));
}

TEST_CASE("generated scenes are valid, keep the sensor free and lie mostly in the grid range", "[scene]") {
  for (const scene_kind k : scene_kinds) {
    for (std::uint64_t seed = 0; seed < 6; ++seed) {
      INFO(name_of(k) << " seed " << seed);
      const synthetic_scene s = generate_scene(seed, k);
      REQUIRE_NOTHROW(s.validate());
      CHECK(s.ground_z == -1.8);
      CHECK(s.primitives.size() >= 40);
      std::size_t in_range = 0;
      for (std::size_t i = 0; i < s.primitives.size(); ++i) {
        const auto& p = s.primitives[i];
        INFO("primitive " << i);
        // The sensor's mast, from the ground to 0.5 m above the sensor, is free
        // with a margin of 1 m around it.
        for (long double z = s.ground_z; z <= 0.5L; z += 0.05L)
          for (const auto& [x, y] : {std::pair{0.0L, 0.0L}, {1.0L, 0.0L}, {-1.0L, 0.0L}, {0.0L, 1.0L}, {0.0L, -1.0L}})
            REQUIRE_FALSE(inside(p, x, y, z));
        in_range += std::abs(p.centre.x) <= 50 && std::abs(p.centre.y) <= 50 && p.centre.z - p.half.z < 3;
      }
      CHECK(in_range >= s.primitives.size() * 3 / 4);
    }
  }
}

TEST_CASE("ground labels: the last patch containing the point wins, NaN is in none", "[scene]") {
  synthetic_scene s;
  s.ground_label = classes::surface;
  s.patches.push_back({0, 0, 10, 2, 0, classes::road});
  s.patches.push_back({5, 0, 1, 1, std::numbers::pi / 4, classes::other});
  CHECK(s.ground_label_at(0, 0) == classes::road);
  CHECK(s.ground_label_at(10, 2) == classes::road);  // the boundary belongs to the patch
  CHECK(s.ground_label_at(0, 2.001) == classes::surface);
  CHECK(s.ground_label_at(5.9, 0) == classes::other);  // a diamond of half diagonal √2 around (5, 0)
  CHECK(s.ground_label_at(5.9, 0.9) == classes::road);
  CHECK(s.ground_label_at(std::nan(""), 0) == classes::surface);
}

TEST_CASE("invalid scenes and options are rejected with a message", "[scene]") {
  CHECK_THROWS_WITH(generate_scene(1, scene_kind::urban, {0.0, 3.0}), Catch::Contains("sensor_height"));
  CHECK_THROWS_WITH(generate_scene(1, scene_kind::urban, {std::nan(""), 3.0}), Catch::Contains("sensor_height"));
  CHECK_THROWS_WITH(generate_scene(1, scene_kind::urban, {1.8, -1.0}), Catch::Contains("clearance"));
  synthetic_scene s;
  s.primitives.push_back({shape::box, 10, {0, 0, 0}, {1, 1, 1}, 0});
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("primitive 0 has label 10"));
  s.primitives[0].label = 0;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("label 0"));
  s.primitives[0].label = classes::vehicle;
  s.primitives[0].half.y = 0;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("half extent"));
  s.primitives[0].half.y = 1;
  s.primitives[0].centre.z = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("non-finite centre"));
  s.primitives[0].centre.z = 0;
  REQUIRE_NOTHROW(s.validate());
  s.patches.push_back({0, 0, 1, 1, 0, 12});
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("patch 0 has label 12"));
  s.patches[0] = {0, 0, -1, 1, 0, classes::road};
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("patch 0"));
  s.patches.clear();
  s.ground_label = 0;
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("the ground has label 0"));
  s.ground_label = classes::surface;
  s.ground_z = std::nan("");
  CHECK_THROWS_WITH(s.validate(), Catch::Contains("ground_z"));
}
