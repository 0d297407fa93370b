// Procedural outdoor scenes from a seed, in the flavour of the paper's five
// major scene categories (docs/spec.md §6, taxonomy/scene_taxonomy.hpp).
// The scene itself is described in sim/synthetic_scene.hpp, the placement of
// objects in sim/scene_builder.hpp.
//
// Generation: every number comes from sim::rng (xoshiro256** seeded by
// splitmix64, the same bits everywhere) through + − × ÷ only, no libm, so a
// seed and a category give the same scene with every standard library and
// every build that evaluates the arithmetic as written. Compilers may fuse
// a · b + c into one rounding where the target has FMA (GCC and Clang do by
// default; -ffp-contract=off stops GCC's scalar fusion but not all of its
// vectoriser's): such a build can differ in the last bit of a coordinate, and
// rarely in which objects pass the placement test.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/sim/random.hpp"
#include "sphereocc/sim/scene_builder.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"

namespace sphereocc::sim {

namespace detail {

// Returns: a point on a random side: +1 or −1 times uniform(lo, hi).
inline double either_side(rng& r, double lo, double hi) { return r.sign() * r.uniform(lo, hi); }

// Traffic along x: n ∈ [lo, hi] vehicles in random lanes (lane centres y,
// ± jitter), at x ∈ [−reach, reach], heading +x in lanes with y > split and
// −x in the others; a share big_share of them of type `big`, then van_share
// of the rest vans, the others cars.
struct traffic {
  std::span<const double> lanes;
  int lo, hi;
  double reach, jitter, split;
  scene_builder::vehicle_type big;
  double big_share, van_share;
};

inline void add_traffic(scene_builder& b, const traffic& t) {
  rng& r = b.random();
  for (int n = r.between(t.lo, t.hi), i = 0; i < n; ++i)
    b.attempt([&] {
      const double y = t.lanes[static_cast<std::size_t>(r.between(0, static_cast<int>(t.lanes.size()) - 1))] +
                       r.uniform(-t.jitter, t.jitter);
      const auto type = r.chance(t.big_share)   ? t.big
                        : r.chance(t.van_share) ? scene_builder::vehicle_type::van
                                                : scene_builder::vehicle_type::car;
      return b.vehicle(r.uniform(-t.reach, t.reach), y, y > t.split ? 1.0 : -1.0, 0, type);
    });
}

// The urban core: a crossroads of a 14 m road and a 12 m cross street,
// sidewalks with curbs, rows of buildings, street trees and lights, bollards
// at the corners, traffic in the lanes, people on the sidewalks.
inline void build_urban(scene_builder& b) {
  rng& r = b.random();
  const double cross = either_side(r, 15, 28);  // the cross street's centre x
  b.patch(classes::road, 0, 0, 70, 7);
  b.patch(classes::road, cross, 0, 6, 70);
  for (const double side : {-1.0, 1.0}) {
    b.barrier(classes::pole_barrier, -60, side * 7.1, cross - 6.3, side * 7.1, 0.1, 0, 0.15);
    b.barrier(classes::pole_barrier, cross + 6.3, side * 7.1, 60, side * 7.1, 0.1, 0, 0.15);
    b.barrier(classes::pole_barrier, cross + side * 6.1, -60, cross + side * 6.1, -7.3, 0.1, 0, 0.15);
    b.barrier(classes::pole_barrier, cross + side * 6.1, 7.3, cross + side * 6.1, 60, 0.1, 0, 0.15);
  }
  const auto off_cross = [&](double x, double margin) { return x < cross - 6 - margin || x > cross + 6 + margin; };
  for (const double side : {-1.0, 1.0}) {
    for (double x = -58 + r.uniform(0, 4); x < 58;) {
      const double w = r.uniform(8, 18), d = r.uniform(8, 16);
      const double cx = x + w / 2;
      if (off_cross(cx, w / 2 + 2))
        b.building(cx, side * (12.5 + d / 2 + r.uniform(0, 2)), w / 2, d / 2, r.uniform(8, 28), 1,
                   r.uniform(-0.04, 0.04));
      x += w + r.uniform(1, 5);
    }
    for (double x = -55 + r.uniform(0, 6); x < 55; x += r.uniform(8, 12))
      if (off_cross(x, 2)) b.tree(x, side * r.uniform(9.5, 10.5));
    for (double x = -50 + r.uniform(0, 8); x < 50; x += 25)
      if (off_cross(x, 1)) b.street_light(x, side * 7.8, 0, -side, r.uniform(6, 8));
    for (const double corner : {-1.0, 1.0})
      for (int k = 0; k < 3; ++k) b.post(cross + corner * (7.5 + 1.5 * k), side * 7.6, 0.1, 0.9);
  }
  const double lanes[] = {-5.25, -1.75, 1.75, 5.25};
  add_traffic(b, {lanes, 8, 14, 55, 0.2, 0, scene_builder::vehicle_type::bus, 0.12, 0.15});
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      const double side = r.sign();
      return b.vehicle(cross + side * 3, either_side(r, 9, 50), 0, -side, scene_builder::vehicle_type::car);
    });
  for (int n = r.between(6, 12), i = 0; i < n; ++i)
    b.attempt([&] { return b.pedestrian(r.uniform(-50, 50), either_side(r, 7.6, 11.5)); });
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] {
      const double y = either_side(r, 6.0, 6.6);
      return b.cyclist(r.uniform(-45, 45), y, y > 0 ? 1.0 : -1.0, 0);
    });
  for (int n = r.between(4, 8), i = 0; i < n; ++i)
    b.attempt([&] { return b.other(r.uniform(-50, 50), either_side(r, 8.0, 11.5)); });
}

