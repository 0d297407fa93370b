#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/point_cloud.hpp"

namespace io = sphereocc::io;
using sphereocc::test::require_io_error;

namespace {

// The raw little-endian float32 bytes of `values`, as KITTI and nuScenes store them.
std::vector<std::byte> float_bytes(const std::vector<float>& values) {
  std::vector<std::byte> bytes(values.size() * 4);
  std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

}  // namespace

TEST_CASE("read_point_cloud_bin reads KITTI (4) and nuScenes (5) records") {
  sphereocc::test::scratch_dir dir;
  const unsigned seed = 5;
  INFO("seed " << seed);
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> coordinate(-80.0f, 80.0f);
  for (const std::size_t fields : {io::kitti_floats_per_point, io::nuscenes_floats_per_point}) {
    std::vector<float> values(1000 * fields);
    for (auto& v : values) v = coordinate(random);
    values[0] = std::numeric_limits<float>::quiet_NaN();  // kept as stored
    values[1] = std::numeric_limits<float>::infinity();
    const auto path = dir / ("cloud" + std::to_string(fields) + ".bin");
    sphereocc::test::write_bytes(path, float_bytes(values));

    const auto cloud = io::read_point_cloud_bin(path, fields);
    CHECK(cloud.size() == 1000);
    CHECK(cloud.floats_per_point == fields);
    CHECK(float_bytes(cloud.values) == float_bytes(values));
    CHECK(cloud.point(999)[fields - 1] == values.back());

    io::write_point_cloud_bin(dir / "copy.bin", cloud);
    CHECK(sphereocc::test::file_bytes(dir / "copy.bin") == float_bytes(values));
  }
}

TEST_CASE("point cloud files of the wrong size or record are rejected") {
  sphereocc::test::scratch_dir dir;
  const auto empty = dir / "empty.bin";
  sphereocc::test::write_bytes(empty, {});
  CHECK(io::read_point_cloud_bin(empty, 4).size() == 0);

  const auto odd = dir / "odd.bin";
  sphereocc::test::write_bytes(odd, std::vector<std::byte>(4 * 4 * 3));  // 3 KITTI points = 48 bytes
  CHECK(io::read_point_cloud_bin(odd, 4).size() == 3);
  require_io_error([&] { (void)io::read_point_cloud_bin(odd, 5); }, odd.string(),
                   "size 48 bytes is not a multiple of the 20-byte record");
  sphereocc::test::write_bytes(odd, std::vector<std::byte>(17));
  require_io_error([&] { (void)io::read_point_cloud_bin(odd, 4); }, odd.string(),
                   "not a multiple of the 16-byte record");
  CHECK_THROWS_AS(io::read_point_cloud_bin(odd, 0), std::invalid_argument);
  require_io_error([&] { (void)io::read_point_cloud_bin(dir / "none.bin", 4); }, (dir / "none.bin").string(),
                   "cannot open");

  const io::point_cloud broken{std::vector<float>(7), 4};
  require_io_error([&] { io::write_point_cloud_bin(dir / "w.bin", broken); }, (dir / "w.bin").string(),
                   "7 values are not whole points of 4 floats");
}

TEST_CASE("SemanticKITTI .label files: semantic label in the lower 16 bits") {
  sphereocc::test::scratch_dir dir;
  // Hand-made little-endian uint32s: 0x00050009 (instance 5, label 9), 0x0000ffff, 0x12340001.
  const auto made = dir / "made.label";
  sphereocc::test::write_bytes(
      made, sphereocc::test::to_bytes(std::string("\x09\x00\x05\x00\xff\xff\x00\x00\x01\x00\x34\x12", 12)));
  CHECK(io::read_point_labels(made) == std::vector<std::uint16_t>{9, 0xffff, 1});

  const std::vector<std::uint8_t> labels{0, 1, 9, 255};
  const auto written = dir / "w.label";
  io::write_point_labels(written, labels);
  CHECK(sphereocc::test::file_bytes(written) ==
        sphereocc::test::to_bytes(std::string("\0\0\0\0\x01\0\0\0\x09\0\0\0\xff\0\0\0", 16)));
  CHECK(io::read_point_labels(written) == std::vector<std::uint16_t>{0, 1, 9, 255});

  const auto empty = dir / "empty.label";
  io::write_point_labels(empty, {});
  CHECK(io::read_point_labels(empty).empty());
  const auto odd = dir / "odd.label";
  sphereocc::test::write_bytes(odd, std::vector<std::byte>(6));
  require_io_error([&] { (void)io::read_point_labels(odd); }, odd.string(),
                   "size 6 bytes is not a multiple of the 4-byte label");
  require_io_error([&] { (void)io::read_point_labels(dir / "none.label"); }, (dir / "none.label").string(),
                   "cannot open");
}
