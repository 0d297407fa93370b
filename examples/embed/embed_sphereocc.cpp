// Embedding SphereOcc in a host program: load a weights file, read a 360°
// (ERP) image, run the network on a thread pool the host owns, read the
// labels and the logits, write the bird's-eye view.
//
//   embed_sphereocc WEIGHTS.safetensors PANO.png|ppm OUT_DIR
//
// Writes OUT_DIR/labels.npy (uint8 [X][Y][Z], 0 = empty, 1..9 the unified
// classes) and OUT_DIR/bev.png. Every failure of the library is an exception
// that names the file and the problem; a host catches them by kind, reports
// them and carries on (here: exits 1). Nothing in the library aborts.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include <sphereocc/io.hpp>
#include <sphereocc/model.hpp>
#include <sphereocc/viz.hpp>

namespace so = sphereocc;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: embed_sphereocc WEIGHTS.safetensors PANO.png|ppm OUT_DIR\n");
    return 2;
  }
  const std::filesystem::path weights_file = argv[1], image_file = argv[2], out = argv[3];
  try {
    // 1. The host's pool. Every kernel of the network runs on it, so the
    //    network shares the host's threads instead of starting its own.
    so::thread_pool pool(2);

    // 2. The weights: the safetensors file is mapped once, the network's
    //    configuration is stored in its metadata, and the constructor checks
    //    every tensor's name and shape, then plans the whole graph.
    so::rt::weight_store weights(weights_file);
    const so::model::config config = so::model::network::config_of(weights);
    so::model::network net(config, weights, {}, pool);
    std::printf("weights: %s, %s\n", weights_file.filename().c_str(),
                so::model::network::provenance_of(weights).c_str());

    // 3. The image: PNG or PPM, RGB(A), at the network's input size. preprocess
    //    makes the [1][H][W][3] BGR tensor minus the caffe mean.
    const so::io::image image = so::io::read_image(image_file);
    const so::rt::tensor input =
        net.preprocess(so::io::rgb_samples(image, image_file.string()), static_cast<std::int64_t>(image.width),
                       static_cast<std::int64_t>(image.height), 3);
    std::printf("image: %zu x %zu\n", image.width, image.height);

    // 4. Run. The result holds the logits of the four decoder stages, coarsest
    //    first, each [C+1][X][Y][Z], and the argmax labels of the finest.
    const so::model::run_result result = net.run(input);
    const so::rt::tensor& logits = result.logits[3];
    const auto values = logits.values<float>();
    const auto largest =
        std::max_element(values.begin(), values.end(), [](float a, float b) { return std::abs(a) < std::abs(b); });
    std::printf("logits: %s, max |logit| %.6g\n", logits.shape().str().c_str(),
                static_cast<double>(std::abs(*largest)));

    std::array<std::size_t, 256> voxels{};
    for (const std::uint8_t label : result.labels) ++voxels[label];
    for (int c = 0; c < config.num_classes; ++c)
      std::printf("  class %d %-14s %zu voxels\n", c, std::string(so::viz::label_name(c)).c_str(), voxels[c]);

    // 5. Files: the dense labels as .npy, and their top view over the
    //    network's grid (its range is in the configuration too).
    std::filesystem::create_directories(out);
    const auto size = config.output_size();
    const auto& r = config.point_cloud_range;
    const so::voxel_grid<> grid(size, so::grid_range{{r[0], r[1], r[2]}, {r[3], r[4], r[5]}});
    const std::int64_t shape[] = {size[0], size[1], size[2]};
    so::io::write_npy<std::uint8_t>(out / "labels.npy", shape, result.labels);
    so::viz::write_png(out / "bev.png", so::viz::bev(result.labels, grid, {.scale = 4}));
    std::printf("wrote %s and %s\n", (out / "labels.npy").c_str(), (out / "bev.png").c_str());
    if (!so::model::network::trained(weights))
      std::printf("note: the weights are not known to be trained; the labels show the pipeline, not a prediction\n");
  } catch (const so::io::io_error& e) {  // a file missing, unreadable or malformed
    std::fprintf(stderr, "embed_sphereocc: %s\n", e.what());
    return 1;
  } catch (const so::rt::weights_error& e) {  // weights of another configuration
    std::fprintf(stderr, "embed_sphereocc: weights do not fit: %s\n", e.what());
    return 1;
  } catch (const so::model::model_error& e) {  // an image of the wrong size, a file without a configuration
    std::fprintf(stderr, "embed_sphereocc: cannot run: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {  // anything else: an invalid configuration, memory
    std::fprintf(stderr, "embed_sphereocc: %s\n", e.what());
    return 1;
  }
  return 0;
}
