// sphereocc-sim: generates one synthetic frame (sim/frame.hpp): a procedural
// scene of a major category, its ERP image, a LiDAR sweep and the
// SurroundOcc-format ground truth, written as standard files.
//
//   sphereocc-sim --out DIR [--seed N] [--category urban|expressway|functional|structural|rural]
//                 [--width W] [--height H] [--fov H,V] [--beams B] [--azimuth-step DEG]
//                 [--max-range M] [--threads N] [--quiet]
//
// Defaults: seed 0, urban, 2496 × 512 (the network input of docs/spec.md §4), full
// FoV, 128 beams over [−25°, +15°] at 0.2°, 120 m. Files in DIR: image.png,
// classes.png, points.bin, points.label, gt.npy, scene.json (docs/sim.md).
// Prints one line per stage with its time unless --quiet, then the files.
// Usage errors print the problem and the usage and exit 2; a file that
// cannot be written prints one line naming it and exits 1.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <sphereocc/core/thread_pool.hpp>
#include <sphereocc/sim/frame.hpp>

#include "../cli.hpp"

namespace {

using namespace sphereocc;

constexpr const char* usage_text =
    "usage: sphereocc-sim --out DIR [--seed N] [--category urban|expressway|functional|structural|rural]\n"
    "                     [--width W] [--height H] [--fov H,V] [--beams B] [--azimuth-step DEG]\n"
    "                     [--max-range M] [--threads N] [--quiet]\n";

[[noreturn]] void usage(const std::string& problem) { cli::usage_exit("sphereocc-sim", usage_text, problem); }

struct options {
  sim::frame_options frame;
  std::string out;
  std::size_t threads = default_thread_count();
  bool quiet = false;
};

// Returns: text as an unsigned decimal integer in [lo, hi], else a usage error.
unsigned long long parse_integer(const std::string& text, const std::string& what, unsigned long long lo,
                                 unsigned long long hi) {
  return cli::unsigned_argument("sphereocc-sim", usage_text, what, text, lo, hi);
}

double parse_real(const std::string& text, const std::string& what) {
  if (const auto v = cli::parse_finite(text)) return *v;
  usage(what + " needs a finite number, got '" + text + "'");
}

options parse_options(int argc, char** argv) {
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::fputs(usage_text, stdout);
      std::exit(0);
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--seed") {
      o.frame.seed = parse_integer(value(), a, 0, ~0ull);
    } else if (a == "--category") {
      const std::string name = value();
      const auto kind = sim::scene_kind_by_name(name);
      if (!kind) usage("unknown category '" + name + "' (urban, expressway, functional, structural, rural)");
      o.frame.kind = *kind;
    } else if (a == "--width") {
      o.frame.camera.width = static_cast<std::int64_t>(parse_integer(value(), a, 1, 32768));
    } else if (a == "--height") {
      o.frame.camera.height = static_cast<std::int64_t>(parse_integer(value(), a, 1, 32768));
    } else if (a == "--fov") {
      const std::string s = value();
      const auto comma = s.find(',');
      if (comma == std::string::npos) usage("--fov needs H,V in degrees, got '" + s + "'");
      const reduced_fov fov{parse_real(s.substr(0, comma), a), parse_real(s.substr(comma + 1), a)};
      if (!(fov.horizontal_deg > 0 && fov.horizontal_deg <= 360 && fov.vertical_deg > 0))
        usage("--fov needs 0 < H <= 360 and V > 0, got '" + s + "'");
      o.frame.render.fov = fov;
    } else if (a == "--beams") {
      o.frame.lidar.pattern.beams = parse_integer(value(), a, 1, 4096);
    } else if (a == "--azimuth-step") {
      o.frame.lidar.pattern.azimuth_step_deg = parse_real(value(), a);
    } else if (a == "--max-range") {
      o.frame.lidar.max_range = parse_real(value(), a);
      if (!(o.frame.lidar.max_range > 0)) usage("--max-range needs a positive number of metres");
    } else if (a == "--threads") {
      o.threads = cli::threads_argument("sphereocc-sim", usage_text, value());
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      usage("unknown argument '" + a + "'");
    }
  }
  if (o.out.empty()) usage("--out DIR is required");
  try {
    o.frame.lidar.pattern.validate();
  } catch (const std::invalid_argument& e) {
    usage(std::string("--azimuth-step: ") + e.what());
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
