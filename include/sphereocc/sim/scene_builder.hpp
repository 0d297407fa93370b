// Object placement for the scene generator (sim/scene.hpp): the footprint
// test and the builder that adds primitives with heights above the ground.
// Objects are placed with rejection: an object's footprint (a rectangle on
// the ground) must keep options.clearance metres from the sensor and must not
// overlap the footprints placed before it; an object that fails 8 random
// positions is skipped, so the counts in docs/sim.md are upper bounds. See
// docs/sim.md for the contents of each category.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "sphereocc/sim/random.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"

namespace sphereocc::sim {

namespace detail {
// The rectangle on the ground that an object occupies: centre, half extents
// along its own axes, and the cosine and sine of its yaw.
struct footprint {
  double x, y, hx, hy, c, s;
  bool tight = false;  // a barrier: objects may come within 5 cm of it
};

// Returns: whether rectangles a and b, each grown by gap / 2, overlap
// (separating-axis test on the four edge directions).
constexpr bool overlap(const footprint& a, const footprint& b, double gap) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double axes[4][2] = {{a.c, a.s}, {-a.s, a.c}, {b.c, b.s}, {-b.s, b.c}};
  const auto abs = [](double v) { return v < 0 ? -v : v; };
  for (const auto& u : axes) {
    const double ra =
        (a.hx + gap / 2) * abs(a.c * u[0] + a.s * u[1]) + (a.hy + gap / 2) * abs(-a.s * u[0] + a.c * u[1]);
    const double rb =
        (b.hx + gap / 2) * abs(b.c * u[0] + b.s * u[1]) + (b.hy + gap / 2) * abs(-b.s * u[0] + b.c * u[1]);
    if (abs(dx * u[0] + dy * u[1]) > ra + rb) return false;
  }
  return true;
}

// Returns: the squared distance from the origin to rectangle f.
constexpr double squared_distance_to_origin(const footprint& f) {
  const double lx = -(f.c * f.x + f.s * f.y), ly = f.s * f.x - f.c * f.y;
  const double ex = (lx < 0 ? -lx : lx) - f.hx, ey = (ly < 0 ? -ly : ly) - f.hy;
  const double px = ex > 0 ? ex : 0, py = ey > 0 ? ey : 0;
  return px * px + py * py;
}

// Builds a scene: primitives are given with heights above the ground, and
// objects are placed through the footprint test of the header.
class scene_builder {
 public:
  scene_builder(synthetic_scene& s, rng& random, const scene_options& o) : s_(s), rng_(random), o_(o) {}

  rng& random() { return rng_; }

  // Calls place() (which draws a position and tries it) until it returns
  // true, at most `tries` times; returns whether it did.
  template <class Place>
  bool attempt(Place&& place, int tries = 8) {
    for (int t = 0; t < tries; ++t)
      if (place()) return true;
    return false;
  }

  // Returns: whether the rectangle keeps the clearance from the sensor and
  // `gap` from every footprint taken so far; if so it is taken.
  bool take(const footprint& f, double gap) {
    if (squared_distance_to_origin(f) < o_.clearance * o_.clearance) return false;
    for (const auto& t : taken_)
      if (overlap(f, t, t.tight ? 0.05 : gap)) return false;
    taken_.push_back(f);
    return true;
  }
  // The axis-aligned square of half side r.
  bool take(double x, double y, double r, double gap = 0.3) { return take({x, y, r, r, 1, 0}, gap); }

  // Marks a footprint as taken without testing it (structures laid first).
  void reserve(const footprint& f) { taken_.push_back(f); }

  void patch(std::uint8_t label, double x, double y, double hx, double hy, double yaw = 0) {
    s_.patches.push_back({x, y, hx, hy, yaw, label});
  }
  // A box from z0 to z1 metres above the ground.
  void box(std::uint8_t label, double x, double y, double z0, double z1, double hx, double hy, double yaw = 0) {
    s_.primitives.push_back({shape::box, label, {x, y, s_.ground_z + (z0 + z1) / 2}, {hx, hy, (z1 - z0) / 2}, yaw});
  }
  void cylinder(std::uint8_t label, double x, double y, double z0, double z1, double r) {
    s_.primitives.push_back({shape::cylinder, label, {x, y, s_.ground_z + (z0 + z1) / 2}, {r, r, (z1 - z0) / 2}, 0});
  }
  // An ellipsoid centred zc metres above the ground (negative: partly buried).
  void ellipsoid(std::uint8_t label, double x, double y, double zc, double rx, double ry, double rz, double yaw = 0) {
    s_.primitives.push_back({shape::ellipsoid, label, {x, y, s_.ground_z + zc}, {rx, ry, rz}, yaw});
  }

  // --- object models; each returns whether it was placed ---

  enum class vehicle_type { car, van, truck, bus, excavator };

