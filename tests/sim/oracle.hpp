// Independent oracles of the sim tests, in long double: whether a point is
// inside a primitive, and the nearest crossing of a ray by brute force over
// every face, side and cap of the unit shapes (no slabs, no binning, no code
// shared with the raycaster).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "sphereocc/sim/scene.hpp"

namespace sphereocc::sim::test {
using ld = long double;

// Whether p lies inside primitive q (boundary included), by the unit-shape
// definition of sim/scene.hpp.
inline bool inside(const primitive& q, long double x, long double y, long double z) {
  const long double c = std::cos(static_cast<long double>(q.yaw)), s = std::sin(static_cast<long double>(q.yaw));
  const long double dx = x - q.centre.x, dy = y - q.centre.y, dz = z - q.centre.z;
  const long double u = (c * dx + s * dy) / q.half.x, v = (-s * dx + c * dy) / q.half.y, w = dz / q.half.z;
  switch (q.kind) {
    case shape::box: return std::abs(u) <= 1 && std::abs(v) <= 1 && std::abs(w) <= 1;
    case shape::cylinder: return u * u + v * v <= 1 && std::abs(w) <= 1;
    case shape::ellipsoid: return u * u + v * v + w * w <= 1;
  }
  return false;
}

// Crossings of other surfaces within this relative distance of the nearest
// make a ray a near tie (margin 0).
inline constexpr ld ambiguous = 1e-7L;

struct oracle_hit {
  ld t = std::numeric_limits<ld>::infinity();
  int primitive = -2;  // -2 miss, -1 ground
  ld n[3] = {0, 0, 0};
  ld margin = 1;  // how far from an edge, a tangency or another surface
};

// Brute force over every primitive, in long double: each face, side and cap
// of the unit shapes solved on its own (no slabs, no shared code with the
// raycaster), the nearest crossing with t > 0 kept.
inline oracle_hit oracle(const synthetic_scene& s, const xyz<double>& origin, const xyz<double>& dir) {
  const ld len =
      std::sqrt(static_cast<ld>(dir.x) * dir.x + static_cast<ld>(dir.y) * dir.y + static_cast<ld>(dir.z) * dir.z);
  const ld d[3] = {dir.x / len, dir.y / len, dir.z / len};
  std::vector<std::pair<ld, int>> all;  // every crossing, for the margin
  oracle_hit best;
  auto offer = [&](ld t, int prim, const ld n[3], ld edge_margin) {
    if (!(t > 0)) return;
    all.push_back({t, prim});
    if (t < best.t || (t == best.t && prim >= 0 && (best.primitive < 0 || prim < best.primitive))) {
      best.t = t, best.primitive = prim, best.margin = edge_margin;
      for (int k = 0; k < 3; ++k) best.n[k] = n[k];
    }
  };
  if (d[2] != 0) {
    const ld t = (s.ground_z - origin.z) / d[2];
    const ld n[3] = {0, 0, d[2] < 0 ? 1.0L : -1.0L};
    offer(t, -1, n, 1);
  }
  for (std::size_t i = 0; i < s.primitives.size(); ++i) {
    const auto& q = s.primitives[i];
    const ld c = std::cos(static_cast<ld>(q.yaw)), sn = std::sin(static_cast<ld>(q.yaw));
    const ld h[3] = {q.half.x, q.half.y, q.half.z};
    const ld px = origin.x - static_cast<ld>(q.centre.x), py = origin.y - static_cast<ld>(q.centre.y),
             pz = origin.z - static_cast<ld>(q.centre.z);
    const ld o[3] = {(c * px + sn * py) / h[0], (-sn * px + c * py) / h[1], pz / h[2]};
    const ld v[3] = {(c * d[0] + sn * d[1]) / h[0], (-sn * d[0] + c * d[1]) / h[1], d[2] / h[2]};
    // The scene-frame normal of a unit-space normal m, oriented against d.
    auto world = [&](const ld m[3], ld out[3]) {
      const ld lx = m[0] / h[0], ly = m[1] / h[1], lz = m[2] / h[2];
      ld w[3] = {c * lx - sn * ly, sn * lx + c * ly, lz};
      const ld l = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      const ld dot = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / l;
      for (int k = 0; k < 3; ++k) out[k] = (dot > 0 ? -w[k] : w[k]) / l;
      return std::abs(dot);
    };
    const int id = static_cast<int>(i);
    if (q.kind == shape::box) {
      for (int a = 0; a < 3; ++a)
        for (const ld face : {-1.0L, 1.0L}) {
          if (v[a] == 0) continue;
          const ld t = (face - o[a]) / v[a];
          ld inner = 1;
          bool on = true;
          for (int b = 0; b < 3; ++b)
            if (b != a) {
              const ld x = o[b] + t * v[b];
              on &= std::abs(x) <= 1;
              inner = std::min(inner, 1 - std::abs(x));
            }
          if (!on) continue;
          ld m[3] = {0, 0, 0}, n[3];
          m[a] = face;
          const ld cosine = world(m, n);
          offer(t, id, n, std::min(inner, cosine));
        }
    } else if (q.kind == shape::ellipsoid || q.kind == shape::cylinder) {
      const int dims = q.kind == shape::ellipsoid ? 3 : 2;
      ld A = 0, B = 0, C = -1;
      for (int k = 0; k < dims; ++k) A += v[k] * v[k], B += o[k] * v[k], C += o[k] * o[k];
      const ld disc = B * B - A * C;
      if (A > 0 && disc >= 0)
        for (const ld sign : {-1.0L, 1.0L}) {
          const ld t = (-B + sign * std::sqrt(disc)) / A;
          ld m[3] = {o[0] + t * v[0], o[1] + t * v[1], dims == 3 ? o[2] + t * v[2] : 0}, n[3];
          ld edge = 1;
          if (dims == 2) {
            const ld z = o[2] + t * v[2];
            if (std::abs(z) > 1) continue;
            edge = 1 - std::abs(z);
          }
          const ld cosine = world(m, n);
          offer(t, id, n, std::min(edge, cosine));
        }
      if (dims == 2 && v[2] != 0)
        for (const ld cap : {-1.0L, 1.0L}) {
          const ld t = (cap - o[2]) / v[2];
          const ld x = o[0] + t * v[0], y = o[1] + t * v[1];
          if (x * x + y * y > 1) continue;
          const ld m[3] = {0, 0, cap};
          ld n[3];
          const ld cosine = world(m, n);
          offer(t, id, n, std::min(1 - std::sqrt(x * x + y * y), cosine));
        }
    }
  }
  // Another surface within the ambiguity of the best one makes it a near tie.
  for (const auto& [t, prim] : all)
    if (prim != best.primitive && std::abs(t - best.t) <= ambiguous * std::max<ld>(1, best.t)) best.margin = 0;
  return best;
}

}  // namespace sphereocc::sim::test
