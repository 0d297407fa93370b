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

cli::tool run_tool() {
  return {.name = "sphereocc-run",
          .summary = "SphereOcc on one ERP image (--image), or on many in one process (--images, --list: batch mode).",
          .commands = {
              {.options =
                   {cli::text("--weights", "W.safetensors", "the network's weights").required(),
                    cli::text("--image", "PANO", "one ERP image (.png or .ppm)"),
                    cli::text("--images", "DIR", "batch: every image under DIR, or the root of --list"),
                    cli::text("--list", "FILE", "batch: the images FILE lists, one a line"),
                    cli::text("--out", "OUT", "pred.npy of one image; the output directory in batch mode").required(),
                    cli::text("--config", "PRESET|cfg.json", "the configuration (default: the weights file's)"),
                    cli::range_option(), cli::text("--sparse", "FILE", "one image: its sparse rows (.npy)"),
                    cli::text("--logits", "FILE", "one image: its finest logits (.npy)"),
                    cli::flag("--profile", "one image: print the runtime's per-node table"),
                    cli::shard_option("the sorted frames (batch)"),
                    cli::flag("--overwrite", "batch: run frames whose output exists"),
                    cli::flag("--fail-fast", "batch: stop at the first failed frame"),
                    cli::flag("--progress", "batch: draw the progress bar (default on a terminal)"),
                    cli::flag("--quiet", "batch: no progress bar"), cli::threads_option(),
                    cli::memory_option(model::options::default_max_bytes), cli::precision_option()},
               .notes = "The configuration comes from the weights file's metadata, or from --config (a "
                        "preset: sphereocc, baseline, tiny, tiny_sphereocc; or a JSON file). An image of "
                        "exactly the network's size with no --range is taken as it is; any other is "
                        "resampled to the network camera."}}};
}

}  // namespace

int main(int argc, char** argv) {
  static const cli::tool tool = run_tool();
  const cli::arguments a = cli::parse(tool, argc, argv);
  const bool batch_mode = a.has("--images") || a.has("--list");
  if (batch_mode && a.has("--image")) a.fail("--image names one frame; --images and --list name many");
  if (!batch_mode && !a.has("--image")) a.fail("--image (or --images, --list) is required");
  if (batch_mode && (a.has("--profile") || a.has("--sparse") || a.has("--logits")))
    a.fail("--sparse, --logits and --profile name the outputs of one frame");
  if (!batch_mode && (a.has("--overwrite") || a.has("--fail-fast")))
    a.fail("--overwrite and --fail-fast need --images or --list");
  if (!batch_mode && a.has("--shard")) a.fail("--shard needs --images or --list");
  if (a.has("--progress") && a.has("--quiet")) a.fail("--progress and --quiet exclude each other");
  batch::options batch_options;
  batch_options.progress = a.has("--progress") || (!a.has("--quiet") && isatty(STDERR_FILENO) != 0);
  batch_options.overwrite = a.has("--overwrite");
  batch_options.fail_fast = a.has("--fail-fast");
  batch_options.shard = cli::shard_of(a);
  const std::size_t threads = cli::threads_of(a);
  const std::optional<erp_range> range = cli::range_of(a);
  const bool profile = a.has("--profile");
  const std::string out_path = a.text("--out"), image_path = a.text("--image");
  try {
    std::vector<batch::frame> frames;
    if (batch_mode) {
      const std::filesystem::path root = a.has("--images") ? std::filesystem::path(a.text("--images"))
                                                           : std::filesystem::path(a.text("--list")).parent_path();
      const auto relative = a.has("--list") ? batch::images_listed(a.text("--list")) : batch::images_under(root);
      frames = batch::frames_of(relative, root, out_path);
    }
    thread_pool pool(threads);
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    rt::weight_store weights(a.text("--weights"));
    const auto config =
        a.has("--config") ? model::config::load(a.text("--config")) : model::network::config_of(weights);
    model::network net(config, weights, {.max_bytes = cli::max_memory_of(a), .precision = cli::precision_of(a)}, pool);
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
    const auto result = net.run(read_input(image_path));
    const auto t2 = clock::now();

    io::write_npy<std::uint8_t>(out_path, shape, result.labels);
    if (a.has("--sparse")) {
      const voxel_grid<> grid(
          out, grid_range{{config.point_cloud_range[0], config.point_cloud_range[1], config.point_cloud_range[2]},
                          {config.point_cloud_range[3], config.point_cloud_range[4], config.point_cloud_range[5]}});
      const auto rows = dense_to_sparse(grid, std::span<const std::uint8_t>(result.labels));
      const std::int64_t sparse_shape[] = {static_cast<std::int64_t>(rows.size() / 4), 4};
      io::write_npy<std::int64_t>(a.text("--sparse"), sparse_shape, rows);
    }
    if (a.has("--logits")) {
      const auto& l = result.logits[3];
      const std::int64_t logits_shape[] = {l.shape()[0], l.shape()[1], l.shape()[2], l.shape()[3]};
      io::write_npy<float>(a.text("--logits"), logits_shape, l.values<float>());
    }

    std::printf("sphereocc-run: %s -> %s (%lld x %lld x %lld voxels), %zu threads\n", image_path.c_str(),
                out_path.c_str(), static_cast<long long>(out[0]), static_cast<long long>(out[1]),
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