// An expressway corridor: four lanes each way split by a concrete median,
// guard rails, lights on the median, a verge with trees and bushes, a few
// distant buildings, heavy traffic.
inline void build_expressway(scene_builder& b) {
  rng& r = b.random();
  b.patch(classes::road, 0, -2.75, 80, 12.75);  // y from −15.5 to 10
  b.barrier(classes::pole_barrier, -70, -3.5, 70, -3.5, 0.3, 0, 1.0);
  b.barrier(classes::pole_barrier, -70, 10.5, 70, 10.5, 0.12, 0.3, 0.9);
  b.barrier(classes::pole_barrier, -70, -16.0, 70, -16.0, 0.12, 0.3, 0.9);
  if (r.chance(0.5)) {
    const double x0 = r.uniform(-60, 0);
    b.barrier(classes::pole_barrier, x0, 12.5, x0 + r.uniform(30, 60), 12.5, 0.15, 0, 3.5);
  }
  for (double x = -60 + r.uniform(0, 10); x < 60; x += 40) {
    b.cylinder(classes::pole_barrier, x, -3.5, 1.0, 10, 0.15);
    b.box(classes::pole_barrier, x, -3.5, 9.7, 9.9, 0.12, 1.6);
  }
  const double lanes[] = {3.75, 7.5, 0.0, -6.25, -9.75, -13.25};
  add_traffic(b, {lanes, 10, 18, 60, 0.25, -1, scene_builder::vehicle_type::truck, 0.3, 0.15});
  for (int n = r.between(2, 5), i = 0; i < n; ++i)
    b.attempt([&] {
      return b.building(r.uniform(-45, 45), r.sign() * r.uniform(33, 46), r.uniform(4, 10), r.uniform(4, 8),
                        r.uniform(6, 15), 1, r.uniform(-0.3, 0.3));
    });
  const auto verge_y = [&] { return r.chance(0.5) ? r.uniform(13, 45) : -r.uniform(18.5, 45); };
  for (int n = r.between(20, 40), i = 0; i < n; ++i) b.attempt([&] { return b.tree(r.uniform(-50, 50), verge_y()); });
  for (int n = r.between(10, 20), i = 0; i < n; ++i) b.attempt([&] { return b.bush(r.uniform(-50, 50), verge_y()); });
  // A sign gantry: posts on both sides, the sign (Other) across the lanes.
  const double gantry = either_side(r, 20, 45);
  b.cylinder(classes::pole_barrier, gantry, 11.2, 0, 7.2, 0.25);
  b.cylinder(classes::pole_barrier, gantry, -16.7, 0, 7.2, 0.25);
  b.box(classes::other, gantry, -2.75, 5.6, 7.2, 0.2, 6.0);
  for (int n = r.between(0, 1), i = 0; i < n; ++i)
    b.attempt([&] { return b.pedestrian(r.uniform(-40, 40), r.uniform(11.2, 12.5)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] { return b.other(r.uniform(-50, 50), -r.uniform(17, 20)); });
}

// A functional area: a construction zone on one side of a 12 m road (site
// fence, a lane closed by cones, containers, machines, workers, material
// piles), a waterfront promenade with a railing on the other; the water is
// a ground patch of class Other (the taxonomy has no water class).
inline void build_functional(scene_builder& b) {
  rng& r = b.random();
  const double site = r.sign();
  b.patch(classes::road, 0, 0, 70, 6);
  b.patch(classes::other, 0, -site * 40, 80, 30);  // water from |y| = 10 on
  b.barrier(classes::pole_barrier, -60, -site * 9.6, 60, -site * 9.6, 0.05, 0, 1.1);
  const double gate = r.uniform(-20, 20);
  b.barrier(classes::pole_barrier, -40, site * 8.5, gate - 4, site * 8.5, 0.06, 0, 2.0);
  b.barrier(classes::pole_barrier, gate + 4, site * 8.5, 40, site * 8.5, 0.06, 0, 2.0);
  for (double x = r.uniform(-40, -10), end = x + r.uniform(25, 45); x < end; x += 3) b.post(x, site * 5.4, 0.18, 0.75);
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] {
      return b.building(r.uniform(-35, 35), site * r.uniform(12, 35), 3.0, 1.25, 2.6, 1, r.uniform(-0.2, 0.2));
    });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      const double c = r.sign();
      return b.vehicle(r.uniform(-30, 30), site * r.uniform(12, 30), c, 0,
                       r.chance(0.6) ? scene_builder::vehicle_type::excavator : scene_builder::vehicle_type::truck);
    });
  for (int n = r.between(4, 8), i = 0; i < n; ++i)
    b.attempt([&] { return b.pedestrian(r.uniform(-35, 35), site * r.uniform(9.5, 30)); });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double x = r.uniform(-35, 35), y = site * r.uniform(12, 35), rx = r.uniform(2, 4);
      if (!b.take(x, y, rx, 0.5)) return false;
      b.ellipsoid(classes::other, x, y, -0.3, rx, rx * r.uniform(0.7, 1.0), r.uniform(1, 2.5));
      return true;
    });
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] { return b.other(r.uniform(-35, 35), site * r.uniform(10, 30)); });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double y = -site * 2.8 + r.uniform(-0.3, 0.3);
      return b.vehicle(r.uniform(-55, 55), y, site > 0 ? 1.0 : -1.0, 0, scene_builder::vehicle_type::car);
    });
  for (int n = r.between(0, 2), i = 0; i < n; ++i)
    b.attempt([&] { return b.cyclist(r.uniform(-40, 40), site * 4.6, -site, 0); });
  for (double x = -50 + r.uniform(0, 10); x < 50; x += r.uniform(9, 14)) b.tree(x, -site * 8.0, 0.9);
  for (double x = -45 + r.uniform(0, 10); x < 45; x += 30) b.street_light(x, -site * 6.6, 0, site, 7);
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] { return b.pedestrian(r.uniform(-40, 40), -site * r.uniform(6.6, 9.2)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      return b.building(r.uniform(-45, 45), site * r.uniform(40, 48), r.uniform(5, 10), r.uniform(3, 6),
                        r.uniform(8, 20), 1, 0);
    });
}

