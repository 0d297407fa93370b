// Ray–scene intersection for sim::scene (sim/scene.hpp), in double.
//
// Frame: the scene's (LiDAR frame, metres). A ray is origin + t · d̂, d̂ the
// unit vector of the given direction, t > 0 (a surface at exactly t = 0 is
// not hit). The result is the nearest surface crossing: primitives are
// solids, so a ray from inside one leaves through its boundary and reports
// that exit point; the ground is the plane z = ground_z, hit from either side.
// Ties in t go to the primitive of smaller index, and primitives win ties
// with the ground (objects stand on it).
//
// Degenerate input: a direction with a NaN or ±Inf component, or the zero
// vector, and an origin with a NaN or ±Inf component, give a miss; tiny and
// huge directions are scaled by their largest component before they are
// normalised, so only their direction matters. A hit needs t ≤ max_distance,
// so max_distance NaN or ≤ 0 makes every ray miss; +Inf is no limit.
// Tangent rays (a discriminant of exactly 0) hit at the touching point.
//
// Speed: primitives are binned in a uniform grid over the ground plane by
// their axis-aligned footprint; a ray visits the cells its ground track
// crosses (a 2-D digital differential analyser) inside the primitives'
// bounding box, and stops once its best hit is nearer than the cell's exit.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/geometry/spherical.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"

namespace sphereocc::sim {

struct ray_hit {
  double distance = std::numeric_limits<double>::infinity();  // metres along d̂; +Inf on a miss
  xyz<double> normal{0, 0, 0};                                // unit, n · d̂ ≤ 0; zero on a miss
  std::uint8_t label = 0;                                     // unified class 1..9; 0 on a miss
  std::int32_t primitive = -1;                                // index in scene::primitives; -1 ground or miss

  bool hit() const { return label != 0; }
};

namespace detail {
inline constexpr double inf = std::numeric_limits<double>::infinity();

// A primitive with its transform to the unit shape precomputed.
struct prepared_primitive {
  double cx, cy, cz;  // centre
  double c, s;        // cos and sin of the yaw
  double ix, iy, iz;  // 1 / half extents
  shape kind;
  std::uint8_t label;
};

struct prepared_patch {
  double x, y, c, s, half_x, half_y;
  std::uint8_t label;
};

// The nearest crossing t ∈ (0, limit) of the ray o + t·d (in the unit shape's
// space, d not unit) with the unit shape, and the shape's normal there in the
// same space (not unit, oriented against d). Returns false when there is none.
inline bool unit_box(const double o[3], const double d[3], double limit, double& t, double n[3]) {
  double t_near = -inf, t_far = inf;
  int near_axis = -1, far_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < -1 || o[a] > 1) return false;
      continue;
    }
    double t1 = (-1 - o[a]) / d[a], t2 = (1 - o[a]) / d[a];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) t_near = t1, near_axis = a;
    if (t2 < t_far) t_far = t2, far_axis = a;
  }
  if (t_near > t_far) return false;
  int axis;
  if (t_near > 0) t = t_near, axis = near_axis;
  else if (t_far > 0) t = t_far, axis = far_axis;
  else return false;
  if (!(t < limit)) return false;
  n[0] = n[1] = n[2] = 0;
  n[axis] = d[axis] > 0 ? -1 : 1;
  return true;
}

// Roots of |p(t)|² = 1 for p(t) = o + t·d in `dims` dimensions, from the
// closest approach (exact to rounding even far from the shape): false when
// the line misses.
inline bool unit_roots(const double o[3], const double d[3], int dims, double& t0, double& t1) {
  double a = 0, b = 0;
  for (int k = 0; k < dims; ++k) a += d[k] * d[k], b += o[k] * d[k];
  if (!(a > 0)) return false;
  const double tc = -b / a;
  double h2 = 1;
  for (int k = 0; k < dims; ++k) {
    const double p = o[k] + tc * d[k];
    h2 -= p * p;
  }
  if (h2 < 0) return false;
  const double half = std::sqrt(h2 / a);
  t0 = tc - half;
  t1 = tc + half;
  return true;
}

inline bool unit_ball(const double o[3], const double d[3], double limit, double& t, double n[3]) {
  double t0, t1;
  if (!unit_roots(o, d, 3, t0, t1)) return false;
  t = t0 > 0 ? t0 : t1;
  if (!(t > 0 && t < limit)) return false;
  double dot = 0;
  for (int k = 0; k < 3; ++k) n[k] = o[k] + t * d[k], dot += n[k] * d[k];
  if (dot > 0)
    for (int k = 0; k < 3; ++k) n[k] = -n[k];
  return true;
}

