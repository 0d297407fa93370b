// What bf16 products cost in accuracy (model::options::precision): the
// shipped trained model on a simulated urban frame, in float and in bf16.
// Reported: the logits' largest difference scaled by their largest
// magnitude, and the share of voxels whose argmax label is the same, which
// must be at least 99.5 %. (A seeded, untrained network amplifies any
// rounding through its depth, PyTorch's own bf16 too; its
// figures are bench_model_forward's, docs/model.md.) Skipped, with a
// warning, on a CPU without AVX-512 BF16.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sphereocc/model/sphereocc.hpp"
#include "sphereocc/sim/frame.hpp"

using namespace sphereocc;

namespace {

struct agreement {
  double logits_error = 0, labels = 0;
};

// Runs the network of `weights` on a simulated frame of its camera in float
// and in bf16.
agreement compare(const std::filesystem::path& weights_path, std::uint64_t frame_seed) {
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
  const auto want = results[0].logits[3].values<float>(), got = results[1].logits[3].values<float>();
  double scale = 0, worst = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    scale = std::max(scale, static_cast<double>(std::abs(want[i])));
    worst = std::max(worst, static_cast<double>(std::abs(got[i] - want[i])));
  }
  const auto& a = results[0].labels;
  const auto& b = results[1].labels;
  REQUIRE(a.size() == b.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a[i] == b[i];
  return {worst / std::max(scale, 1e-30), static_cast<double>(same) / static_cast<double>(a.size())};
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
  const auto r = compare(std::filesystem::path(SPHEREOCC_SOURCE_DIR) / "models/sphereocc_synthetic.safetensors", seed);
  WARN("trained synthetic model, frame seed " << seed << ": bf16 logits differ from float by " << r.logits_error
                                              << " of their largest magnitude; labels agree on " << r.labels * 100
                                              << "% of the voxels");
  CHECK(r.labels >= 0.995);
}
