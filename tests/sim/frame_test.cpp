#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "sphereocc/detail/json.hpp"
#include "sphereocc/grid/sparse.hpp"
#include "sphereocc/io/npy.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/io/point_cloud.hpp"
#include "sphereocc/sim/frame.hpp"

using namespace sphereocc;
using namespace sphereocc::sim;
namespace fs = std::filesystem;

namespace {
std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A fresh temporary directory, removed at scope exit.
struct temp_dir {
  fs::path path;
  explicit temp_dir(const std::string& name) : path(fs::temp_directory_path() / ("sphereocc_sim_" + name)) {
    fs::remove_all(path);
  }
  ~temp_dir() { fs::remove_all(path); }
};

frame_options small_options(std::uint64_t seed, scene_kind kind) {
  frame_options o;
  o.seed = seed;
  o.kind = kind;
  o.camera = {312, 64};
  o.lidar.pattern.beams = 32;
  o.lidar.pattern.azimuth_step_deg = 0.5;
  return o;
}

const char* const file_names[] = {"image.png", "classes.png",     "points.bin",      "points.label",
                                  "gt.npy",    "gt_complete.npy", "camera_mask.npy", "scene.json"};
}  // namespace

TEST_CASE("write_frame's files read back through the io readers", "[frame]") {
  const frame_options o = small_options(21, scene_kind::functional);
  const frame f = simulate_frame(o);
  temp_dir dir("roundtrip");
  write_frame(dir.path / "nested" / "frame", f, o);
  const fs::path d = dir.path / "nested" / "frame";

  const io::image image = io::read_png(d / "image.png");
  CHECK(image.width == 312);
  CHECK(image.height == 64);
  CHECK(image.channels == 3);
  CHECK(image.pixels == f.view.image.pixels);
  const io::image classes = io::read_png(d / "classes.png");
  CHECK(classes.channels == 1);
  CHECK(classes.pixels == f.view.classes);

  const io::point_cloud cloud = io::read_point_cloud_bin(d / "points.bin", 4);
  REQUIRE(cloud.size() == f.sweep.size());
  CHECK(std::memcmp(cloud.values.data(), f.sweep.points.data(), 4 * f.sweep.points.size()) == 0);
  CHECK(bytes_of(d / "points.label").size() == 4 * f.sweep.size());  // uint32, instance ids 0
  const auto labels = io::read_point_labels(d / "points.label");
  CHECK(std::equal(labels.begin(), labels.end(), f.sweep.labels.begin(), f.sweep.labels.end()));

  const io::npy_array gt = io::read_npy(d / "gt.npy");
  REQUIRE(gt.type == dtype::i64);
  REQUIRE(gt.shape.rank() == 2);
  CHECK(gt.shape[1] == 4);
  CHECK(gt.shape[0] > 100);
  // The rows are SurroundOcc's: back to the dense volume that voxelize made.
  const occupancy_grid grid;
  CHECK(sparse_to_dense(grid, gt.values<std::int64_t>()) == f.ground_truth.labels);
  const auto again =
      voxelize(grid, std::span<const float>(cloud.values), 4, std::span<const std::uint8_t>(f.sweep.labels));
  CHECK(again.labels == f.ground_truth.labels);
  for (std::size_t r = 0; r < static_cast<std::size_t>(gt.shape[0]); ++r) {
    const std::int64_t label = gt.values<std::int64_t>()[4 * r + 3];
    REQUIRE(label >= 1);
    REQUIRE(label <= 9);
  }

  const auto doc = sphereocc::detail::parse_json(bytes_of(d / "scene.json"));
  CHECK(doc.at("format").string() == "sphereocc-sim-frame");
  CHECK(doc.at("version").integer<int>() == 1);
  CHECK(doc.at("seed").integer<std::uint64_t>() == 21);
  CHECK(doc.at("category").string() == "functional");
  CHECK(doc.at("category_id").integer<int>() == scene_kind_category(scene_kind::functional));
  CHECK(doc.at("camera").at("width").integer<int>() == 312);
  CHECK(doc.at("camera").at("phi_min").real() == -0.815);
  CHECK(doc.at("camera").at("fov").is_null());
  CHECK(doc.at("lidar").at("beams").integer<int>() == 32);
  CHECK(doc.at("lidar").at("points").integer<std::size_t>() == f.sweep.size());
  CHECK(doc.at("lidar").at("misses").integer<std::size_t>() == f.sweep.misses);
  CHECK(doc.at("grid").at("occupied_voxels").integer<std::int64_t>() == gt.shape[0]);
  CHECK(doc.at("grid").at("voxel_size").array()[2].real() == 0.5);
  CHECK(doc.at("classes").array().size() == 9);
  CHECK(doc.at("files").at("ground_truth").string() == "gt.npy");

  // The complete ground truth: every voxel of the scene's geometry, the
  // sweep's voxels among them; the camera mask is 0/1 and sees part of it.
  const io::npy_array complete = io::read_npy(d / "gt_complete.npy");
  REQUIRE(complete.type == dtype::i64);
  const auto dense = sparse_to_dense(grid, complete.values<std::int64_t>());
  CHECK(dense == voxelize_scene(f.scene, grid));
  CHECK(complete.shape[0] > gt.shape[0]);
  CHECK(doc.at("grid").at("complete_occupied_voxels").integer<std::int64_t>() == complete.shape[0]);
  const io::npy_array mask = io::read_npy(d / "camera_mask.npy");
  REQUIRE(mask.type == dtype::u8);
  CHECK(mask.shape == sphereocc::shape{200, 200, 16});
  const auto mask_values = mask.values<std::uint8_t>();
  CHECK(std::equal(mask_values.begin(), mask_values.end(), f.camera_mask.begin(), f.camera_mask.end()));
  std::int64_t seen = 0;
  for (const auto m : f.camera_mask) {
    REQUIRE(m <= 1);
    seen += m;
  }
  CHECK(seen == doc.at("grid").at("camera_seen_voxels").integer<std::int64_t>());
  CHECK(seen > complete.shape[0] / 10);
  CHECK(doc.at("camera").at("scene_from_camera").array().size() == 4);
}

