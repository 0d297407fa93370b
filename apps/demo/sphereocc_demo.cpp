// sphereocc-demo: the whole system on one 360° frame made on the spot (or
// given): a synthetic scene's ERP image and LiDAR sweep, its ground truth,
// SphereOcc's prediction, both metric protocols, and the pictures.
//
//   sphereocc-demo --weights W.safetensors --out DIR [--seed N] [--category C] [--threads N]
//   sphereocc-demo --weights W.safetensors --out DIR --image pano.png [--range R]
//                  [--points sweep.bin [--labels sweep.label]] [--threads N]
//   (either form: [--config PRESET|cfg.json])
//
// The network's configuration comes from the weights file, or from --config
// (a preset name or a JSON file) when given; the scene is
// rendered at its input size and camera. Given inputs replace the scene: the
// image is any ERP panorama, of the whole sphere or of the range --range gives
// (full, spheriverse or MIN,MAX degrees), resampled to the network camera
// unless it has the network's size and no --range is given; the points are KITTI float32 records
// (x, y, z, intensity) in the camera's frame, the labels SemanticKITTI
// uint32s holding Spheriverse classes (0 unlabelled, 1..9, 255 ignore).
// Without labels there is no ground truth and no evaluation.
//
// Ground truth on the network's output grid: for a synthetic scene every
// voxel its geometry occupies (sim::voxelize_scene, what the shipped weights
// were trained to predict); for given inputs the labelled points voxelised
// (majority vote, unlabelled points ignored). Evaluation: the surroundocc
// protocol, and the occ3d protocol through unified_to_occ3d with the voxels
// in the camera's field of view as the camera mask (docs/metrics.md).
// Files in DIR: scene/ (sim/frame.hpp's files, synthetic scenes only),
// gt.npy and pred.npy (dense uint8 labels), report.txt, overlay.png, bev.png,
// csrr_gate.png (when the network has CSRR).
// Weights that are not known to be trained (model::network::trained) are
// announced as such: their prediction and metrics show the pipeline, not
// SphereOcc's accuracy.
// Usage errors print the problem and the usage and exit 2 (apps/cli.hpp);
// other errors print one line and exit 1.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <sphereocc/grid/voxelize.hpp>
#include <sphereocc/io.hpp>
#include <sphereocc/metrics/partitions.hpp>
#include <sphereocc/metrics/report.hpp>
#include <sphereocc/model/sphereocc.hpp>
#include <sphereocc/sim/frame.hpp>
#include <sphereocc/viz.hpp>

#include "../cli.hpp"
#include "../erp_input.hpp"
#include "../scene_category.hpp"

namespace {

using namespace sphereocc;
namespace fs = std::filesystem;

cli::tool demo_tool() {
  return {
      .name = "sphereocc-demo",
      .summary =
          "The whole system on one 360-degree frame: a synthetic scene made on the spot (or a given "
          "image, with points and labels), SphereOcc's prediction, both metric protocols, the pictures.",
      .commands = {
          {.options = {cli::text("--weights", "W.safetensors", "the network's weights").required(),
                       cli::text("--out", "DIR", "the directory of the files").required(),
                       cli::text("--config", "PRESET|cfg.json", "the configuration (default: the weights file's)"),
                       cli::whole("--seed", "N", "synthetic scene: its seed", 0, ULLONG_MAX, "1"),
                       cli::category_option(), cli::text("--image", "PANO", "a given ERP image instead (.png, .ppm)"),
                       cli::range_option("--range", "the given image's elevation range (default: full)"),
                       cli::text("--points", "FILE", "with --image: a KITTI .bin sweep in its frame"),
                       cli::text("--labels", "FILE", "with --points: their SemanticKITTI .label file"),
                       cli::threads_option(), cli::memory_option(model::options::default_max_bytes),
                       cli::precision_option()},
           .notes = "Files in DIR: scene/ (synthetic scenes), gt.npy, pred.npy, report.txt, overlay.png, "
                    "bev.png, csrr_gate.png (when the network has CSRR)."}}};
}

struct options {
  cli::arguments args;
  std::uint64_t seed = 1;
  sim::scene_kind category = sim::scene_kind::urban;
  std::size_t threads = 1;

  bool has(const char* key) const { return args.has(key); }
  const std::string& operator[](const char* key) const { return args.text(key); }
};

options parse_options(int argc, char** argv) {
  static const cli::tool tool = demo_tool();
  options o{cli::parse(tool, argc, argv)};
  if (o.has("--points") && !o.has("--image")) o.args.fail("--points goes with --image");
  if (o.has("--labels") && !o.has("--points")) o.args.fail("--labels goes with --points");
  if (o.has("--image") && (o.has("--seed") || o.has("--category")))
    o.args.fail("--seed and --category choose a synthetic scene; they do not go with --image");
  if (o.has("--range") && !o.has("--image")) o.args.fail("--range goes with --image");
  cli::range_of(o.args);
  o.seed = o.args.whole("--seed");
  o.category = cli::category_of(o.args);
  o.threads = cli::threads_of(o.args);
  return o;
}

// Per-stage progress lines: "[k/n] what ... 1.23 s".
class progress {
 public:
  explicit progress(int steps) : steps_(steps) {}
  void start(const std::string& what) {
    std::printf("[%d/%d] %s ...\n", ++step_, steps_, what.c_str());
    std::fflush(stdout);
    t0_ = std::chrono::steady_clock::now();
  }
  void done(const std::string& summary) const {
    std::printf("      %s (%.2f s)\n", summary.c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count());
    std::fflush(stdout);
  }

