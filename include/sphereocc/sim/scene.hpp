// Procedural outdoor scenes from a seed, in the flavour of the paper's five
// major scene categories (SPEC §6, taxonomy/scene_taxonomy.hpp).
//
// Frame: the LiDAR frame of geometry/spherical.hpp (x forward, y left, z up,
// metres) with its origin at the sensor. The LiDAR and the ERP camera share
// that origin (our choice: the paper calibrates the camera to the LiDAR; a
// common centre makes a point's pixel exact). The ground is the plane
// z = −sensor_height (1.8 m by default), so the scene lies mostly inside
// SPEC §3's grid range [−50, 50]² × [−5, 3], whose top is 4.8 m above ground.
//
// A scene is a ground plane with labelled surface patches plus solid
// primitives, each carrying a unified class id 1..9 (SPEC §6):
// - box:       the cube [−1, 1]³,
// - cylinder:  x² + y² ≤ 1, |z| ≤ 1 (vertical axis),
// - ellipsoid: the unit ball,
// each scaled by its half extents (hx, hy, hz) along its own axes, rotated by
// `yaw` (radians, counter-clockwise seen from above) about z and moved to
// `centre`. Ground patches are yaw-rotated rectangles on the ground; a ground
// point takes the label of the last patch containing it, else ground_label.
//
// Generation: every number comes from sim::rng (xoshiro256** seeded by
// splitmix64, the same bits everywhere) through + − × ÷ only, no libm, so a
// seed and a category give the same scene with every standard library and
// every build that evaluates the arithmetic as written. Compilers may fuse
// a · b + c into one rounding where the target has FMA (GCC and Clang do by
// default; -ffp-contract=off stops GCC's scalar fusion but not all of its
// vectoriser's): such a build can differ in the last bit of a coordinate, and
// rarely in which objects pass the placement test.
// Objects are placed with rejection: an object's footprint (a rectangle on
// the ground) must keep options.clearance metres from the sensor and must not
// overlap the footprints placed before it; an object that fails 8 random
// positions is skipped, so the counts in docs/sim.md are upper bounds. See
// docs/sim.md for the contents of each category.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/sim/random.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"
#include "sphereocc/taxonomy/semantic_hierarchy.hpp"

