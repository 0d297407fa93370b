// One simulated frame: a generated scene, its ERP image, a LiDAR sweep, the
// SurroundOcc-format ground truth voxelised from the sweep, the complete
// ground truth of the scene's geometry (sim/scene_voxels.hpp) with the
// camera's visibility mask, and the files that hold them.
//
// Frames: the scene's (sim/scene.hpp): LiDAR and camera at their poses (by
// default the origin), the ground sensor_height below. The ground truth uses
// docs/spec.md §3's default grid
// (occupancy_grid: 200 × 200 × 16 voxels of 0.5 m over [−50, 50]² × [−5, 3])
// and grid/voxelize.hpp's vote (most frequent label, ties to the smaller id).
//
// Files written by write_frame into a directory (created if missing; existing
// files of these names are replaced, each through a temporary file):
//   image.png     the ERP image, 8-bit RGB, camera.height × camera.width
//   classes.png   the class of every pixel, 8-bit grey, 0 = sky or masked
//   points.bin    the sweep, float32 little-endian x, y, z, intensity (KITTI)
//   points.label  one uint32 little-endian unified class id per point, in the
//                 order of points.bin (SemanticKITTI's layout; upper 16 bits 0)
//   gt.npy        int64 (N, 4) rows [i, j, k, label] of the occupied voxels,
//                 voxel indices, dense order (SurroundOcc's GT; no row has
//                 label 0, its "ignore", since every point has a class)
//   gt_complete.npy  the same format for every voxel the scene occupies
//   camera_mask.npy  uint8 (X, Y, Z), 1 where the camera sees the voxel
//                    (voxelize_scene's occupancy, camera_visibility)
//   scene.json    seed, category, camera, LiDAR, grid, counts and file names
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/json.hpp"
#include "sphereocc/geometry/erp.hpp"
#include "sphereocc/geometry/fov.hpp"
#include "sphereocc/grid/sparse.hpp"
#include "sphereocc/grid/voxel_grid.hpp"
#include "sphereocc/grid/voxelize.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/io/image.hpp"
#include "sphereocc/io/npy.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/io/point_cloud.hpp"
#include "sphereocc/sim/raycast.hpp"
#include "sphereocc/sim/render.hpp"
#include "sphereocc/sim/scene.hpp"
#include "sphereocc/sim/scene_voxels.hpp"
#include "sphereocc/sim/sweep.hpp"
#include "sphereocc/taxonomy/scene_taxonomy.hpp"

