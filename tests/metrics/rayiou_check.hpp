// Checks of RayIoU against tools/metrics_rayiou.py, shared by the tests of
// rayiou_accumulator.hpp and temporal_origins.hpp.
#pragma once

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sphereocc/metrics/rayiou_accumulator.hpp"
#include "sphereocc/metrics/rayiou_serialize.hpp"
#include "support/python_oracle.hpp"

namespace sphereocc::test {
using origin_list = std::vector<std::array<double, 3>>;

inline origin_list origins_of(const oracle_array& a) {
  const auto v = a.as<double>();
  origin_list out;
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) out.push_back({v[i], v[i + 1], v[i + 2]});
  return out;
}

inline bool same(double got, double want) { return std::isnan(want) ? std::isnan(got) : std::abs(got - want) <= 1e-9; }

inline protocol_spec protocol_of(oracle_result& r) {
  return r["meta"].as<std::int64_t>()[1] == 17 ? occ3d_protocol() : surroundocc_protocol(9);
}

inline voxel_grid<> grid_of(oracle_result& r) {
  const auto g = r["grid"].as<double>();
  const auto e = r["extents"].as<std::int64_t>();
  return voxel_grid<>({e[0], e[1], e[2]}, {{g[0], g[1], g[2]}, {g[3], g[4], g[5]}});
}

// Checks frame f's per-ray hits (every ray of every origin) against the oracle's.
inline void check_hits(oracle_result& r, std::size_t f, const voxel_grid<>& grid, const origin_list& origins,
                       thread_pool* pool) {
  const std::string k = std::to_string(f);
  const auto gt = r["gt" + k].as<std::uint8_t>(), pred = r["pred" + k].as<std::uint8_t>();
  const std::size_t n = origins.size() * lidar_ray_count;
  std::vector<ray_hit> g(n), p(n);
  const std::uint8_t* volumes[2] = {gt.data(), pred.data()};
  const std::span<ray_hit> hits[2] = {g, p};
  cast_rays(ray_grid(grid), volumes, protocol_of(r).free_label, origins, lidar_rays(), hits, pool);
  const auto gl = r["gt_label" + k].as<int>(), pl = r["pred_label" + k].as<int>();
  const auto gd = r["gt_depth" + k].as<float>(), pd = r["pred_depth" + k].as<float>();
  REQUIRE(gl.size() == n);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = g[i].label == gl[i] && g[i].depth == gd[i] && p[i].label == pl[i] && p[i].depth == pd[i];
    if (!ok && wrong++ < 5)
      FAIL_CHECK("frame " << f << " ray " << i << ": gt " << int(g[i].label) << " @ " << g[i].depth << " vs " << gl[i]
                          << " @ " << gd[i] << ", pred " << int(p[i].label) << " @ " << p[i].depth << " vs " << pl[i]
                          << " @ " << pd[i]);
  }
  CHECK(wrong == 0);
}

inline void check_counts_and_figures(const rayiou_accumulator& acc, oracle_result& r) {
  const auto& c = acc.counts();
  const auto gt = r["gt_count"].as<std::uint64_t>(), pred = r["pred_count"].as<std::uint64_t>();
  const auto tp = r["tp_count"].as<std::uint64_t>();
  CHECK(c.gt == gt);
  CHECK(c.pred == pred);
  for (std::size_t t = 0; t < 3; ++t)
    CHECK(c.tp[t] == std::vector<std::uint64_t>(tp.begin() + static_cast<std::ptrdiff_t>(t * gt.size()),
                                                tp.begin() + static_cast<std::ptrdiff_t>((t + 1) * gt.size())));
  CHECK(c.evaluated_rays == r["valid_rays"].as<std::uint64_t>()[0]);
  const rayiou_figures f = acc.figures();
  const auto iou = r["iou"].as<double>(), at = r["rayiou_at"].as<double>();
  const std::size_t classes = f.iou[0].size();
  REQUIRE(iou.size() == 3 * classes);
  for (std::size_t t = 0; t < 3; ++t) {
    for (std::size_t k = 0; k < classes; ++k) {
      INFO("threshold " << t << " class " << k << ": " << f.iou[t][k] << " vs " << iou[t * classes + k]);
      CHECK(same(f.iou[t][k], iou[t * classes + k]));
    }
    CHECK(same(f.rayiou_at[t], at[t]));
  }
  INFO("RayIoU " << f.rayiou << " vs " << r["rayiou"].as<double>()[0]);
  CHECK(same(f.rayiou, r["rayiou"].as<double>()[0]));
}

// Checks an oracle case: the hits of the frames it emitted them for, the
// accumulated counts and figures, then shards merged through JSON. The
// origins are the oracle's unless given.
inline void check_result(oracle_result& r, std::vector<origin_list> origins = {}) {
  const auto p = protocol_of(r);
  const voxel_grid<> grid = grid_of(r);
  const auto frames = static_cast<std::size_t>(r["meta"].as<std::int64_t>()[0]);
  thread_pool pool(2);
  if (origins.empty())
    for (std::size_t f = 0; f < frames; ++f) origins.push_back(origins_of(r["origins" + std::to_string(f)]));
  for (std::size_t f = 0; f < frames; ++f)
    if (r.count("gt_label" + std::to_string(f))) check_hits(r, f, grid, origins[f], f % 2 ? &pool : nullptr);

  std::vector<std::vector<std::uint8_t>> gt, pred;
  for (std::size_t f = 0; f < frames; ++f) {
    gt.push_back(r["gt" + std::to_string(f)].as<std::uint8_t>());
    pred.push_back(r["pred" + std::to_string(f)].as<std::uint8_t>());
  }
  rayiou_accumulator acc(p, grid);
  for (std::size_t f = 0; f < frames; ++f) acc.add({gt[f], pred[f], origins[f]}, &pool);
  CHECK(acc.frames() == static_cast<std::int64_t>(frames));
  check_counts_and_figures(acc, r);

  // Shards merge into the same counts and, through JSON, the same text.
  rayiou_accumulator merged(p, grid);
  for (std::size_t s = 0; s < 2; ++s) {
    rayiou_accumulator shard(p, grid);
    for (std::size_t f = s * frames / 2; f < (s + 1) * frames / 2; ++f) shard.add({gt[f], pred[f], origins[f]});
    merged.merge(rayiou_from_json(to_json(shard), "shard"));
  }
  CHECK(merged.counts() == acc.counts());
  CHECK(to_json(merged) == to_json(acc));
}

inline void check_case(const std::string& args) {
  INFO("tools/metrics_rayiou.py " << args);
  auto r = run_python_oracle("tools/metrics_rayiou.py", args);
  check_result(r);
}

inline std::string sequence_key(std::int64_t f, std::int64_t frames) {
  char key[64];
  std::snprintf(key, sizeof key, "s%lldf%02lld", static_cast<long long>(f / frames),
                static_cast<long long>(f % frames));
  return key;
}
}  // namespace sphereocc::test