  // A vehicle centred at (x, y) heading `yaw`, with its heading cosine and
  // sine given (no libm in generation): body, cabin, and for trucks a cab.
  bool vehicle(double x, double y, double c, double s, vehicle_type type) {
    struct dims {
      double half_length, half_width, body_bottom, body_top, cabin_half_length, cabin_top;
    };
    const dims d = type == vehicle_type::car   ? dims{rng_.uniform(2.1, 2.45), rng_.uniform(0.85, 0.95), 0.25, 0.95,
                                                    rng_.uniform(1.0, 1.3),  rng_.uniform(1.4, 1.55)}
                   : type == vehicle_type::van ? dims{2.6, 1.0, 0.3, 1.9, 2.3, 2.2}
                   : type == vehicle_type::truck
                       ? dims{rng_.uniform(4.5, 6.5), 1.25, 0.6, rng_.uniform(3.2, 3.8), 1.1, 2.9}
                   : type == vehicle_type::bus ? dims{rng_.uniform(5.5, 6.0), 1.25, 0.35, 3.1, 5.3, 3.2}
                                               : dims{2.0, 1.3, 0.5, 1.6, 0.9, 3.0};
    // The whole vehicle: a truck's cab is ahead of its box, an excavator's
    // boom reaches forward.
    const double ahead = type == vehicle_type::truck ? d.cabin_half_length : type == vehicle_type::excavator ? 1.0 : 0;
    const double reach = type == vehicle_type::excavator ? 3.6 : d.half_length + ahead;
    if (!take({x + ahead * c, y + ahead * s, reach + 0.2, d.half_width + 0.2, c, s}, 0.8)) return false;
    const double yaw = yaw_of(c, s);
    box(classes::vehicle, x, y, d.body_bottom, d.body_top, d.half_length, d.half_width, yaw);
    if (type == vehicle_type::car || type == vehicle_type::van || type == vehicle_type::bus) {
      // The cabin sits a little behind the body's centre.
      const double back = type == vehicle_type::car ? 0.25 : 0.1;
      box(classes::vehicle, x - back * c, y - back * s, d.body_top, d.cabin_top, d.cabin_half_length,
          d.half_width - 0.08, yaw);
    } else if (type == vehicle_type::truck) {
      // The cab in front of the box.
      const double cab = d.half_length + d.cabin_half_length;
      box(classes::vehicle, x + cab * c, y + cab * s, 0.5, d.cabin_top, d.cabin_half_length, 1.2, yaw);
    } else if (type == vehicle_type::excavator) {
      // Cab on the body, and the boom reaching forward and up.
      box(classes::vehicle, x - 0.6 * c, y - 0.6 * s, d.body_top, d.cabin_top, d.cabin_half_length, 0.8, yaw);
      box(classes::vehicle, x + 2.2 * c, y + 2.2 * s, 1.8, 3.4, 1.4, 0.25, yaw);
    }
    return true;
  }

  bool pedestrian(double x, double y) {
    const double r = rng_.uniform(0.2, 0.27), height = rng_.uniform(1.45, 1.65);
    if (!take(x, y, r + 0.1)) return false;
    cylinder(classes::pedestrian, x, y, 0, height, r);
    ellipsoid(classes::pedestrian, x, y, height + 0.13, 0.12, 0.12, 0.14);
    return true;
  }

  // A bicycle or motorcycle along its heading (c, s) with its rider.
  bool cyclist(double x, double y, double c, double s) {
    const bool motor = rng_.chance(0.4);
    const double half_length = motor ? 1.05 : 0.85, half_width = motor ? 0.35 : 0.18;
    if (!take({x, y, half_length + 0.1, 0.35, c, s}, 0.8)) return false;
    const double yaw = yaw_of(c, s);
    box(classes::cyclist, x, y, 0.05, motor ? 1.0 : 0.95, half_length, half_width, yaw);
    cylinder(classes::cyclist, x - 0.1 * c, y - 0.1 * s, motor ? 1.0 : 0.95, 1.65, 0.22);
    ellipsoid(classes::cyclist, x - 0.1 * c, y - 0.1 * s, 1.8, 0.14, 0.14, 0.15);
    return true;
  }

  bool tree(double x, double y, double scale = 1) {
    const double canopy = rng_.uniform(1.5, 2.4) * scale, trunk = rng_.uniform(2.0, 3.2) * scale;
    if (!take(x, y, canopy * 0.6, 0.2)) return false;
    const double rz = rng_.uniform(1.3, 2.2) * scale;
    cylinder(classes::vegetation, x, y, 0, trunk + 0.5 * rz, rng_.uniform(0.14, 0.25) * scale);
    ellipsoid(classes::vegetation, x, y, trunk + rz * 0.8, canopy, canopy * rng_.uniform(0.85, 1.0), rz,
              rng_.uniform(0, std::numbers::pi));
    return true;
  }

