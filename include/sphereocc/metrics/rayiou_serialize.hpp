// JSON form of RayIoU: a complete report that is also the accumulator's saved
// state, so shards of an evaluation merge exactly (as metrics/serialize.hpp
// does for occupancy).
//
// Layout (format "sphereocc-rayiou-metrics", version 1): "protocol",
// "num_labels", "class_names", "grid" (extents, min, max), "thresholds"
// [1, 2, 4], "frames", "origins", "rays" (origins · 14,040), "evaluated_rays";
// the figures in percent, null for NaN: "rayiou", "rayiou_at" (one per
// threshold), "iou" (per threshold, one per class of the mean); then
// "counts": "gt", "pred" (one per label 0..num_labels − 1) and "tp" (per
// threshold, one per label).
// Reading keeps the configuration and the counts and recomputes everything
// else, so N shard reports read, merged and written equal the report of one
// pass over all frames, byte for byte. The reader treats the file as hostile
// (size, types, ranges) and checks the counts for consistency: TP_c,τ ≤
// min(GT_c, P_c) and non-decreasing in τ, GT of the free label 0, the sums of
// GT and P at most the evaluated rays, those at most the rays, and "rays" =
// "origins" · 14,040. Every problem throws std::runtime_error naming the file.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "sphereocc/metrics/rayiou_accumulator.hpp"
#include "sphereocc/metrics/serialize.hpp"

namespace sphereocc {

inline constexpr std::string_view rayiou_json_format = "sphereocc-rayiou-metrics";

namespace detail {
inline json_array counts_to_json(const std::vector<std::uint64_t>& v) {
  json_array out;
  for (const auto x : v) out.emplace_back(x);
  return out;
}

inline std::vector<std::uint64_t> counts_from_json(const json_value& v, int num_labels) {
  const auto& a = v.array();
  if (a.size() != static_cast<std::size_t>(num_labels))
    throw json_error("a count list has " + std::to_string(a.size()) + " entries, expected " +
                     std::to_string(num_labels));
  std::vector<std::uint64_t> out;
  for (const auto& x : a) out.push_back(x.integer<std::uint64_t>());
  return out;
}

inline void check_consistent(const rayiou_counts& c, std::uint8_t free_label, std::uint64_t rays) {
  for (std::size_t l = 0; l < c.gt.size(); ++l) {
    if (c.tp[0][l] > c.tp[1][l] || c.tp[1][l] > c.tp[2][l])
      throw json_error("true positives decrease with the threshold for label " + std::to_string(l));
    if (c.tp[2][l] > std::min(c.gt[l], c.pred[l]))
      throw json_error("true positives exceed the GT or predicted rays of label " + std::to_string(l));
  }
  auto at_most_evaluated = [&](const std::vector<std::uint64_t>& v, const char* what) {
    std::uint64_t sum = 0;  // ≤ evaluated_rays throughout
    for (const auto x : v) {
      if (x > c.evaluated_rays - sum) throw json_error(std::string("the ") + what + " rays exceed the evaluated rays");
      sum += x;
    }
  };
  at_most_evaluated(c.gt, "GT");
  at_most_evaluated(c.pred, "predicted");
  if (c.gt[free_label] != 0) throw json_error("GT rays of the free label must be 0");
  if (static_cast<std::uint64_t>(c.origins) > std::numeric_limits<std::uint64_t>::max() / lidar_ray_count ||
      rays != static_cast<std::uint64_t>(c.origins) * lidar_ray_count)
    throw json_error("rays is not origins times " + std::to_string(lidar_ray_count));
  if (c.evaluated_rays > rays) throw json_error("more evaluated rays than rays");
}
}  // namespace detail

// Returns: the JSON report of the accumulator (layout in the header).
inline std::string to_json(const rayiou_accumulator& a) {
  using namespace detail;
  const protocol_spec& p = a.protocol();
  const rayiou_figures f = a.figures();
  const rayiou_counts& c = a.counts();
  json_array names, thresholds, at, iou, tp;
  for (const auto& n : p.class_names) names.emplace_back(n);
  for (std::size_t t = 0; t < rayiou_thresholds.size(); ++t) {
    thresholds.emplace_back(static_cast<int>(rayiou_thresholds[t]));
    at.push_back(percent(f.rayiou_at[t]));
    json_array row;
    for (const double x : f.iou[t]) row.push_back(percent(x));
    iou.emplace_back(std::move(row));
    tp.emplace_back(counts_to_json(c.tp[t]));
  }
  const auto& grid = a.grid();
  const json_object doc{
      {"format", std::string(rayiou_json_format)},
      {"version", 1},
      {"protocol", std::string(name_of(p.kind))},
      {"num_labels", p.num_labels},
      {"class_names", std::move(names)},
      {"grid", json_object{{"extents", json_array{grid.extent(0), grid.extent(1), grid.extent(2)}},
                           {"min", doubles_to_json(grid.range().min)},
                           {"max", doubles_to_json(grid.range().max)}}},
      {"thresholds", std::move(thresholds)},
      {"frames", c.frames},
      {"origins", c.origins},
      {"rays", static_cast<std::uint64_t>(c.origins) * lidar_ray_count},
      {"evaluated_rays", c.evaluated_rays},
      {"rayiou", percent(f.rayiou)},
      {"rayiou_at", std::move(at)},
      {"iou", std::move(iou)},
      {"counts", json_object{{"gt", counts_to_json(c.gt)}, {"pred", counts_to_json(c.pred)}, {"tp", std::move(tp)}}},
  };
  return json_text(doc);
}

// Returns: the accumulator saved in a RayIoU report; source names the text in
// error messages.
// Throws std::runtime_error "<source>: <problem>" for malformed JSON, another
// format or version, an invalid configuration or inconsistent counts.
inline rayiou_accumulator rayiou_from_json(std::string_view text, const std::string& source) {
  using namespace detail;
  return with_source(source, [&] {
    const json_value doc = parse_json(text);
    check_format(doc, rayiou_json_format);
    const protocol_spec p = protocol_from_json(doc);
    const int num_labels = p.num_labels;
    const voxel_grid<> grid = grid_from_json(doc.at("grid"));
    const auto& th = doc.at("thresholds").array();
    if (th.size() != rayiou_thresholds.size()) throw json_error("thresholds must be [1, 2, 4]");
    for (std::size_t t = 0; t < th.size(); ++t)
      if (th[t].integer<int>() != static_cast<int>(rayiou_thresholds[t]))
        throw json_error("thresholds must be [1, 2, 4]");
    const auto& k = doc.at("counts");
    const auto& tp = k.at("tp").array();
    if (tp.size() != rayiou_thresholds.size()) throw json_error("tp must have one list per threshold");
    rayiou_counts c{doc.at("frames").integer<std::int64_t>(0),
                    doc.at("origins").integer<std::int64_t>(0),
                    doc.at("evaluated_rays").integer<std::uint64_t>(),
                    counts_from_json(k.at("gt"), num_labels),
                    counts_from_json(k.at("pred"), num_labels),
                    {counts_from_json(tp[0], num_labels), counts_from_json(tp[1], num_labels),
                     counts_from_json(tp[2], num_labels)}};
    check_consistent(c, p.free_label, doc.at("rays").integer<std::uint64_t>());
    return rayiou_accumulator(p, grid, std::move(c));
  });
}

// Returns: the accumulator saved in a metrics file (rayiou_from_json).
inline rayiou_accumulator load_rayiou_json(const std::string& path) {
  return rayiou_from_json(read_metrics_file(path), path);
}

}  // namespace sphereocc
