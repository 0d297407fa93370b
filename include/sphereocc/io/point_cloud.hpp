// Point clouds as raw float32 .bin files (KITTI, nuScenes LiDAR sweeps).
//
// Format: no header; consecutive records of `floats_per_point` little-endian
// float32 values: 4 for KITTI (x, y, z, reflectance), 5 for nuScenes
// (x, y, z, intensity, ring index). Coordinates in the sensor frame, metres.
// Values are not checked: NaN and Inf are returned as stored (the geometry
// functions define what they do with them).
//
// Per-point labels as SemanticKITTI .label files: no header; one
// little-endian uint32 per point, in the order of the points: the lower 16
// bits are the semantic label, the upper 16 the instance id.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"

namespace sphereocc::io {

inline constexpr std::size_t kitti_floats_per_point = 4;
inline constexpr std::size_t nuscenes_floats_per_point = 5;

// Points as records of floats_per_point floats, point-major.
// Invariant: values.size() is a multiple of floats_per_point (≥ 1).
struct point_cloud {
  std::vector<float> values;
  std::size_t floats_per_point = kitti_floats_per_point;

  // Returns: the number of points.
  std::size_t size() const noexcept { return floats_per_point == 0 ? 0 : values.size() / floats_per_point; }
  // Returns: the floats of point i. Precondition: i < size().
  std::span<const float> point(std::size_t i) const noexcept {
    return std::span(values).subspan(i * floats_per_point, floats_per_point);
  }
};

// Reads a float32 point cloud .bin; an empty file is a cloud of 0 points.
// Returns: the points with the given record size.
// Throws: std::invalid_argument when floats_per_point is 0; io_error naming
// the file when it cannot be read or its size is not a multiple of the
// record size (4 · floats_per_point bytes).
inline point_cloud read_point_cloud_bin(const std::filesystem::path& path, std::size_t floats_per_point) {
  if (floats_per_point == 0) throw std::invalid_argument("read_point_cloud_bin: floats_per_point is 0");
  const mapped_file file(path);
  const auto bytes = file.bytes();
  const std::size_t record = floats_per_point * sizeof(float);
  if (bytes.size() % record != 0) {
    throw io_error(path.string(), "size " + std::to_string(bytes.size()) + " bytes is not a multiple of the " +
                                      std::to_string(record) + "-byte record of " + std::to_string(floats_per_point) +
                                      " float32 values");
  }
  point_cloud cloud{std::vector<float>(bytes.size() / sizeof(float)), floats_per_point};
  if (!bytes.empty()) std::memcpy(cloud.values.data(), bytes.data(), bytes.size());
  return cloud;
}

// Writes `cloud` as a float32 .bin (through a temporary file, renamed).
// Throws: io_error naming the file when cloud breaks its invariant or the
// file cannot be written.
inline void write_point_cloud_bin(const std::filesystem::path& path, const point_cloud& cloud) {
  if (cloud.floats_per_point == 0 || cloud.values.size() % cloud.floats_per_point != 0) {
    throw io_error(path.string(), std::to_string(cloud.values.size()) + " values are not whole points of " +
                                      std::to_string(cloud.floats_per_point) + " floats");
  }
  const std::array<std::span<const std::byte>, 1> pieces{std::as_bytes(std::span(cloud.values))};
  write_file(path, pieces);
}

// Reads a SemanticKITTI .label file; an empty file holds 0 labels.
// Returns: the semantic label (lower 16 bits) of every point; instance ids
// are dropped.
// Throws: io_error naming the file when it cannot be read or its size is not
// a multiple of 4 bytes.
inline std::vector<std::uint16_t> read_point_labels(const std::filesystem::path& path) {
  const mapped_file file(path);
  const auto bytes = file.bytes();
  if (bytes.size() % sizeof(std::uint32_t) != 0)
    throw io_error(path.string(),
                   "size " + std::to_string(bytes.size()) + " bytes is not a multiple of the 4-byte label");
  std::vector<std::uint32_t> raw(bytes.size() / sizeof(std::uint32_t));
  if (!bytes.empty()) std::memcpy(raw.data(), bytes.data(), bytes.size());
  return {raw.begin(), raw.end()};  // the conversion keeps the lower 16 bits
}

// Writes semantic labels as a SemanticKITTI .label file, instance ids 0
// (through a temporary file, renamed).
// Throws: io_error naming the file when it cannot be written.
inline void write_point_labels(const std::filesystem::path& path, std::span<const std::uint8_t> labels) {
  const std::vector<std::uint32_t> raw(labels.begin(), labels.end());
  const std::array<std::span<const std::byte>, 1> pieces{std::as_bytes(std::span(raw))};
  write_file(path, pieces);
}

}  // namespace sphereocc::io