  bool bush(double x, double y) {
    const double r = rng_.uniform(0.6, 1.6);
    if (!take(x, y, r, 0.2)) return false;
    const double rz = rng_.uniform(0.5, 1.0);
    ellipsoid(classes::vegetation, x, y, rz * 0.6, r, r * rng_.uniform(0.7, 1.0), rz,
              rng_.uniform(0, std::numbers::pi));
    return true;
  }

  // A street light: the pole and an arm pointing along (c, s) at the top.
  bool street_light(double x, double y, double c, double s, double height) {
    if (!take(x, y, 0.3, 0.5)) return false;
    cylinder(classes::pole_barrier, x, y, 0, height, 0.13);
    box(classes::pole_barrier, x + 0.8 * c, y + 0.8 * s, height - 0.25, height - 0.05, 0.9, 0.12, yaw_of(c, s));
    return true;
  }

  bool post(double x, double y, double r, double height) {
    if (!take(x, y, r, 0.3)) return false;
    cylinder(classes::pole_barrier, x, y, 0, height, r);
    return true;
  }

  // A straight barrier (fence, guard rail, wall) from (x0, y0) to (x1, y1),
  // thickness 2·half_thickness, from z0 to z1 above the ground; not tested
  // against the footprints (barriers line the other objects), but reserved.
  void barrier(std::uint8_t label, double x0, double y0, double x1, double y1, double half_thickness, double z0,
               double z1) {
    const double dx = x1 - x0, dy = y1 - y0;
    const double length = norm(dx, dy);
    if (!(length > 0)) return;
    box(label, (x0 + x1) / 2, (y0 + y1) / 2, z0, z1, length / 2, half_thickness, yaw_of(dx / length, dy / length));
    reserve({(x0 + x1) / 2, (y0 + y1) / 2, length / 2, half_thickness, dx / length, dy / length, true});
  }

  // A building whose yaw has cosine c and sine s.
  // (Not necessarily unit: it is normalised here.)
  bool building(double x, double y, double hx, double hy, double height, double c0, double s0) {
    const auto [c, s] = unit(c0, s0);
    if (!take({x, y, hx, hy, c, s}, 0.5)) return false;
    const double yaw = yaw_of(c, s);
    box(classes::building, x, y, 0, height, hx, hy, yaw);
    return true;
  }

  // A small object of class Other: a bin, a box, a kiosk or a rock.
  bool other(double x, double y) {
    const double hx = rng_.uniform(0.3, 1.0), hy = rng_.uniform(0.3, 1.0), height = rng_.uniform(0.8, 2.4);
    if (!take(x, y, norm(hx, hy), 0.3)) return false;
    if (rng_.chance(0.3)) ellipsoid(classes::other, x, y, 0.2, hx, hy, height / 2, rng_.uniform(0, std::numbers::pi));
    else box(classes::other, x, y, 0, height, hx, hy, rng_.uniform(0, std::numbers::pi));
    return true;
  }

  // Returns: the yaw of the unit heading (c, s), by a libm-free polynomial
  // (the scene must not depend on the platform's atan2). Exact at the axes;
  // the error elsewhere (below 1e-5 rad) only turns objects a little.
  static double yaw_of(double c, double s) {
    const double ac = c < 0 ? -c : c, as = s < 0 ? -s : s;
    const bool swap = as > ac;
    const double t = swap ? ac / as : as / ac;  // in [0, 1]
    // atan on [0, 1]: the minimax polynomial of Abramowitz & Stegun 4.4.49.
    const double t2 = t * t;
    double a = t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))));
    if (swap) a = std::numbers::pi / 2 - a;
    if (c < 0) a = std::numbers::pi - a;
    return s < 0 ? -a : a;
  }

  // Returns: (x, y) / |(x, y)|. Precondition: not both 0.
  static std::array<double, 2> unit(double x, double y) {
    const double n = norm(x, y);
    return {x / n, y / n};
  }

  // Returns: the heading (c, s) turned by the small angle atan(e).
  static std::array<double, 2> turned(double c, double s, double e) { return unit(c - e * s, s + e * c); }

  static double norm(double x, double y) {
    // Newton's iteration for the square root: IEEE + − × ÷ only.
    const double q = x * x + y * y;
    if (!(q > 0)) return 0;
    double r = q > 1 ? q : 1;
    for (int i = 0; i < 64; ++i) {
      const double next = (r + q / r) / 2;
      if (next >= r) break;
      r = next;
    }
    return r;
  }

 private:
  synthetic_scene& s_;
  rng& rng_;
  scene_options o_;
  std::vector<footprint> taken_;
};
}  // namespace detail

}  // namespace sphereocc::sim