namespace sphereocc::sim {

// The "format" member of scene.json, and its version.
inline constexpr std::string_view frame_json_format = "sphereocc-sim-frame";
inline constexpr int frame_json_version = 1;

struct frame_options {
  std::uint64_t seed = 0;
  scene_kind kind = scene_kind::urban;
  scene_options scene{};
  erp_camera camera = erp_camera::spheriverse();
  render_options render{};
  lidar_options lidar{};
  scene_voxel_options complete{};
  // The most bytes simulate_frame may need (estimated_frame_bytes).
  std::uint64_t max_bytes = std::uint64_t{16} << 30;  // 16 GiB
};

struct frame {
  synthetic_scene scene;
  rendering view;
  lidar_sweep sweep;
  voxelization ground_truth;                // dense [x][y][z] labels and the point counts
  std::vector<std::int64_t> gt_rows;        // SurroundOcc sparse rows [i, j, k, label], 4 per voxel
  std::vector<std::uint8_t> complete;       // dense [x][y][z] labels of the scene's geometry
  std::vector<std::int64_t> complete_rows;  // the same as sparse rows
  std::vector<std::uint8_t> camera_mask;    // dense [x][y][z], 1 = seen by the camera
};

// Returns: an estimate of the bytes simulate_frame(options) holds at its
// peak: per pixel the image, classes and FoV mask bytes and the PNG
// encoder's copies (10 bytes), per LiDAR ray its point, label and compacted
// copy (40 bytes). Computed in double: absurd sizes never overflow.
inline double estimated_frame_bytes(const frame_options& options) {
  const double pixels = static_cast<double>(options.camera.width) * static_cast<double>(options.camera.height);
  const double columns = 360.0 / options.lidar.pattern.azimuth_step_deg;
  return 10 * pixels + 40 * static_cast<double>(options.lidar.pattern.beams) * columns;
}

// Returns: the frame of `options`: the same options give the same frame,
// whatever the pool's thread count.
// Throws std::invalid_argument as generate_scene, render_erp and
// simulate_lidar; std::length_error, before anything is allocated, when
// estimated_frame_bytes(options) exceeds options.max_bytes.
inline frame simulate_frame(const frame_options& options, thread_pool& pool = default_pool()) {
  options.lidar.pattern.validate();
  const double need = estimated_frame_bytes(options);
  if (!(need <= static_cast<double>(options.max_bytes)))
    throw std::length_error("simulate_frame: the frame needs about " + std::to_string(need / double(1 << 30)) +
                            " GiB, more than the limit of " +
                            std::to_string(double(options.max_bytes) / double(1 << 30)) +
                            " GiB (frame_options::max_bytes)");
  frame f;
  f.scene = generate_scene(options.seed, options.kind, options.scene);
  const raycaster rc(f.scene);
  f.view = render_erp(rc, options.camera, options.render, pool);
  f.sweep = simulate_lidar(rc, options.lidar, pool);
  const occupancy_grid grid;
  f.ground_truth = voxelize(grid, std::span<const float>(f.sweep.points), 4,
                            std::span<const std::uint8_t>(f.sweep.labels), {}, pool);
  f.gt_rows = dense_to_sparse(grid, f.ground_truth.labels);
  f.complete = voxelize_scene(f.scene, grid, options.complete, pool);
  f.complete_rows = dense_to_sparse(grid, f.complete);
  f.camera_mask = camera_visibility(grid, std::span<const std::uint8_t>(f.complete), options.camera,
                                    options.render.scene_from_camera, pool);
  return f;
}

namespace detail {
inline sphereocc::detail::json_array json_triple(double a, double b, double c) { return {a, b, c}; }
// A pose as the rows of its 4 × 4 matrix.
inline sphereocc::detail::json_array json_pose(const pose3<double>& pose) {
  sphereocc::detail::json_array rows;
  for (int r = 0; r < 4; ++r)
    rows.push_back(sphereocc::detail::json_array{pose(r, 0), pose(r, 1), pose(r, 2), pose(r, 3)});
  return rows;
}

inline sphereocc::detail::json_value frame_json(const frame& f, const frame_options& o) {
  using sphereocc::detail::json_array;
  using sphereocc::detail::json_object;
  using sphereocc::detail::json_value;
  const occupancy_grid grid;
  const auto& cat = scene_category_by_id(scene_kind_category(o.kind));
  json_object camera{{"model", "erp"},
                     {"width", o.camera.width},
                     {"height", o.camera.height},
                     {"phi_min", o.camera.phi_min},
                     {"phi_max", o.camera.phi_max},
                     {"scene_from_camera", json_pose(o.render.scene_from_camera)},
                     {"pixel_centres", "(j + 0.5, i + 0.5)"}};
  if (o.render.fov)
    camera.emplace_back("fov", json_object{{"horizontal_deg", o.render.fov->horizontal_deg},
                                           {"vertical_deg", o.render.fov->vertical_deg}});
  else camera.emplace_back("fov", json_value());
  const auto& p = o.lidar.pattern;
  json_object lidar{{"scene_from_sensor", json_pose(o.lidar.scene_from_sensor)},
                    {"beams", p.beams},
                    {"min_elevation_deg", p.min_elevation_deg},
                    {"max_elevation_deg", p.max_elevation_deg},
                    {"azimuth_step_deg", p.azimuth_step_deg},
                    {"min_range", o.lidar.min_range},
                    {"max_range", o.lidar.max_range},
                    {"rays", f.sweep.total_rays},
                    {"points", f.sweep.size()},
                    {"misses", f.sweep.misses}};
  json_object grid_json{{"extents", json_array{grid.extent(0), grid.extent(1), grid.extent(2)}},
                        {"min", json_triple(grid.range().min[0], grid.range().min[1], grid.range().min[2])},
                        {"max", json_triple(grid.range().max[0], grid.range().max[1], grid.range().max[2])},
                        {"voxel_size", json_triple(grid.voxel_size()[0], grid.voxel_size()[1], grid.voxel_size()[2])},
                        {"occupied_voxels", f.gt_rows.size() / 4},
                        {"complete_occupied_voxels", f.complete_rows.size() / 4},
                        {"camera_seen_voxels", static_cast<std::int64_t>(std::count(
                                                   f.camera_mask.begin(), f.camera_mask.end(), std::uint8_t{1}))},
                        {"complete_samples_per_axis", o.complete.samples_per_axis},
                        {"points_in_grid", f.ground_truth.in_grid},
                        {"points_outside", f.ground_truth.outside}};
  json_array class_list;
  for (const auto& c : unified_classes)
    class_list.push_back(json_object{{"id", c.id},
                                     {"name", std::string(c.name)},
                                     {"colour", json_array{int{c.colour.r}, int{c.colour.g}, int{c.colour.b}}}});
  return json_object{
      {"format", std::string(frame_json_format)},
      {"version", frame_json_version},
      {"seed", o.seed},
      {"category", std::string(name_of(o.kind))},
      {"category_id", cat.id},
      {"category_name", std::string(cat.name)},
      {"frame", "LiDAR: x forward, y left, z up, metres; camera and LiDAR at their scene poses (4 x 4 rows)"},
      {"sensor_height", o.scene.sensor_height},
      {"ground_z", f.scene.ground_z},
      {"primitives", f.scene.primitives.size()},
      {"camera", camera},
      {"lidar", lidar},
      {"grid", grid_json},
      {"classes", class_list},
      {"files", json_object{{"image", "image.png"},
                            {"classes", "classes.png"},
                            {"points", "points.bin"},
                            {"labels", "points.label"},
                            {"ground_truth", "gt.npy"},
                            {"complete_ground_truth", "gt_complete.npy"},
                            {"camera_mask", "camera_mask.npy"}}}};
}
}  // namespace detail

// Writes the files of the header into `dir`.
// Throws io::io_error naming the file or directory that cannot be written.
inline void write_frame(const std::filesystem::path& dir, const frame& f, const frame_options& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw io::io_error(dir.string(), "cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
  io::write_png(dir / "image.png", f.view.image);
  io::write_png(dir / "classes.png", io::image{f.view.image.width, f.view.image.height, 1, f.view.classes});
  io::write_point_cloud_bin(dir / "points.bin", io::point_cloud{f.sweep.points, io::kitti_floats_per_point});
  io::write_point_labels(dir / "points.label", f.sweep.labels);
  const std::array<std::int64_t, 2> shape{static_cast<std::int64_t>(f.gt_rows.size() / 4), 4};
  io::write_npy(dir / "gt.npy", std::span<const std::int64_t>(shape), std::span<const std::int64_t>(f.gt_rows));
  const std::array<std::int64_t, 2> complete_shape{static_cast<std::int64_t>(f.complete_rows.size() / 4), 4};
  io::write_npy(dir / "gt_complete.npy", std::span<const std::int64_t>(complete_shape),
                std::span<const std::int64_t>(f.complete_rows));
  const occupancy_grid grid;
  const std::array<std::int64_t, 3> mask_shape{grid.extent(0), grid.extent(1), grid.extent(2)};
  io::write_npy(dir / "camera_mask.npy", std::span<const std::int64_t>(mask_shape),
                std::span<const std::uint8_t>(f.camera_mask));
  const std::string text = sphereocc::detail::json_text(detail::frame_json(f, options));
  io::write_file(dir / "scene.json", text);
}

}  // namespace sphereocc::sim
