// Parameter counts of a SphereOcc weights file, by block, the way the paper
// (and the reference's count_parameters) counts them: every learned tensor,
// frozen BatchNorm weight and bias included, its running statistics not.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>

#include "sphereocc/runtime/weights.hpp"

namespace sphereocc::model {

// The blocks of the report; per-level blocks are also split by level.
inline constexpr const char* parameter_blocks[] = {"img_backbone",
                                                   "img_neck",
                                                   "pts_bbox_head.transfer_conv",
                                                   "pts_bbox_head.volume_embedding",
                                                   "pts_bbox_head.transformer",
                                                   "pts_bbox_head.csrr",
                                                   "pts_bbox_head.ser",
                                                   "pts_bbox_head.deblocks",
                                                   "pts_bbox_head.occ"};
inline constexpr const char* per_level_blocks[] = {"pts_bbox_head.transfer_conv", "pts_bbox_head.volume_embedding",
                                                   "pts_bbox_head.transformer", "pts_bbox_head.csrr",
                                                   "pts_bbox_head.ser"};

struct parameter_report {
  std::map<std::string, std::int64_t> blocks;  // block, and "<block>.<level>" for per-level blocks
  std::int64_t total = 0;
  std::int64_t buffers = 0;  // BN running statistics, not counted

  // Returns: the report as a table, millions to three decimals as the paper gives them.
  std::string table() const {
    std::string out;
    char line[128];
    std::snprintf(line, sizeof line, "%-42s %14s %9s\n", "block", "parameters", "M");
    out += line;
    for (const auto& [name, n] : blocks) {
      const auto dot = name.rfind('.');
      const bool level = dot != std::string::npos && dot + 1 < name.size() &&
                         name.find_first_not_of("0123456789", dot + 1) == std::string::npos;
      std::snprintf(line, sizeof line, "%s%-*s %14lld %9.3f\n", level ? "  " : "", level ? 40 : 42, name.c_str(),
                    static_cast<long long>(n), static_cast<double>(n) / 1e6);
      out += line;
    }
    std::snprintf(line, sizeof line, "%-42s %14lld %9.3f\n", "total", static_cast<long long>(total),
                  static_cast<double>(total) / 1e6);
    return out + line;
  }
};

inline bool is_bn_statistic(const std::string& name) {
  for (const char* s : {".running_mean", ".running_var", ".num_batches_tracked"}) {
    const std::string suffix(s);
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      return true;
  }
  return false;
}

// Returns: the parameter count of every tensor in the file by block.
// Tensors outside the known blocks are counted under "other".
inline parameter_report count_parameters(const io::safetensors_file& file) {
  parameter_report r;
  for (const char* b : parameter_blocks) r.blocks[b] = 0;
  for (const auto& t : file.tensors()) {
    const auto n = static_cast<std::int64_t>(t.size());
    if (is_bn_statistic(t.name)) {
      r.buffers += n;
      continue;
    }
    r.total += n;
    std::string block = "other";
    for (const char* b : parameter_blocks)
      if (t.name.rfind(std::string(b) + ".", 0) == 0) block = b;
    r.blocks[block] += n;
    for (const char* b : per_level_blocks) {
      const std::string prefix = std::string(b) + ".";
      if (t.name.rfind(prefix, 0) == 0)
        r.blocks[prefix + t.name.substr(prefix.size(), t.name.find('.', prefix.size()) - prefix.size())] += n;
    }
  }
  return r;
}

}  // namespace sphereocc::model