namespace sphereocc::sim {

// The unified class ids (SPEC §6), looked up by name in the taxonomy's table.
namespace classes {
namespace detail {
constexpr std::uint8_t id(std::string_view name) { return static_cast<std::uint8_t>(unified_class_by_name(name).value()); }
}  // namespace detail
inline constexpr std::uint8_t pedestrian = detail::id("Pedestrian");
inline constexpr std::uint8_t vehicle = detail::id("Vehicle");
inline constexpr std::uint8_t cyclist = detail::id("Cyclist");
inline constexpr std::uint8_t building = detail::id("Building");
inline constexpr std::uint8_t vegetation = detail::id("Vegetation");
inline constexpr std::uint8_t pole_barrier = detail::id("Pole & Barrier");
inline constexpr std::uint8_t road = detail::id("Road");
inline constexpr std::uint8_t surface = detail::id("Surface");
inline constexpr std::uint8_t other = detail::id("Other");
}  // namespace classes

// The five major categories; scene_kind_category gives the taxonomy's id.
enum class scene_kind { urban, expressway, functional, structural, rural };

inline constexpr std::array<scene_kind, 5> scene_kinds{scene_kind::urban, scene_kind::expressway,
                                                       scene_kind::functional, scene_kind::structural,
                                                       scene_kind::rural};

namespace detail {
struct scene_kind_row {
  std::string_view name;        // ours, lower case, the CLI's spelling
  std::string_view short_name;  // the taxonomy's short name
};
inline constexpr std::array<scene_kind_row, 5> scene_kind_rows{{{"urban", "Urban"},
                                                                {"expressway", "Expre."},
                                                                {"functional", "Funct."},
                                                                {"structural", "Struc."},
                                                                {"rural", "Rural"}}};
}  // namespace detail

// Returns: "urban", "expressway", "functional", "structural" or "rural".
constexpr std::string_view scene_kind_name(scene_kind k) {
  return detail::scene_kind_rows[static_cast<std::size_t>(k)].name;
}

// Returns: the id of the kind's major category in taxonomy/scene_taxonomy.hpp.
constexpr int scene_kind_category(scene_kind k) {
  return scene_category_by_name(detail::scene_kind_rows[static_cast<std::size_t>(k)].short_name).value();
}

// Returns: the kind named by our name ("urban", ...), or by the taxonomy's
// name or short name of a major category ("Expre.", "Rural and Natural
// Passage Environments", ...), ASCII case ignored; nullopt for anything else.
constexpr std::optional<scene_kind> scene_kind_by_name(std::string_view name) {
  for (const scene_kind k : scene_kinds)
    if (sphereocc::detail::equal_ignoring_case(scene_kind_name(k), name)) return k;
  if (const auto id = scene_category_by_name(name))
    for (const scene_kind k : scene_kinds)
      if (scene_kind_category(k) == *id) return k;
  return std::nullopt;
}

enum class shape : std::uint8_t { box, cylinder, ellipsoid };

// A solid primitive (see the header for the unit shapes).
struct primitive {
  shape kind = shape::box;
  std::uint8_t label = 0;  // unified class 1..9
  xyz<double> centre{0, 0, 0};
  xyz<double> half{1, 1, 1};  // half extents along the primitive's own axes, > 0
  double yaw = 0;             // radians about +z
};

// A rectangle on the ground: centre (x, y), half extents along its own axes,
// rotated by yaw.
struct ground_patch {
  double x = 0, y = 0;
  double half_x = 1, half_y = 1;
  double yaw = 0;
  std::uint8_t label = 0;
};

struct synthetic_scene {
  std::uint64_t seed = 0;
  scene_kind kind = scene_kind::urban;
  double ground_z = -1.8;  // the ground plane, metres in the sensor frame
  std::uint8_t ground_label = classes::surface;
  std::vector<ground_patch> patches;  // later patches win
  std::vector<primitive> primitives;

  // Returns: the label of the ground at (x, y): the last patch containing it
  // (boundaries included), else ground_label. NaN coordinates are in no patch.
  // cos and sin of each patch's yaw are computed here; a raycaster caches them.
  std::uint8_t ground_label_at(double x, double y) const;

