// The paper-style text report of an occupancy accumulator: per-class IoU,
// mIoU and GeoIoU in percent, then every non-empty partition (azimuth
// sectors, layer groups, reduced FoVs, major and fine scenes) with its frame
// count, mIoU and GeoIoU. An undefined figure (NaN: a class absent from GT
// and prediction, a partition without voxels) prints as "-".
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sphereocc/metrics/occupancy_accumulator.hpp"

namespace sphereocc {

// Returns: `fraction` as a percentage with two decimals, 6 characters wide;
// "   -  " for NaN.
inline std::string percent_text(double fraction) {
  if (std::isnan(fraction)) return "   -  ";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%6.2f", 100 * fraction);
  return buffer;
}

// Returns: the report of the header, headed "<title>: <protocol> protocol,
// <n> frames".
inline std::string report_text(const occupancy_accumulator& acc, const std::string& title) {
  const protocol_spec& p = acc.protocol();
  const iou_figures all = evaluate_iou(acc.counts().overall, p);
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %s protocol, %lld frames\n\n", title.c_str(),
                std::string(name_of(p.kind)).c_str(), static_cast<long long>(acc.frames()));
  out += line;
  std::snprintf(line, sizeof line, "%-24s %7s\n", "class", "IoU %");
  out += line;
  for (std::size_t c = 0; c < all.iou.size(); ++c) {
    std::snprintf(line, sizeof line, "%-24s %7s\n", p.class_names[c].c_str(), percent_text(all.iou[c]).c_str());
    out += line;
  }
  std::snprintf(line, sizeof line, "%-24s %7s\n%-24s %7s\n", "mIoU", percent_text(all.miou).c_str(), "GeoIoU",
                percent_text(all.geo_iou).c_str());
  out += line;
  auto section = [&](const char* heading, const std::vector<named_matrix>& entries) {
    if (entries.empty()) return;
    std::snprintf(line, sizeof line, "\n%-24s %7s %7s %7s\n", heading, "frames", "mIoU", "GeoIoU");
    out += line;
    for (const auto& e : entries) {
      const iou_figures f = evaluate_iou(e.confusion, p);
      std::snprintf(line, sizeof line, "%-24s %7lld %7s %7s\n", e.name.c_str(), static_cast<long long>(e.frames),
                    percent_text(f.miou).c_str(), percent_text(f.geo_iou).c_str());
      out += line;
    }
  };
  section("azimuth (deg)", acc.counts().azimuth);
  section("vertical (layers)", acc.counts().vertical);
  section("reduced FoV (region)", acc.counts().fov);
  std::vector<named_matrix> categories, scenes;
  for (auto& c : acc.scene_categories())
    if (c.frames > 0) categories.push_back(std::move(c));
  for (const auto& s : acc.counts().scenes)
    if (s.frames > 0) scenes.push_back(s);
  section("scene (major)", categories);
  section("scene (fine)", scenes);
  return out;
}

}  // namespace sphereocc
