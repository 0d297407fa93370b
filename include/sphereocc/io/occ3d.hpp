// Occ3D ground truth: the labels.npz of each Occ3D-nuScenes frame.
//
// The archive holds exactly three uint8 arrays of shape (200, 200, 16),
// indexed [x][y][z] in C order: `semantics` (class ids; 17 = free in
// Occ3D-nuScenes), `mask_lidar` and `mask_camera` (1 = observed). The reader
// checks names, dtypes and shapes, not the values: the evaluation protocol
// (metrics) decides what a label means.
// Needs zlib: link ZLIB::ZLIB.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "sphereocc/io/error.hpp"
#include "sphereocc/io/npz.hpp"

namespace sphereocc::io {

// Grid extents of Occ3D labels, [x][y][z].
inline constexpr std::int64_t occ3d_extent_x = 200, occ3d_extent_y = 200, occ3d_extent_z = 16;

struct occ3d_labels {
  std::vector<std::uint8_t> semantics;    // 200·200·16, [x][y][z] C order
  std::vector<std::uint8_t> mask_lidar;   // likewise
  std::vector<std::uint8_t> mask_camera;  // likewise
};

// Reads an Occ3D labels.npz.
// Returns: the three arrays, element values as stored.
// Throws: io_error naming the file when it is not a valid .npz (see
// read_npz), when a member is missing or an extra one is present, or when a
// member is not u8 of shape [200, 200, 16].
inline occ3d_labels read_occ3d_labels(const std::filesystem::path& path, const npz_limits& limits = {}) {
  auto arrays = read_npz(path, limits);
  const std::string name = path.string();
  const sphereocc::shape expected{occ3d_extent_x, occ3d_extent_y, occ3d_extent_z};
  const auto take = [&](const std::string& key) {
    const auto it = arrays.find(key);
    if (it == arrays.end()) throw io_error(name, "Occ3D labels: missing member '" + key + "'");
    const npy_array& a = it->second;
    if (a.type != dtype::u8 || a.shape != expected) {
      throw io_error(name, "Occ3D labels: member '" + key + "' is " + std::string(name_of(a.type)) + " " +
                               a.shape.str() + ", not u8 " + expected.str());
    }
    const auto values = a.values<std::uint8_t>();
    std::vector<std::uint8_t> out(values.begin(), values.end());
    arrays.erase(it);
    return out;
  };
  occ3d_labels labels{take("semantics"), take("mask_lidar"), take("mask_camera")};
  if (!arrays.empty()) throw io_error(name, "Occ3D labels: unexpected member '" + arrays.begin()->first + "'");
  return labels;
}

}  // namespace sphereocc::io
