// sphereocc-sim: generates one synthetic frame (sim/frame.hpp): a procedural
// scene of a major category, its ERP image, a LiDAR sweep and the
// SurroundOcc-format ground truth, written as standard files.
//
// Options: `sphereocc-sim --help`, written from the table below (the
// defaults are sim::frame_options'). Files in DIR: image.png,
// classes.png, points.bin, points.label, gt.npy, scene.json (docs/sim.md).
// Prints one line per stage with its time unless --quiet, then the files.
// Usage errors print the problem and the usage and exit 2 (apps/cli.hpp);
// a file that cannot be written prints one line naming it and exits 1.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <string>

#include <sphereocc/core/thread_pool.hpp>
#include <sphereocc/sim/frame.hpp>

#include "../cli.hpp"
#include "../scene_category.hpp"

namespace {

using namespace sphereocc;

// The options, their defaults those of sim::frame_options.
cli::tool sim_tool() {
  const sim::frame_options d;
  return {
      .name = "sphereocc-sim",
      .summary =
          "Generates one synthetic frame: a procedural scene, its ERP image, a LiDAR sweep and the ground truth.",
      .commands = {
          {.options = {cli::text("--out", "DIR", "the directory of the files").required(),
                       cli::whole("--seed", "N", "the scene's seed", 0, ULLONG_MAX, std::to_string(d.seed)),
                       cli::category_option(),
                       cli::whole("--width", "W", "image width in pixels", 1, 32768, std::to_string(d.camera.width)),
                       cli::whole("--height", "H", "image height in pixels", 1, 32768, std::to_string(d.camera.height)),
                       cli::text("--fov", "H,V",
                                 "the reduced field of view in degrees, 0 < H <= 360 and V > 0 (default: full)"),
                       cli::whole("--beams", "B", "LiDAR beams", 1, 4096, std::to_string(d.lidar.pattern.beams)),
                       cli::number("--azimuth-step", "DEG", "LiDAR azimuth step in degrees; must divide 360",
                                   cli::number_text(d.lidar.pattern.azimuth_step_deg), 0, 360, true),
                       cli::number("--max-range", "M", "LiDAR range in metres", cli::number_text(d.lidar.max_range), 0,
                                   std::numeric_limits<double>::infinity(), true),
                       cli::threads_option(), cli::memory_option(d.max_bytes),
                       cli::flag("--quiet", "print nothing but errors")},
           .notes =
               "Files in DIR: image.png, classes.png, points.bin, points.label, gt.npy, scene.json (docs/sim.md)."}}};
}

struct options {
  sim::frame_options frame;
  std::string out;
  std::size_t threads = 1;
  bool quiet = false;
};

options parse_options(int argc, char** argv) {
  static const cli::tool tool = sim_tool();
  const cli::arguments a = cli::parse(tool, argc, argv);
  options o;
  o.out = a.text("--out");
  o.frame.seed = a.whole("--seed");
  o.frame.kind = cli::category_of(a);
  o.frame.camera.width = static_cast<std::int64_t>(a.whole("--width"));
  o.frame.camera.height = static_cast<std::int64_t>(a.whole("--height"));
  const auto fov = a.convert("--fov", cli::parse_pair, "H,V in degrees");
  if (fov) {
    if (!((*fov)[0] > 0 && (*fov)[0] <= 360 && (*fov)[1] > 0))
      a.fail("--fov needs 0 < H <= 360 and V > 0, got '" + a.text("--fov") + "'");
    o.frame.render.fov = reduced_fov{(*fov)[0], (*fov)[1]};
  }
  o.frame.lidar.pattern.beams = a.whole("--beams");
  o.frame.lidar.pattern.azimuth_step_deg = a.number("--azimuth-step");
  o.frame.lidar.max_range = a.number("--max-range");
  o.threads = cli::threads_of(a);
  o.frame.max_bytes = cli::max_memory_of(a);
  o.quiet = a.has("--quiet");
  try {
    o.frame.lidar.pattern.validate();
  } catch (const std::invalid_argument& e) {
    a.fail(std::string("--azimuth-step: ") + e.what());
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const options o = parse_options(argc, argv);
  try {
    thread_pool pool(o.threads);
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    const auto say = [&](const char* what) {
      if (!o.quiet) std::printf("%-44s %7.2f s\n", what, std::chrono::duration<double>(clock::now() - start).count());
      std::fflush(stdout);
    };
    const sim::frame f = sim::simulate_frame(o.frame, pool);
    say(("simulated " + std::string(name_of(o.frame.kind)) + " seed " + std::to_string(o.frame.seed)).c_str());
    sim::write_frame(o.out, f, o.frame);
    say("wrote the files");
    if (!o.quiet) {
      std::printf(
          "scene: %zu primitives; image %lld x %lld; %zu points of %zu rays (%zu misses); %zu occupied voxels\n",
          f.scene.primitives.size(), static_cast<long long>(o.frame.camera.width),
          static_cast<long long>(o.frame.camera.height), f.sweep.size(), f.sweep.total_rays, f.sweep.misses,
          f.gt_rows.size() / 4);
      std::printf("files in %s: image.png classes.png points.bin points.label gt.npy scene.json\n", o.out.c_str());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-sim: %s\n", e.what());
    return 1;
  }
}
