// Per-frame ego poses, the input RayIoU's temporal ray origins are made from
// (metrics/temporal_origins.hpp).
//
// Format (JSON, format "sphereocc-ego-poses", version 1):
//   {"format": "sphereocc-ego-poses", "version": 1,
//    "frames": [{"key": "<frame key>", "scene": "<scene id>",
//                "timestamp": <integer, e.g. nuScenes' microseconds>,
//                "ego_to_global": [[4 numbers] × 4],
//                "lidar_to_ego": [[4 numbers] × 4]}, ...]}
// - Matrices are row-major rigid transforms: the point p in the source frame
//   is M · [p; 1] in the target frame (nuScenes' ego2global and lidar2ego, as
//   upstream's trans_matrix builds them from translation and quaternion).
//   "lidar_to_ego" may be left out: identity (the origins are then the ego
//   positions themselves).
// - key: the frame key of the evaluation (the Occ3D sample token, the file
//   name up to its first '.'); scene: any string; frames of a scene are
//   ordered by timestamp. Other members are ignored.
// - Checked as hostile: the file at most max_ego_pose_bytes; key non-empty and
//   unique; timestamps unique within a scene; every entry finite with
//   magnitude ≤ 1e9; the last row exactly [0, 0, 0, 1]; the rotation
//   orthonormal (|R Rᵀ − I| ≤ 1e-6 per entry) with determinant +1 (within
//   1e-6). Every problem is an io_error "<file>: frame <i>: <problem>".
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sphereocc/detail/json.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"

namespace sphereocc::io {

inline constexpr std::string_view ego_pose_format = "sphereocc-ego-poses";
// About 600 bytes a frame: room for a few hundred thousand frames.
inline constexpr std::size_t max_ego_pose_bytes = std::size_t{256} << 20;

using rigid_matrix = std::array<double, 16>;  // row-major 4 × 4

inline constexpr rigid_matrix identity_matrix{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct ego_pose {
  std::string key;
  std::string scene;
  std::int64_t timestamp = 0;
  rigid_matrix ego_to_global = identity_matrix;
  rigid_matrix lidar_to_ego = identity_matrix;
  friend bool operator==(const ego_pose&, const ego_pose&) = default;
};

namespace detail {
inline rigid_matrix rigid_from_json(const sphereocc::detail::json_value& v, const char* what) {
  using sphereocc::detail::json_error;
  const auto& rows = v.array();
  if (rows.size() != 4) throw json_error(std::string(what) + " must have 4 rows");
  rigid_matrix m{};
  for (std::size_t r = 0; r < 4; ++r) {
    const auto& row = rows[r].array();
    if (row.size() != 4) throw json_error(std::string(what) + " row " + std::to_string(r) + " must have 4 numbers");
    for (std::size_t c = 0; c < 4; ++c) {
      const double x = row[c].real();
      if (!(std::abs(x) <= 1e9))
        throw json_error(std::string(what) + "[" + std::to_string(r) + "][" + std::to_string(c) +
                         "] is not a finite number of magnitude at most 1e9");
      m[4 * r + c] = x;
    }
  }
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
    throw json_error(std::string(what) + "'s last row is not [0, 0, 0, 1]");
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) {
      const double dot = m[4 * i] * m[4 * j] + m[4 * i + 1] * m[4 * j + 1] + m[4 * i + 2] * m[4 * j + 2];
      if (!(std::abs(dot - (i == j ? 1.0 : 0.0)) <= 1e-6))
        throw json_error(std::string(what) + "'s rotation is not orthonormal");
    }
  const double det =
      m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) + m[2] * (m[4] * m[9] - m[5] * m[8]);
  if (!(std::abs(det - 1) <= 1e-6)) throw json_error(std::string(what) + "'s rotation is a reflection");
  return m;
}
}  // namespace detail

// Returns: the frames of a pose document, in its order.
// Throws io_error "<source>: <problem>" for anything the header rules out.
inline std::vector<ego_pose> parse_ego_poses(std::string_view text, const std::string& source) {
  using namespace sphereocc::detail;
  const json_value doc = [&] {
    try {
      return parse_json(text);
    } catch (const std::runtime_error& e) {
      throw io_error(source, e.what());
    }
  }();
  std::vector<ego_pose> out;
  std::set<std::string> keys;
  std::set<std::pair<std::string, std::int64_t>> times;
  std::string where;  // "frame <i>: " while a frame is read
  try {
    if (doc.at("format").string() != ego_pose_format) throw json_error("format is not sphereocc-ego-poses");
    if (doc.at("version").integer<int>() != 1) throw json_error("unsupported version");
    const auto& frames = doc.at("frames").array();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      where = "frame " + std::to_string(i) + ": ";
      const auto& f = frames[i];
      ego_pose p;
      p.key = f.at("key").string();
      p.scene = f.at("scene").string();
      p.timestamp = f.at("timestamp").integer<std::int64_t>();
      p.ego_to_global = detail::rigid_from_json(f.at("ego_to_global"), "ego_to_global");
      const auto& o = f.as<json_object>("an object");
      for (const auto& [k, v] : o)
        if (k == "lidar_to_ego") p.lidar_to_ego = detail::rigid_from_json(v, "lidar_to_ego");
      if (p.key.empty()) throw json_error("empty key");
      if (!keys.insert(p.key).second) throw json_error("key '" + p.key + "' appears twice");
      if (!times.insert({p.scene, p.timestamp}).second)
        throw json_error("scene '" + p.scene + "' has two frames at timestamp " + std::to_string(p.timestamp));
      out.push_back(std::move(p));
    }
  } catch (const json_error& e) {
    throw io_error(source, where + e.what());
  }
  return out;
}

// Reads a pose file (header).
// Throws io_error naming the file when it cannot be read, exceeds
// max_ego_pose_bytes or breaks the format.
inline std::vector<ego_pose> read_ego_poses(const std::filesystem::path& path) {
  const mapped_file file(path);
  const auto bytes = file.bytes();
  if (bytes.size() > max_ego_pose_bytes)
    throw io_error(path.string(),
                   std::to_string(bytes.size()) + " bytes exceed the limit of " + std::to_string(max_ego_pose_bytes));
  return parse_ego_poses(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path.string());
}

}  // namespace sphereocc::io