 private:
  int steps_, step_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

// The demo's inputs, from the simulator or from files.
struct inputs {
  io::image image;
  std::vector<float> points;         // 4 floats per point
  std::vector<std::uint8_t> labels;  // one per point, or empty
  std::vector<std::uint8_t> scene;   // the scene's dense labels on the output grid, synthetic scenes only
  std::string description;
};

inputs simulated(const options& o, const erp_camera& camera, const voxel_grid<>& grid, thread_pool& pool,
                 const fs::path& dir) {
  sim::frame_options fo;
  fo.seed = o.seed;
  fo.kind = o.category;
  fo.camera = camera;
  fo.max_bytes = cli::max_memory_of(o.args);
  sim::frame f = sim::simulate_frame(fo, pool);
  sim::write_frame(dir, f, fo);
  inputs in{std::move(f.view.image),
            std::move(f.sweep.points),
            std::move(f.sweep.labels),
            sim::voxelize_scene(f.scene, grid, fo.complete, pool),
            {}};
  in.description = std::string(name_of(o.category)) + " scene, seed " + std::to_string(o.seed) + ": " +
                   std::to_string(f.scene.primitives.size()) + " objects, " + std::to_string(in.labels.size()) +
                   " LiDAR points; files in " + dir.string() + "/";
  return in;
}

inputs from_files(const options& o, const erp_camera& camera, thread_pool& pool) {
  inputs in;
  auto [image, how] = cli::to_network_camera(io::read_image(o["--image"]), cli::range_of(o.args), camera, pool);
  in.image = std::move(image);
  in.image.pixels = io::rgb_samples(in.image, o["--image"]);
  in.image.channels = 3;
  in.description = o["--image"] + " (" + how + ")";
  if (o.has("--points")) {
    in.points = io::read_point_cloud_bin(o["--points"], io::kitti_floats_per_point).values;
    in.description += ", " + std::to_string(in.points.size() / 4) + " points from " + o["--points"];
  }
  if (o.has("--labels")) {
    const auto raw = io::read_point_labels(o["--labels"]);
    if (raw.size() != in.points.size() / 4)
      throw io::io_error(o["--labels"], std::to_string(raw.size()) + " labels for " +
                                            std::to_string(in.points.size() / 4) + " points");
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] > num_unified_classes && raw[i] != 255)
        throw io::io_error(o["--labels"], "label " + std::to_string(raw[i]) + " of point " + std::to_string(i) +
                                              " is not a Spheriverse class (0 unlabelled, 1..9, 255 ignore)");
      in.labels.push_back(static_cast<std::uint8_t>(raw[i] == 0 ? 255 : raw[i]));
    }
  }
  return in;
}

voxel_grid<> output_grid(const model::config& c) {
  const auto& r = c.point_cloud_range;
  return voxel_grid<>(c.output_size(), grid_range{{r[0], r[1], r[2]}, {r[3], r[4], r[5]}});
}

