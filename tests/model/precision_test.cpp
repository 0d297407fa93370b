// What bf16 products cost in accuracy (model::options::precision): the
// shipped trained model on a simulated urban frame, in float and in bf16.
// Reported: the logits' largest difference scaled by their largest
// magnitude, and the share of voxels whose argmax label is the same, which
// must be at least 99.5 %. (A seeded, untrained network amplifies any
// rounding through its depth, PyTorch's own bf16 too; its
// figures are bench_model_forward's, docs/model.md.) Skipped, with a
// warning, on a CPU without AVX-512 BF16. Also model::compare, the
// measure, on hand-made results.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sphereocc/model/sphereocc.hpp"
#include "sphereocc/sim/frame.hpp"

using namespace sphereocc;

namespace {

// Runs the network of `weights` on a simulated frame of its camera in float
// and in bf16.
model::agreement measure(const std::filesystem::path& weights_path, std::uint64_t frame_seed) {
  rt::weight_store weights(weights_path);
  const model::config c = model::network::config_of(weights);
  sim::frame_options fo;
  fo.seed = frame_seed;
  fo.camera = erp_camera{c.image_width, c.image_height, c.phi_min, c.phi_max};
  const sim::frame f = sim::simulate_frame(fo);
  model::run_result results[2];
  for (const auto pr : {rt::kernels::precision::f32, rt::kernels::precision::bf16}) {
    rt::weight_store w(weights_path);
    model::network net(c, w, {.precision = pr});
    const auto& im = f.view.image;
    results[pr == rt::kernels::precision::bf16] =
        net.run(net.preprocess(im.pixels, static_cast<std::int64_t>(im.width), static_cast<std::int64_t>(im.height),
                               static_cast<std::int64_t>(im.channels)));
  }
  return model::compare(results[0], results[1]);
}

bool bf16_here() {
  if (rt::kernels::bf16_supported()) return true;
  WARN("no AVX-512 BF16 on this CPU: bf16 not measured");
  return false;
}

}  // namespace

TEST_CASE("bf16 keeps the trained model's labels", "[model][precision]") {
  if (!bf16_here()) return;
  constexpr std::uint64_t seed = 101;  // one frame: the sanitizer build runs the model four times slower
  const auto r = measure(std::filesystem::path(SPHEREOCC_SOURCE_DIR) / "models/sphereocc_synthetic.safetensors", seed);
  WARN("trained synthetic model, frame seed " << seed << ": bf16 logits differ from float by " << r.logits_error
                                              << " of their largest magnitude; labels agree on " << r.labels_same * 100
                                              << "% of the voxels");
  CHECK(r.labels_same >= 0.995);
}

TEST_CASE("compare measures two results of one network", "[model][precision]") {
  const auto result = [](std::vector<float> logits, std::vector<std::uint8_t> labels) {
    model::run_result r;
    r.logits[3] = rt::tensor::empty(rt::dtype::f32, rt::shape{static_cast<std::int64_t>(logits.size())});
    std::copy(logits.begin(), logits.end(), r.logits[3].data<float>());
    r.labels = std::move(labels);
    return r;
  };
  const auto reference = result({-4.0f, 2.0f, 1.0f, 0.5f}, {1, 0, 2, 2});
  auto same = model::compare(reference, reference);
  CHECK(same.logits_error == 0);
  CHECK(same.labels_same == 1);
  const auto r = model::compare(reference, result({-4.0f, 3.0f, 1.0f, 0.5f}, {1, 0, 2, 1}));
  CHECK(r.logits_error == 0.25);  // |3 − 2| / 4
  CHECK(r.labels_same == 0.75);
  CHECK(std::isnan(model::compare(reference, result({-4.0f, NAN, 1.0f, 0.5f}, {1, 0, 2, 2})).logits_error));
  CHECK_THROWS_AS(model::compare(reference, result({1.0f}, {1})), std::invalid_argument);
  same = model::compare(result({}, {}), result({}, {}));  // empty: nothing differs
  CHECK(same.logits_error == 0);
  CHECK(same.labels_same == 0);
}