inline bool unit_cylinder(const double o[3], const double d[3], double limit, double& t, double n[3]) {
  bool found = false;
  t = limit;
  double roots[2];
  if (unit_roots(o, d, 2, roots[0], roots[1]))
    for (const double r : roots) {
      const double z = o[2] + r * d[2];
      if (r > 0 && r < t && z >= -1 && z <= 1) {
        t = r;
        n[0] = o[0] + r * d[0], n[1] = o[1] + r * d[1], n[2] = 0;
        found = true;
      }
    }
  if (d[2] != 0)
    for (const double cap : {-1.0, 1.0}) {
      const double r = (cap - o[2]) / d[2];
      const double x = o[0] + r * d[0], y = o[1] + r * d[1];
      if (r > 0 && r < t && x * x + y * y <= 1) {
        t = r;
        n[0] = n[1] = 0, n[2] = cap;
        found = true;
      }
    }
  if (found && n[0] * d[0] + n[1] * d[1] + n[2] * d[2] > 0) n[0] = -n[0], n[1] = -n[1], n[2] = -n[2];
  return found;
}
}  // namespace detail

class raycaster {
 public:
  // Prepares `s` for casting; the raycaster keeps copies, not a reference.
  // cell_size: the side of the binning grid's cells, metres.
  // Throws std::invalid_argument as synthetic_scene::validate, or when cell_size is not
  // finite and positive.
  explicit raycaster(const synthetic_scene& s, double cell_size = 2.0)
      : ground_z_(s.ground_z), ground_label_(s.ground_label) {
    s.validate();
    if (!(std::isfinite(cell_size) && cell_size > 0))
      throw std::invalid_argument("raycaster: cell size " + std::to_string(cell_size) + " is not positive");
    for (const auto& p : s.patches)
      patches_.push_back({p.x, p.y, std::cos(p.yaw), std::sin(p.yaw), p.half_x, p.half_y, p.label});
    std::vector<std::array<double, 4>> footprints;  // x0, y0, x1, y1
    for (const auto& p : s.primitives) {
      const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
      prims_.push_back(
          {p.centre.x, p.centre.y, p.centre.z, c, sn, 1 / p.half.x, 1 / p.half.y, 1 / p.half.z, p.kind, p.label});
      // A little slack so rounding in the binning never loses a primitive.
      const double ex = std::abs(c) * p.half.x + std::abs(sn) * p.half.y,
                   ey = std::abs(sn) * p.half.x + std::abs(c) * p.half.y;
      const double slack = 1e-9 * (1 + std::max({std::abs(p.centre.x), std::abs(p.centre.y), ex, ey}));
      footprints.push_back(
          {p.centre.x - ex - slack, p.centre.y - ey - slack, p.centre.x + ex + slack, p.centre.y + ey + slack});
      lo_[0] = std::min(lo_[0], footprints.back()[0]);
      lo_[1] = std::min(lo_[1], footprints.back()[1]);
      hi_[0] = std::max(hi_[0], footprints.back()[2]);
      hi_[1] = std::max(hi_[1], footprints.back()[3]);
      const double ez = p.half.z * (1 + 1e-12) + 1e-9 * std::abs(p.centre.z);
      lo_[2] = std::min(lo_[2], p.centre.z - ez);
      hi_[2] = std::max(hi_[2], p.centre.z + ez);
    }
    if (prims_.empty()) return;
    // At most max_cells per axis: larger scenes get larger cells.
    constexpr double max_cells = 1024;
    cell_ = std::max({cell_size, (hi_[0] - lo_[0]) / max_cells, (hi_[1] - lo_[1]) / max_cells});
    nx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((hi_[0] - lo_[0]) / cell_)));
    ny_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((hi_[1] - lo_[1]) / cell_)));
    std::vector<std::uint32_t> count(static_cast<std::size_t>(nx_ * ny_) + 1, 0);
    const auto cells_of = [&](const std::array<double, 4>& f, auto&& fn) {
      const auto [i0, j0] = cell_of(f[0], f[1]);
      const auto [i1, j1] = cell_of(f[2], f[3]);
      for (std::int64_t i = i0; i <= i1; ++i)
        for (std::int64_t j = j0; j <= j1; ++j) fn(static_cast<std::size_t>(i * ny_ + j));
    };
    for (const auto& f : footprints) cells_of(f, [&](std::size_t c) { ++count[c + 1]; });
    for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
    start_ = count;
    items_.resize(count.back());
    for (std::size_t p = 0; p < footprints.size(); ++p)
      cells_of(footprints[p], [&](std::size_t c) { items_[count[c]++] = static_cast<std::uint32_t>(p); });
  }

  // Returns: the nearest hit of the ray (see the header), or a miss.
  ray_hit cast(const xyz<double>& origin, const xyz<double>& direction,
               double max_distance = std::numeric_limits<double>::infinity()) const {
    ray_hit out;
    if (!std::isfinite(direction.x) || !std::isfinite(direction.y) || !std::isfinite(direction.z) ||
        !std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.z))
      return out;
    const double m = std::max({std::abs(direction.x), std::abs(direction.y), std::abs(direction.z)});
    if (!(m > 0)) return out;
    double d[3] = {direction.x / m, direction.y / m, direction.z / m};
    const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& v : d) v /= norm;
    const double o[3] = {origin.x, origin.y, origin.z};

    // The ground first: it bounds the search through the primitives.
    double best = max_distance;
    bool ground = false;
    if (d[2] != 0) {
      const double t = (ground_z_ - o[2]) / d[2];
      if (t > 0 && t <= max_distance) best = t, ground = true;
    }
    std::int64_t best_prim = -1;
    double normal[3] = {0, 0, 0};
    if (!prims_.empty()) traverse(o, d, best, best_prim, normal);
    if (best_prim >= 0) {
      const auto& p = prims_[static_cast<std::size_t>(best_prim)];
      // The normal back to the scene frame: scale by 1 / half (the inverse
      // transpose of the scaling), then rotate by the yaw.
      const double lx = normal[0] * p.ix, ly = normal[1] * p.iy, lz = normal[2] * p.iz;
      const double wx = p.c * lx - p.s * ly, wy = p.s * lx + p.c * ly;
      const double len = std::sqrt(wx * wx + wy * wy + lz * lz);
      out.normal = {wx / len, wy / len, lz / len};
      out.distance = best;
      out.label = p.label;
      out.primitive = static_cast<std::int32_t>(best_prim);
    } else if (ground) {
      out.distance = best;
      out.normal = {0, 0, d[2] < 0 ? 1.0 : -1.0};
      out.label = ground_label_at(o[0] + best * d[0], o[1] + best * d[1]);
    }
    return out;
  }

  // For every i: hits[i] = cast(origin, directions[i], max_distance), on the
  // pool's threads (blocks of rays dealt round-robin; the result does not
  // depend on the thread count).
  // Throws std::invalid_argument when the spans differ in length.
  void cast_all(const xyz<double>& origin, std::span<const xyz<double>> directions, std::span<ray_hit> hits,
                double max_distance = std::numeric_limits<double>::infinity(),
                thread_pool& pool = default_pool()) const {
    if (directions.size() != hits.size()) throw std::invalid_argument("raycaster::cast_all: spans differ in length");
    constexpr std::size_t block = 256;
    round_robin(pool, (directions.size() + block - 1) / block, [&](std::size_t b) {
      for (std::size_t i = b * block, end = std::min(directions.size(), i + block); i < end; ++i)
        hits[i] = cast(origin, directions[i], max_distance);
    });
  }

  // Returns: the ground's label at (x, y), as synthetic_scene::ground_label_at.
  std::uint8_t ground_label_at(double x, double y) const {
    for (auto p = patches_.rbegin(); p != patches_.rend(); ++p) {
      const double dx = x - p->x, dy = y - p->y;
      if (std::abs(p->c * dx + p->s * dy) <= p->half_x && std::abs(-p->s * dx + p->c * dy) <= p->half_y)
        return p->label;
    }
    return ground_label_;
  }

  // Calls fn(k) for every k in [0, n), k on thread k mod T of the pool's T
  // threads: work that varies along k (sky rows, ground rows) is shared out
  // evenly, and each k runs exactly once whatever T is.
  template <class Fn>
  static void round_robin(thread_pool& pool, std::size_t n, Fn&& fn) {
    const std::size_t threads = std::min(pool.size(), n);
    if (threads <= 1) {
      for (std::size_t k = 0; k < n; ++k) fn(k);
      return;
    }
    pool.parallel_for(threads, [&](std::size_t begin, std::size_t end) {
      for (std::size_t t = begin; t < end; ++t)
        for (std::size_t k = t; k < n; k += threads) fn(k);
    });
  }

 private:
  std::pair<std::int64_t, std::int64_t> cell_of(double x, double y) const {
    // Clamped before the conversion, so that far or NaN coordinates (rays
    // from huge origins) never convert out of range.
    const auto clamp = [](double v, std::int64_t n) {
      const double f = std::floor(v);
      return f >= 0 ? (f < static_cast<double>(n) ? static_cast<std::int64_t>(f) : n - 1) : std::int64_t{0};
    };
    return {clamp((x - lo_[0]) / cell_, nx_), clamp((y - lo_[1]) / cell_, ny_)};
  }

  // Tests primitive `index` against the ray; updates best (ties: smaller
  // index; a primitive beats the ground and a hit at exactly max_distance
  // counts).
  void test(std::uint32_t index, const double o[3], const double d[3], double& best, std::int64_t& best_prim,
            double normal[3]) const {
    const auto& p = prims_[index];
    // Into the unit shape's space: translate, rotate by −yaw, scale.
    const double px = o[0] - p.cx, py = o[1] - p.cy, pz = o[2] - p.cz;
    const double lo[3] = {(p.c * px + p.s * py) * p.ix, (-p.s * px + p.c * py) * p.iy, pz * p.iz};
    const double ld[3] = {(p.c * d[0] + p.s * d[1]) * p.ix, (-p.s * d[0] + p.c * d[1]) * p.iy, d[2] * p.iz};
    // A hit at exactly `best` may still win the tie, so search slightly past it.
    const bool may_tie = best_prim < 0 || index < best_prim;
    const double limit = may_tie ? std::nextafter(best, detail::inf) : best;
    double t, n[3];
    bool hit = false;
    switch (p.kind) {
      case shape::box: hit = detail::unit_box(lo, ld, limit, t, n); break;
      case shape::cylinder: hit = detail::unit_cylinder(lo, ld, limit, t, n); break;
      case shape::ellipsoid: hit = detail::unit_ball(lo, ld, limit, t, n); break;
    }
    if (!hit) return;
    if (t < best || (t == best && (best_prim < 0 || index < best_prim))) {
      best = t;
      best_prim = index;
      normal[0] = n[0], normal[1] = n[1], normal[2] = n[2];
    }
  }

  void traverse(const double o[3], const double d[3], double& best, std::int64_t& best_prim, double normal[3]) const {
    // The ray's interval inside the primitives' bounding box.
    double t0 = 0, t1 = best;
    for (int a = 0; a < 3; ++a) {
      if (d[a] == 0) {
        if (o[a] < lo_[a] || o[a] > hi_[a]) return;
        continue;
      }
      double ta = (lo_[a] - o[a]) / d[a], tb = (hi_[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return;
    auto [i, j] = cell_of(o[0] + t0 * d[0], o[1] + t0 * d[1]);
    const int si = d[0] > 0 ? 1 : -1, sj = d[1] > 0 ? 1 : -1;
    // The t at which the ray leaves column i (row j); computed afresh at each
    // step from the cell index, so no error accumulates.
    const auto exit_x = [&](std::int64_t c) {
      return d[0] == 0 ? detail::inf : (lo_[0] + static_cast<double>(c + (si > 0)) * cell_ - o[0]) / d[0];
    };
    const auto exit_y = [&](std::int64_t c) {
      return d[1] == 0 ? detail::inf : (lo_[1] + static_cast<double>(c + (sj > 0)) * cell_ - o[1]) / d[1];
    };
    double tx = exit_x(i), ty = exit_y(j);
    for (;;) {
      const auto cell = static_cast<std::size_t>(i * ny_ + j);
      for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) test(items_[k], o, d, best, best_prim, normal);
      const double t_exit = std::min(tx, ty);
      if (best <= t_exit || t_exit >= t1) return;
      if (tx < ty) {
        i += si;
        if (i < 0 || i >= nx_) return;
        tx = exit_x(i);
      } else {
        j += sj;
        if (j < 0 || j >= ny_) return;
        ty = exit_y(j);
      }
    }
  }

  double ground_z_;
  std::uint8_t ground_label_;
  std::vector<detail::prepared_patch> patches_;
  std::vector<detail::prepared_primitive> prims_;
  double lo_[3] = {detail::inf, detail::inf, detail::inf}, hi_[3] = {-detail::inf, -detail::inf, -detail::inf};
  double cell_ = 1;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_, items_;  // cell c holds items_[start_[c] .. start_[c + 1])
};

}  // namespace sphereocc::sim