// A structurally constrained area: an overpass deck crossing above the road
// on piers, an elevated viaduct alongside (a second level), retaining walls,
// jersey barriers along the road. Bridges and walls are Building (the
// taxonomy maps Bridge and Tunnel to Building).
inline void build_structural(scene_builder& b) {
  rng& r = b.random();
  const double deck = either_side(r, 9, 20), side = r.sign();
  b.patch(classes::road, 0, 0, 70, 8);
  b.box(classes::building, deck, 0, 4.3, 5.3, 6, 70);
  b.box(classes::pole_barrier, deck - 5.8, 0, 5.3, 6.3, 0.2, 70);
  b.box(classes::pole_barrier, deck + 5.8, 0, 5.3, 6.3, 0.2, 70);
  for (const double y : {-28.0, -11.0, 11.0, 28.0})
    for (const double dx : {-4.0, 4.0}) {
      b.box(classes::building, deck + dx, y, 0, 4.3, 0.6, 0.6);
      b.reserve({deck + dx, y, 0.6, 0.6, 1, 0});
    }
  b.box(classes::building, 0, side * 17, 7.0, 8.2, 70, 6);
  for (double x = -60 + r.uniform(0, 10); x < 60; x += 20)
    if (x < deck - 7 || x > deck + 7) {
      b.box(classes::building, x, side * 17, 0, 7.0, 0.8, 1.6);
      b.reserve({x, side * 17, 0.8, 1.6, 1, 0});
    }
  for (double x = -60; x < 60;) {
    const double length = r.uniform(15, 35);
    if (x + length < deck - 7 || x > deck + 7)
      b.barrier(classes::building, x, -side * 11.5, x + length, -side * 11.5, 0.3, 0, r.uniform(3, 5));
    x += length + r.uniform(3, 10);
  }
  for (const double y : {-8.3, 8.3}) b.barrier(classes::pole_barrier, -65, y, 65, y, 0.25, 0, 0.8);
  const double lanes[] = {-5.25, -1.75, 1.75, 5.25};
  add_traffic(b, {lanes, 8, 12, 55, 0.2, 0, scene_builder::vehicle_type::truck, 0.15, 0});
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] { return b.pedestrian(r.uniform(-45, 45), either_side(r, 8.9, 10.8)); });
  for (int n = r.between(0, 1), i = 0; i < n; ++i) b.attempt([&] { return b.cyclist(r.uniform(-40, 40), 7.2, 1, 0); });
  for (double x = -50 + r.uniform(0, 10); x < 50; x += 25) b.street_light(x, -side * 9.2, 0, side, 7);
  for (int n = r.between(3, 8), i = 0; i < n; ++i)
    b.attempt([&] {
      return r.chance(0.5) ? b.tree(r.uniform(-50, 50), -side * r.uniform(14, 40))
                           : b.bush(r.uniform(-50, 50), -side * r.uniform(13, 40));
    });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] { return b.other(r.uniform(-45, 45), either_side(r, 9.0, 10.8)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      return b.building(r.uniform(-45, 45), -side * r.uniform(25, 45), r.uniform(5, 12), r.uniform(5, 9),
                        r.uniform(10, 30), 1, 0);
    });
}