  // Throws std::invalid_argument, naming the primitive or patch, when a label
  // is outside 1..9, a half extent is not finite and positive, a centre or
  // yaw is not finite, or ground_z is not finite.
  void validate() const;
};

struct scene_options {
  double sensor_height = 1.8;  // metres above the ground; > 0
  double clearance = 3.0;      // metres of free space around the sensor's vertical axis; ≥ 0
};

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
    const double ra = (a.hx + gap / 2) * abs(a.c * u[0] + a.s * u[1]) + (a.hy + gap / 2) * abs(-a.s * u[0] + a.c * u[1]);
    const double rb = (b.hx + gap / 2) * abs(b.c * u[0] + b.s * u[1]) + (b.hy + gap / 2) * abs(-b.s * u[0] + b.c * u[1]);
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
    const dims d = type == vehicle_type::car     ? dims{rng_.uniform(2.1, 2.45), rng_.uniform(0.85, 0.95), 0.25, 0.95,
                                                        rng_.uniform(1.0, 1.3), rng_.uniform(1.4, 1.55)}
                   : type == vehicle_type::van   ? dims{2.6, 1.0, 0.3, 1.9, 2.3, 2.2}
                   : type == vehicle_type::truck ? dims{rng_.uniform(4.5, 6.5), 1.25, 0.6, rng_.uniform(3.2, 3.8), 1.1, 2.9}
                   : type == vehicle_type::bus   ? dims{rng_.uniform(5.5, 6.0), 1.25, 0.35, 3.1, 5.3, 3.2}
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
    ellipsoid(classes::vegetation, x, y, rz * 0.6, r, r * rng_.uniform(0.7, 1.0), rz, rng_.uniform(0, std::numbers::pi));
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
        b.building(cx, side * (12.5 + d / 2 + r.uniform(0, 2)), w / 2, d / 2, r.uniform(8, 28), 1, r.uniform(-0.04, 0.04));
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
  for (int n = r.between(6, 12), i = 0; i < n; ++i) b.attempt([&] { return b.pedestrian(r.uniform(-50, 50), either_side(r, 7.6, 11.5)); });
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] {
      const double y = either_side(r, 6.0, 6.6);
      return b.cyclist(r.uniform(-45, 45), y, y > 0 ? 1.0 : -1.0, 0);
    });
  for (int n = r.between(4, 8), i = 0; i < n; ++i) b.attempt([&] { return b.other(r.uniform(-50, 50), either_side(r, 8.0, 11.5)); });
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
    b.attempt([&] { return b.building(r.uniform(-45, 45), r.sign() * r.uniform(33, 46), r.uniform(4, 10), r.uniform(4, 8), r.uniform(6, 15), 1,
               r.uniform(-0.3, 0.3)); });
  const auto verge_y = [&] { return r.chance(0.5) ? r.uniform(13, 45) : -r.uniform(18.5, 45); };
  for (int n = r.between(20, 40), i = 0; i < n; ++i) b.attempt([&] { return b.tree(r.uniform(-50, 50), verge_y()); });
  for (int n = r.between(10, 20), i = 0; i < n; ++i) b.attempt([&] { return b.bush(r.uniform(-50, 50), verge_y()); });
  // A sign gantry: posts on both sides, the sign (Other) across the lanes.
  const double gantry = either_side(r, 20, 45);
  b.cylinder(classes::pole_barrier, gantry, 11.2, 0, 7.2, 0.25);
  b.cylinder(classes::pole_barrier, gantry, -16.7, 0, 7.2, 0.25);
  b.box(classes::other, gantry, -2.75, 5.6, 7.2, 0.2, 6.0);
  for (int n = r.between(0, 1), i = 0; i < n; ++i) b.attempt([&] { return b.pedestrian(r.uniform(-40, 40), r.uniform(11.2, 12.5)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i) b.attempt([&] { return b.other(r.uniform(-50, 50), -r.uniform(17, 20)); });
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
  for (double x = r.uniform(-40, -10), end = x + r.uniform(25, 45); x < end; x += 3)
    b.post(x, site * 5.4, 0.18, 0.75);
  for (int n = r.between(2, 4), i = 0; i < n; ++i)
    b.attempt([&] { return b.building(r.uniform(-35, 35), site * r.uniform(12, 35), 3.0, 1.25, 2.6, 1, r.uniform(-0.2, 0.2)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] {
      const double c = r.sign();
      return b.vehicle(r.uniform(-30, 30), site * r.uniform(12, 30), c, 0,
                       r.chance(0.6) ? scene_builder::vehicle_type::excavator : scene_builder::vehicle_type::truck);
    });
  for (int n = r.between(4, 8), i = 0; i < n; ++i) b.attempt([&] { return b.pedestrian(r.uniform(-35, 35), site * r.uniform(9.5, 30)); });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double x = r.uniform(-35, 35), y = site * r.uniform(12, 35), rx = r.uniform(2, 4);
      if (!b.take(x, y, rx, 0.5)) return false;
      b.ellipsoid(classes::other, x, y, -0.3, rx, rx * r.uniform(0.7, 1.0), r.uniform(1, 2.5));
      return true;
    });
  for (int n = r.between(2, 4), i = 0; i < n; ++i) b.attempt([&] { return b.other(r.uniform(-35, 35), site * r.uniform(10, 30)); });
  for (int n = r.between(3, 6), i = 0; i < n; ++i)
    b.attempt([&] {
      const double y = -site * 2.8 + r.uniform(-0.3, 0.3);
      return b.vehicle(r.uniform(-55, 55), y, site > 0 ? 1.0 : -1.0, 0, scene_builder::vehicle_type::car);
    });
  for (int n = r.between(0, 2), i = 0; i < n; ++i) b.attempt([&] { return b.cyclist(r.uniform(-40, 40), site * 4.6, -site, 0); });
  for (double x = -50 + r.uniform(0, 10); x < 50; x += r.uniform(9, 14)) b.tree(x, -site * 8.0, 0.9);
  for (double x = -45 + r.uniform(0, 10); x < 45; x += 30) b.street_light(x, -site * 6.6, 0, site, 7);
  for (int n = r.between(2, 4), i = 0; i < n; ++i) b.attempt([&] { return b.pedestrian(r.uniform(-40, 40), -site * r.uniform(6.6, 9.2)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] { return b.building(r.uniform(-45, 45), site * r.uniform(40, 48), r.uniform(5, 10), r.uniform(3, 6), r.uniform(8, 20), 1, 0); });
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
  for (int n = r.between(1, 3), i = 0; i < n; ++i) b.attempt([&] { return b.pedestrian(r.uniform(-45, 45), either_side(r, 8.9, 10.8)); });
  for (int n = r.between(0, 1), i = 0; i < n; ++i) b.attempt([&] { return b.cyclist(r.uniform(-40, 40), 7.2, 1, 0); });
  for (double x = -50 + r.uniform(0, 10); x < 50; x += 25) b.street_light(x, -side * 9.2, 0, side, 7);
  for (int n = r.between(3, 8), i = 0; i < n; ++i)
    b.attempt([&] {
      return r.chance(0.5) ? b.tree(r.uniform(-50, 50), -side * r.uniform(14, 40))
                           : b.bush(r.uniform(-50, 50), -side * r.uniform(13, 40));
    });
  for (int n = r.between(1, 3), i = 0; i < n; ++i) b.attempt([&] { return b.other(r.uniform(-45, 45), either_side(r, 9.0, 10.8)); });
  for (int n = r.between(1, 3), i = 0; i < n; ++i)
    b.attempt([&] { return b.building(r.uniform(-45, 45), -side * r.uniform(25, 45), r.uniform(5, 12), r.uniform(5, 9), r.uniform(10, 30), 1, 0); });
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
      b.attempt([&] {
        return b.tree(centre[0] + r.uniform(-spread, spread), centre[1] + r.uniform(-spread, spread),
                      r.uniform(0.9, 1.4));
      }, 3);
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

inline std::uint8_t synthetic_scene::ground_label_at(double x, double y) const {
  for (auto p = patches.rbegin(); p != patches.rend(); ++p) {
    const double c = std::cos(p->yaw), s = std::sin(p->yaw), dx = x - p->x, dy = y - p->y;
    if (std::abs(c * dx + s * dy) <= p->half_x && std::abs(-s * dx + c * dy) <= p->half_y) return p->label;
  }
  return ground_label;
}

inline void synthetic_scene::validate() const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  const auto check_label = [](std::uint8_t label, const std::string& what) {
    if (label < 1 || label > num_unified_classes)
      throw std::invalid_argument("scene: " + what + " has label " + std::to_string(label) + ", not a class 1..9");
  };
  if (!std::isfinite(ground_z)) throw std::invalid_argument("scene: ground_z is not finite");
  check_label(ground_label, "the ground");
  for (std::size_t i = 0; i < patches.size(); ++i) {
    const auto& p = patches[i];
    check_label(p.label, "patch " + std::to_string(i));
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw) || !positive(p.half_x) ||
        !positive(p.half_y))
      throw std::invalid_argument("scene: patch " + std::to_string(i) + " has a non-finite or non-positive size");
  }
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    const auto& p = primitives[i];
    check_label(p.label, "primitive " + std::to_string(i));
    if (!std::isfinite(p.centre.x) || !std::isfinite(p.centre.y) || !std::isfinite(p.centre.z) ||
        !std::isfinite(p.yaw) || !positive(p.half.x) || !positive(p.half.y) || !positive(p.half.z))
      throw std::invalid_argument("scene: primitive " + std::to_string(i) +
                                  " has a non-finite centre or yaw or a half extent that is not finite and positive");
  }
}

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
