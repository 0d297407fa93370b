// sphereocc-run: SphereOcc on one ERP image, or on many in one process.
//
//   sphereocc-run --weights W.safetensors --image pano.(png|ppm) --out pred.npy
//                 [--config PRESET|cfg.json] [--range R] [--sparse pred_sparse.npy]
//                 [--logits logits.npy] [--profile] [--threads N]
//   sphereocc-run --weights W.safetensors (--images DIR | --list FILE [--images DIR]) --out DIR
//                 [--config PRESET|cfg.json] [--range R] [--shard k/n] [--overwrite] [--fail-fast]
//                 [--progress | --quiet] [--threads N]
//
// The configuration comes from the weights file's "sphereocc_config"
// metadata, or from --config (a preset: sphereocc, baseline, tiny,
// tiny_sphereocc; or a JSON file), whose network the weights must then
// fit tensor by tensor. The image (RGB or RGBA; alpha is dropped) is any ERP
// panorama: of the whole sphere by default, or of the elevation range --range
// gives (full, spheriverse or MIN,MAX degrees); it is resampled to the network
// camera (size and range of the configuration), except that an image of
// exactly the network's size with no --range is taken as it is. The program
// prints which it did. pred.npy holds the dense uint8 labels [X][Y][Z] (0 = empty);
// --sparse writes SurroundOcc's (N, 4) int64 [x, y, z, label] rows of the
// occupied voxels; --logits the float32 (C+1, X, Y, Z) logits of the finest
// stage. Per-stage times are printed; --profile prints the runtime's
// per-node table. Errors print one line naming the file and exit 1.
// The second form is the batch mode of batch.hpp (listing, sharding,
// resuming, prefetching, progress; exit status 1 when a frame failed).
#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sphereocc/grid/sparse.hpp>
#include <sphereocc/io.hpp>
#include <sphereocc/model/sphereocc.hpp>

#include "../cli.hpp"
#include "../erp_input.hpp"
#include "batch.hpp"