// A rural passage: a narrow road at a small angle, fields with terraces,
// hills, woods and rows of trees, a few houses, utility poles, fences, little
// traffic.
inline void build_rural(scene_builder& b) {
  rng& r = b.random();
  // The road's direction (c, s) with s ∈ [−0.25, 0.25], normalised.
  const double s0 = r.uniform(-0.25, 0.25), n0 = scene_builder::norm(1, s0);
  const double c = 1 / n0, s = s0 / n0;
  const double half_width = r.uniform(2.8, 3.5);
  b.patch(classes::road, 0, 0, 80, half_width, scene_builder::yaw_of(c, s));
  // Positions by (along, across) the road.
  const auto at = [&](double along, double across) {
    return std::array<double, 2>{along * c - across * s, along * s + across * c};
  };
  const double hc = c, hs = s;
  for (int n = r.between(2, 5), i = 0; i < n; ++i)
    b.attempt([&] {
      const auto p = at(r.uniform(-40, 40), r.sign() * r.uniform(12, 30));
      const auto h = scene_builder::turned(hc, hs, r.uniform(-0.3, 0.3));
      return b.building(p[0], p[1], r.uniform(4, 7), r.uniform(3.5, 6), r.uniform(4, 8), h[0], h[1]);
    });
  const double pole_side = r.sign();
  for (double along = -55 + r.uniform(0, 10); along < 55; along += 30) {
    const auto p = at(along, pole_side * (half_width + 1.5));
    b.post(p[0], p[1], 0.15, 8);
  }
  for (int n = r.between(2, 4), i = 0; i < n; ++i) {
    const double across = r.sign() * r.uniform(half_width + 3, 20), along = r.uniform(-45, 20);
    const auto p0 = at(along, across), p1 = at(along + r.uniform(10, 30), across);
    b.barrier(classes::pole_barrier, p0[0], p0[1], p1[0], p1[1], 0.06, 0, 1.2);
  }
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      const double lane = r.sign();
      const auto p = at(either_side(r, 8, 55), lane * half_width / 2);
      return b.vehicle(p[0], p[1], lane * hc, lane * hs,
                       r.chance(0.25) ? scene_builder::vehicle_type::van : scene_builder::vehicle_type::car);
    });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      const auto p = at(r.uniform(-40, 40), r.sign() * (half_width + r.uniform(0.6, 1.5)));
      return b.pedestrian(p[0], p[1]);
    });
  for (int n = r.between(0, 2), i = 0; i < n; ++i)
    b.attempt([&] {
      const auto p = at(either_side(r, 6, 40), half_width - 0.6);
      return b.cyclist(p[0], p[1], hc, hs);
    });
  // Terrain: hills (mostly buried ellipsoids) and raised field terraces.
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double rx = r.uniform(8, 18), ry = r.uniform(8, 18), rz = r.uniform(4, 10);
      const auto p = at(r.uniform(-50, 50), r.sign() * (std::max(rx, ry) + r.uniform(6, 20)));
      if (!b.take(p[0], p[1], std::max(rx, ry) * 0.8, 1.0)) return false;
      b.ellipsoid(r.chance(0.4) ? classes::vegetation : classes::surface, p[0], p[1], -rz * r.uniform(0.6, 0.85), rx,
                  ry, rz, r.uniform(0, std::numbers::pi));
      return true;
    });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double hx = r.uniform(5, 15), hy = r.uniform(3, 8);
      const auto p = at(r.uniform(-45, 45), r.sign() * (hy + r.uniform(5, 25)));
      if (!b.take({p[0], p[1], hx, hy, hc, hs}, 0.5)) return false;
      b.box(classes::surface, p[0], p[1], 0, r.uniform(0.3, 1.0), hx, hy, scene_builder::yaw_of(hc, hs));
      return true;
    });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const auto p = at(r.uniform(-45, 45), r.sign() * r.uniform(half_width + 2, 25));
      return b.other(p[0], p[1]);
    });
  // Woods, rows of trees along the road, bushes.
  for (int n = r.between(2, 4), k = 0; k < n; ++k) {
    const auto centre = at(r.uniform(-40, 40), r.sign() * r.uniform(14, 35));
    const double spread = r.uniform(8, 12);
    for (int m = r.between(8, 15), i = 0; i < m; ++i)
      b.attempt(
          [&] {
            return b.tree(centre[0] + r.uniform(-spread, spread), centre[1] + r.uniform(-spread, spread),
                          r.uniform(0.9, 1.4));
          },
          3);
  }
  for (const double side : {-1.0, 1.0})
    if (r.chance(0.5))
      for (double along = -55 + r.uniform(0, 8); along < 55; along += r.uniform(10, 15)) {
        const auto p = at(along, side * r.uniform(5, 7));
        b.tree(p[0], p[1]);
      }
  for (int n = r.between(10, 20), i = 0; i < n; ++i)
    b.attempt([&] {
      const auto p = at(r.uniform(-50, 50), r.sign() * r.uniform(4.5, 30));
      return b.bush(p[0], p[1]);
    });
}
}  // namespace detail