TEST_CASE("frames are deterministic: same seed, same bytes at any thread count; other seeds differ", "[frame]") {
  temp_dir dir("determinism");
  const frame_options o = small_options(5, scene_kind::urban);
  thread_pool one(1), two(2);
  write_frame(dir.path / "a", simulate_frame(o, one), o);
  write_frame(dir.path / "b", simulate_frame(o, two), o);
  frame_options other = o;
  other.seed = 6;
  write_frame(dir.path / "c", simulate_frame(other, two), other);
  for (const char* name : file_names) {
    INFO(name);
    const std::string a = bytes_of(dir.path / "a" / name);
    CHECK(!a.empty());
    CHECK(a == bytes_of(dir.path / "b" / name));
    CHECK(a != bytes_of(dir.path / "c" / name));
  }
}

TEST_CASE("write_frame reports directories it cannot create; a reduced FoV is recorded", "[frame]") {
  temp_dir dir("errors");
  fs::create_directories(dir.path);
  std::ofstream(dir.path / "file") << "x";
  frame_options o = small_options(1, scene_kind::rural);
  o.render.fov = reduced_fov{180, 76.7};
  const frame f = simulate_frame(o);
  CHECK_THROWS_AS(write_frame(dir.path / "file" / "sub", f, o), io::io_error);
  write_frame(dir.path / "ok", f, o);
  const auto doc = sphereocc::detail::parse_json(bytes_of(dir.path / "ok" / "scene.json"));
  CHECK(doc.at("camera").at("fov").at("horizontal_deg").real() == 180);
  frame_options bad = o;
  bad.camera.width = 0;
  CHECK_THROWS_AS(simulate_frame(bad), std::invalid_argument);
}

TEST_CASE("simulate_frame rejects absurd sizes before it allocates", "[frame][limits]") {
  frame_options o;
  o.camera.width = 32768;
  o.camera.height = 32768;
  o.lidar.pattern.beams = 4096;
  o.lidar.pattern.azimuth_step_deg = 0.001;  // 1.5 · 10^9 rays
  CHECK(estimated_frame_bytes(o) > static_cast<double>(o.max_bytes));
  CHECK_THROWS_AS(simulate_frame(o), std::length_error);
  CHECK_THROWS_WITH(simulate_frame(o), Catch::Contains("GiB, more than the limit"));
  // The limit is the caller's: the default frame fits, a tiny limit does not.
  frame_options small;
  CHECK(estimated_frame_bytes(small) < static_cast<double>(small.max_bytes));
  small.max_bytes = 1000;
  CHECK_THROWS_AS(simulate_frame(small), std::length_error);
}