int run(const options& o) {
  const fs::path out = o["--out"];
  fs::create_directories(out);
  thread_pool pool(o.threads);
  progress step(5);
  std::printf("sphereocc demo: SphereOcc on a 360-degree frame, %zu threads\n\n", o.threads);

  step.start("loading SphereOcc from " + o["--weights"]);
  rt::weight_store weights(o["--weights"]);
  const model::config config =
      o.has("--config") ? model::config::load(o["--config"]) : model::network::config_of(weights);
  model::network net(
      config, weights,
      {.keep_gates = config.csrr, .max_bytes = cli::max_memory_of(o.args), .precision = cli::precision_of(o.args)},
      pool);
  const bool trained = model::network::trained(weights);
  const auto grid = output_grid(config);
  step.done(config.backbone_name() + ", input " + std::to_string(config.image_width) + "x" +
            std::to_string(config.image_height) + ", output " + std::to_string(grid.extent(0)) + "x" +
            std::to_string(grid.extent(1)) + "x" + std::to_string(grid.extent(2)) +
            "; weights: " + model::network::provenance_of(weights));
  if (!trained)
    std::printf(
        "      NOTE: these weights are not known to be trained. What follows shows the pipeline working;\n"
        "      the prediction and its metrics say nothing about SphereOcc's accuracy.\n");

  const erp_camera camera{config.image_width, config.image_height, config.phi_min, config.phi_max};
  step.start(o.has("--image") ? "reading the inputs" : "generating a synthetic scene, its ERP image and LiDAR sweep");
  const inputs in = o.has("--image") ? from_files(o, camera, pool) : simulated(o, camera, grid, pool, out / "scene");
  step.done(in.description);

  step.start("running SphereOcc");
  const rt::tensor input = net.preprocess(in.image.pixels, static_cast<std::int64_t>(in.image.width),
                                          static_cast<std::int64_t>(in.image.height), 3);
  const model::run_result result = net.run(input);
  const std::int64_t shape[] = {grid.extent(0), grid.extent(1), grid.extent(2)};
  io::write_npy<std::uint8_t>(out / "pred.npy", shape, result.labels);
  std::string stages;
  for (const auto& [stage, seconds] : net.stage_seconds())
    stages += (stages.empty() ? "" : ", ") + stage + " " + std::to_string(static_cast<int>(seconds * 1e3)) + " ms";
  step.done(stages + "; labels in " + (out / "pred.npy").string());

  std::vector<std::uint8_t> gt = in.scene;
  step.start(gt.empty() ? "evaluating against the ground truth voxelised from the LiDAR labels"
                        : "evaluating against the scene's complete ground truth (every voxel its geometry occupies)");
  if (gt.empty() && !in.labels.empty())
    gt =
        voxelize(grid, std::span<const float>(in.points), 4, std::span<const std::uint8_t>(in.labels), {}, pool).labels;
  if (gt.empty()) {
    step.done("no labelled points: no ground truth, no evaluation");
  } else {
    io::write_npy<std::uint8_t>(out / "gt.npy", shape, gt);
    occupancy_accumulator surroundocc(surroundocc_protocol(), grid);
    surroundocc.add({gt, result.labels});
    std::vector<std::uint8_t> gt3(gt.size()), pred3(gt.size());
    std::transform(gt.begin(), gt.end(), gt3.begin(), unified_to_occ3d);
    std::transform(result.labels.begin(), result.labels.end(), pred3.begin(), unified_to_occ3d);
    const auto mask = fov_region(grid, camera, reduced_fov{360, camera.vertical_fov() * 180 / std::numbers::pi});
    occupancy_accumulator occ3d(occ3d_protocol(), grid);
    occ3d.add({gt3, pred3, mask});
    const std::string title = trained ? "SphereOcc" : "SphereOcc with UNTRAINED weights";
    const std::string report = report_text(surroundocc, title) + "\n" + report_text(occ3d, title);
    io::write_file(out / "report.txt", report);
    const auto occupied = static_cast<std::size_t>(std::count_if(gt.begin(), gt.end(), [](auto l) { return l != 0; }));
    step.done(std::to_string(occupied) + " occupied GT voxels; report in " + (out / "report.txt").string());
    std::printf("\n%s\n", report.c_str());
  }

  step.start("drawing the pictures");
  std::vector<std::string> written;
  if (!in.points.empty()) {
    const auto overlay = viz::overlay_points(viz::canvas(in.image), camera, in.points, 4, in.labels,
                                             {.radius = 0, .depth_shade = true, .fade = 0.4, .greyscale = true});
    viz::write_png(out / "overlay.png", overlay.image);
    written.push_back("overlay.png (the ERP image with the LiDAR points by class)");
  }
  const std::string pred_title = trained ? "prediction" : "prediction (untrained weights)";
  std::vector<viz::bev_panel> panels;
  if (!gt.empty()) panels.push_back({gt, "ground truth"});
  panels.push_back({result.labels, pred_title});
  viz::write_png(out / "bev.png", viz::bev_figure(panels, grid, {.agreement = panels.size() == 2}));
  written.push_back(gt.empty() ? "bev.png (bird's-eye view of the prediction)"
                               : "bev.png (bird's-eye views: ground truth, prediction, agreement)");
  if (config.csrr) {
    const auto& g = config.grid_levels[0];
    const voxel_grid<> level({g[0], g[1], g[2]}, grid.range());
    // The gate [1][Z][Y][X][1] is in query order.
    const auto& gate = result.blocks.at("csrr_gate.0");
    const auto bins = viz::bin_gate(gate.values<float>(), level, {.order = voxel_order::query});
    viz::write_png(out / "csrr_gate.png", viz::gate_map(bins, {.layout = viz::gate_layout::polar}));
    written.push_back("csrr_gate.png (CSRR gate of level 0 by azimuth and range, mean over height)");
  }
  step.done("in " + out.string() + "/");
  for (const auto& w : written) std::printf("        %s\n", w.c_str());
  if (!trained)
    std::printf(
        "\nThe weights were untrained: the prediction above is a randomly initialised network's output.\n"
        "Convert a trained checkpoint with tools/reference/sphereocc_ref/convert.py for real predictions.\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const options o = parse_options(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-demo: %s\n", e.what());
    return 1;
  }
}