// Returns: the scene of `seed` in category `kind` (see the header and
// docs/sim.md); the same arguments give the same scene on every platform.
// Throws std::invalid_argument when sensor_height is not finite and positive
// or clearance is not finite and ≥ 0.
inline synthetic_scene generate_scene(std::uint64_t seed, scene_kind kind, const scene_options& options = {}) {
  if (!(std::isfinite(options.sensor_height) && options.sensor_height > 0))
    throw std::invalid_argument("generate_scene: sensor_height " + std::to_string(options.sensor_height) +
                                " is not a positive number of metres");
  if (!(std::isfinite(options.clearance) && options.clearance >= 0))
    throw std::invalid_argument("generate_scene: clearance " + std::to_string(options.clearance) +
                                " is not a non-negative number of metres");
  synthetic_scene s;
  s.seed = seed;
  s.kind = kind;
  s.ground_z = -options.sensor_height;
  s.ground_label = classes::surface;
  // The category takes part in the seed, so that one seed gives unrelated
  // layouts in different categories.
  rng random(seed ^ (0x9e3779b97f4a7c15ull * (static_cast<std::uint64_t>(kind) + 1)));
  detail::scene_builder b(s, random, options);
  switch (kind) {
    case scene_kind::urban: detail::build_urban(b); break;
    case scene_kind::expressway: detail::build_expressway(b); break;
    case scene_kind::functional: detail::build_functional(b); break;
    case scene_kind::structural: detail::build_structural(b); break;
    case scene_kind::rural: detail::build_rural(b); break;
  }
  return s;
}

}  // namespace sphereocc::sim