namespace {

using namespace sphereocc;

constexpr const char* usage_text =
    "usage: sphereocc-run --weights W.safetensors --image pano.(png|ppm) --out pred.npy\n"
    "                     [--config PRESET|cfg.json] [--range full|spheriverse|MIN,MAX]\n"
    "                     [--sparse sparse.npy] [--logits logits.npy] [--profile] [--threads N]\n"
    "       sphereocc-run --weights W.safetensors (--images DIR | --list FILE [--images DIR]) --out DIR\n"
    "                     [--config PRESET|cfg.json] [--range full|spheriverse|MIN,MAX]\n"
    "                     [--shard k/n] [--overwrite] [--fail-fast] [--progress | --quiet] [--threads N]\n";

[[noreturn]] void usage(const std::string& problem) { cli::usage_exit("sphereocc-run", usage_text, problem); }

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> args;
  bool profile = false;
  batch::options batch_options;
  batch_options.progress = isatty(STDERR_FILENO) != 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--profile") {
      profile = true;
    } else if (a == "--overwrite") {
      batch_options.overwrite = true;
    } else if (a == "--fail-fast") {
      batch_options.fail_fast = true;
    } else if (a == "--progress" || a == "--quiet") {
      batch_options.progress = a == "--progress";
    } else if (a == "--weights" || a == "--image" || a == "--out" || a == "--sparse" || a == "--logits" ||
               a == "--threads" || a == "--config" || a == "--range" || a == "--images" || a == "--list" ||
               a == "--shard") {
      if (i + 1 >= argc) usage(a + " needs a value");
      args[a] = argv[++i];
    } else {
      usage("unknown argument " + a);
    }
  }
  const bool batch_mode = args.count("--images") || args.count("--list");
  if (batch_mode && args.count("--image")) usage("--image names one frame; --images and --list name many");
  for (const char* required : {"--weights", "--out"})
    if (!args.count(required)) usage(std::string(required) + " is required");
  if (!batch_mode && !args.count("--image")) usage("--image (or --images, --list) is required");
  if (batch_mode && (profile || args.count("--sparse") || args.count("--logits")))
    usage("--sparse, --logits and --profile name the outputs of one frame");
  if (!batch_mode && (batch_options.overwrite || batch_options.fail_fast))
    usage("--overwrite and --fail-fast need --images or --list");
  if (args.count("--shard")) {
    if (!batch_mode) usage("--shard needs --images or --list");
    const auto shard = cli::parse_shard(args["--shard"]);
    if (!shard) usage("--shard k/n needs 1 <= k <= n, got '" + args["--shard"] + "'");
    batch_options.shard = *shard;
  }
  try {
    std::vector<batch::frame> frames;
    if (batch_mode) {
      const std::filesystem::path root = args.count("--images") ? std::filesystem::path(args["--images"])
                                                                : std::filesystem::path(args["--list"]).parent_path();
      const auto relative = args.count("--list") ? batch::images_listed(args["--list"]) : batch::images_under(root);
      frames = batch::frames_of(relative, root, args["--out"]);
    }
    const std::size_t threads = args.count("--threads")
                                    ? cli::threads_argument("sphereocc-run", usage_text, args["--threads"])
                                    : default_thread_count();
    std::optional<erp_range> range;
    if (args.count("--range")) {
      range = cli::parse_erp_range(args["--range"]);
      if (!range) usage("--range needs full, spheriverse or MIN,MAX degrees, got '" + args["--range"] + "'");
    }
    thread_pool pool(threads);
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    rt::weight_store weights(args["--weights"]);
    const auto config =
        args.count("--config") ? model::config::load(args["--config"]) : model::network::config_of(weights);
    model::network net(config, weights, {}, pool);
    const auto t1 = clock::now();
    const auto camera = erp_camera{config.image_width, config.image_height, config.phi_min, config.phi_max};
    std::string how;  // what was done to the one-shot image, printed below
    const auto read_input = [&](const std::filesystem::path& file) {
      const auto [im, done] = cli::to_network_camera(io::read_image(file), range, camera, pool);
      if (!batch_mode) how = done;
      return net.preprocess(io::rgb_samples(im, file.string()), static_cast<std::int64_t>(im.width),
                            static_cast<std::int64_t>(im.height), 3);
    };
    const auto out = config.output_size();
    const std::int64_t shape[] = {out[0], out[1], out[2]};
    if (batch_mode) {
      const auto summary = batch::run(frames, batch_options, shape, read_input,
                                      [&net](const rt::tensor& input) { return net.run(input).labels; });
      return batch::exit_status(summary);
    }
    const auto result = net.run(read_input(args["--image"]));
    const auto t2 = clock::now();

    io::write_npy<std::uint8_t>(args["--out"], shape, result.labels);
    if (args.count("--sparse")) {
      const voxel_grid<> grid(
          out, grid_range{{config.point_cloud_range[0], config.point_cloud_range[1], config.point_cloud_range[2]},
                          {config.point_cloud_range[3], config.point_cloud_range[4], config.point_cloud_range[5]}});
      const auto rows = dense_to_sparse(grid, std::span<const std::uint8_t>(result.labels));
      const std::int64_t sparse_shape[] = {static_cast<std::int64_t>(rows.size() / 4), 4};
      io::write_npy<std::int64_t>(args["--sparse"], sparse_shape, rows);
    }
    if (args.count("--logits")) {
      const auto& l = result.logits[3];
      const std::int64_t logits_shape[] = {l.shape()[0], l.shape()[1], l.shape()[2], l.shape()[3]};
      io::write_npy<float>(args["--logits"], logits_shape, l.values<float>());
    }

    std::printf("sphereocc-run: %s -> %s (%lld x %lld x %lld voxels), %zu threads\n", args["--image"].c_str(),
                args["--out"].c_str(), static_cast<long long>(out[0]), static_cast<long long>(out[1]),
                static_cast<long long>(out[2]), threads);
    std::printf("  image: %s\n", how.c_str());
    std::printf("  weights: %s%s\n", model::network::provenance_of(weights).c_str(),
                model::network::trained(weights) ? "" : " -- not known to be trained: the labels are no prediction");
    std::printf("  load and plan  %9.1f ms\n", std::chrono::duration<double>(t1 - t0).count() * 1e3);
    for (const auto& [stage, s] : net.stage_seconds()) std::printf("  %-14s %9.1f ms\n", stage.c_str(), s * 1e3);
    std::printf("  forward total  %9.1f ms\n", std::chrono::duration<double>(t2 - t1).count() * 1e3);
    if (profile) std::printf("\n%s", net.executor().profile_table().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphereocc-run: %s\n", e.what());
    return 1;
  }
  return 0;
}
