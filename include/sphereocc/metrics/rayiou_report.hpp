// The text report of a RayIoU accumulator, as SparseOcc's main_rayiou prints
// it: per class RayIoU@1, @2, @4 in percent, their means, and RayIoU. An
// undefined figure (NaN: a class absent from the GT and predicted rays)
// prints as "-".
#pragma once

#include <cstdio>
#include <string>

#include "sphereocc/metrics/rayiou_accumulator.hpp"
#include "sphereocc/metrics/report.hpp"

namespace sphereocc {

// Returns: the report of the header, headed "<title>: rayiou (<protocol>
// labels), <n> frames, <m> origins, <k> evaluated rays".
inline std::string report_text(const rayiou_accumulator& acc, const std::string& title) {
  const protocol_spec& p = acc.protocol();
  const rayiou_figures f = acc.figures();
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%s: rayiou (%s labels), %lld frames, %lld origins, %llu evaluated rays\n\n",
                title.c_str(), std::string(name_of(p.kind)).c_str(), static_cast<long long>(acc.frames()),
                static_cast<long long>(acc.counts().origins),
                static_cast<unsigned long long>(acc.counts().evaluated_rays));
  out += line;
  std::snprintf(line, sizeof line, "%-24s %9s %9s %9s\n", "class", "RayIoU@1", "RayIoU@2", "RayIoU@4");
  out += line;
  for (std::size_t c = 0; c < p.class_names.size(); ++c) {
    std::snprintf(line, sizeof line, "%-24s %9s %9s %9s\n", p.class_names[c].c_str(), percent_text(f.iou[0][c]).c_str(),
                  percent_text(f.iou[1][c]).c_str(), percent_text(f.iou[2][c]).c_str());
    out += line;
  }
  std::snprintf(line, sizeof line, "%-24s %9s %9s %9s\n%-24s %9s\n", "mean", percent_text(f.rayiou_at[0]).c_str(),
                percent_text(f.rayiou_at[1]).c_str(), percent_text(f.rayiou_at[2]).c_str(), "RayIoU",
                percent_text(f.rayiou).c_str());
  out += line;
  return out;
}

}  // namespace sphereocc
