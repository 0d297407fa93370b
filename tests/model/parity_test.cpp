// The C++ SphereOcc against the PyTorch reference (tools/reference), block by
// block: tiny configurations with every block present (ResNet-50 with DCN,
// CSRR and SER on, in both padding modes; the same with an InternImage
// backbone), and (optimised builds) the full-size baseline and sphereocc
// presets. The reference writes seeded weights; tools/model_parity.py runs
// them on a synthetic image in float32 and in float64. The C++ model loads
// the same file and preprocesses the same image. At every block boundary and
// at the logits it must be within 1e-4 (max |a − b| / max |b|) of PyTorch's
// float32 result and of the exact float64 one; its argmax labels must agree
// with both on ≥ 99.99% of the voxels.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "sphereocc/model/sphereocc.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

namespace {

constexpr int seed = 7;

rt::tensor from_oracle(const test::oracle_array& a) {
  const auto values = a.as<float>();
  rt::tensor t = rt::tensor::empty(rt::dtype::f32, rt::shape(std::span<const std::int64_t>(a.shape)));
  std::copy(values.begin(), values.end(), t.data<float>());
  return t;
}

rt::tensor permuted(const rt::tensor& t, const rt::shape& as, std::vector<std::size_t> perm) {
  return rt::detail::permuted(t.reshaped(as), std::move(perm), "test");
}

// A block of ours in the reference's layout: maps NCHW, volumes (C, X, Y, Z).
rt::tensor reference_layout(const std::string& name, const rt::tensor& t, const model::config& c) {
  const auto& s = t.shape();
  if (name.rfind("csrr_gate", 0) == 0) return permuted(t, {s[1], s[2], s[3], 1}, {3, 2, 1, 0});  // [1][Z][Y][X][1]
  if (name.rfind("backbone", 0) == 0 || name.rfind("fpn", 0) == 0 || name.rfind("transfer", 0) == 0)
    return rt::channels_first(t);
  const bool query = name.rfind("lifting", 0) == 0 || name.rfind("csrr", 0) == 0 || name.rfind("ser", 0) == 0;
  if (query) {
    const auto& g = c.grid_levels[static_cast<std::size_t>(name.back() - '0')];
    return permuted(t, {g[2], g[1], g[0], s[1]}, {3, 2, 1, 0});
  }
  return permuted(t, {s[1], s[2], s[3], s[4]}, {3, 2, 1, 0});  // decoder: [1][Z][Y][X][C]
}

double scaled_error(const rt::tensor& got, const rt::tensor& want) {
  const auto g = got.values<float>(), w = want.values<float>();
  double scale = 0, worst = 0;
  for (float v : w) scale = std::max(scale, static_cast<double>(std::abs(v)));
  for (std::size_t i = 0; i < w.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(g[i]) - w[i]));
  return worst / std::max(scale, 1e-30);
}

void check_parity(model::config c, const std::string& label) {
  const auto dir = std::filesystem::temp_directory_path() / ("sphereocc_parity_" + label);
  std::filesystem::create_directories(dir);
  const auto config_path = dir / "config.json", weights_path = dir / "weights.safetensors";
  std::ofstream(config_path) << c.to_json();
  test::run_python("tools/reference/sphereocc_ref/run.py", "--config " + config_path.string() + " --seed " +
                                                               std::to_string(seed) + " --write-weights " +
                                                               weights_path.string());
  const auto r = test::run_python_oracle("tools/model_parity.py",
                                         "--weights " + weights_path.string() + " --seed " + std::to_string(seed));

  rt::weight_store weights(weights_path);
  const model::config stored = model::network::config_of(weights);
  CHECK(stored.to_json() == c.to_json());
  model::network net(stored, weights, {.dump_blocks = true, .keep_gates = true});

  // Preprocessing: our BGR − mean from the RGB image equals the reference's input.
  const auto& image = r.at("image");
  const auto rgb = image.as<std::uint8_t>();
  const rt::tensor input = net.preprocess(rgb, image.shape[1], image.shape[0], image.shape[2]);
  CHECK(scaled_error(rt::channels_first(input), from_oracle(r.at("input"))) == 0);

  const auto result = net.run(input);
  INFO(label << ", seed " << seed);
  std::size_t compared = 0;
  auto compare = [&](const std::string& name, const rt::tensor& got) {
    const rt::tensor exact = from_oracle(r.at(name + ".f64"));
    const double torch_error = r.at(name + ".f32_error").as<double>()[0];
    INFO("block " << name << ": ours " << got.shape().str() << ", reference " << exact.shape().str());
    REQUIRE(got.shape() == exact.shape());
    const double ours = scaled_error(got, exact), versus_torch = scaled_error(got, from_oracle(r.at(name)));
    WARN(label << " " << name << ": ours vs float64 " << ours << ", PyTorch float32 vs float64 " << torch_error
               << ", ours vs PyTorch float32 " << versus_torch);
    CHECK(versus_torch <= 1e-4);
    CHECK(ours <= 1e-4);
    ++compared;
  };
  for (const auto& [name, ours] : result.blocks)
    if (r.count(name + ".f64")) compare(name, reference_layout(name, ours, c));
  // backbone, fpn, transfer, lifting/csrr/ser, CSRR gates, decoder; InternImage: its stem and blocks
  std::size_t internimage_blocks = 0;
  if (c.internimage())
    for (const auto n : c.internimage_depths) internimage_blocks += static_cast<std::size_t>(n);
  CHECK(compared == 3 + 3 + 3 + 9 + 3 + 7 + (c.internimage() ? 1 + internimage_blocks : 0));
  for (std::size_t s = 0; s < 4; ++s) compare("logits." + std::to_string(s), result.logits[s]);
  // Labels: the argmax of the float64 logits is the exact answer.
  const rt::tensor exact = from_oracle(r.at("logits.3.f64"));
  const auto torch_labels = r.at("labels").as<std::uint8_t>();
  const std::int64_t classes = exact.shape()[0], voxels = exact.numel() / classes;
  REQUIRE(static_cast<std::int64_t>(result.labels.size()) == voxels);
  std::int64_t ours_right = 0, torch_right = 0, same_as_torch = 0;
  std::vector<bool> seen(static_cast<std::size_t>(classes));
  for (std::int64_t i = 0; i < voxels; ++i) {
    std::int64_t best = 0;
    for (std::int64_t k = 1; k < classes; ++k)
      if (exact.data<float>()[k * voxels + i] > exact.data<float>()[best * voxels + i]) best = k;
    ours_right += result.labels[static_cast<std::size_t>(i)] == best;
    torch_right += torch_labels[static_cast<std::size_t>(i)] == best;
    same_as_torch += torch_labels[static_cast<std::size_t>(i)] == result.labels[static_cast<std::size_t>(i)];
    seen[static_cast<std::size_t>(best)] = true;
  }
  const double ours = static_cast<double>(ours_right) / static_cast<double>(voxels);
  const double torch = static_cast<double>(torch_right) / static_cast<double>(voxels);
  const double versus_torch = static_cast<double>(same_as_torch) / static_cast<double>(voxels);
  WARN(label << ": labels agree with the float64 argmax on " << ours * 100 << "% of " << voxels
             << " voxels (PyTorch float32: " << torch * 100 << "%), with PyTorch float32's on " << versus_torch * 100
             << "%");
  CHECK(ours >= 0.9999);
  CHECK(versus_torch >= 0.9999);
  // A degenerate argmax would make the agreement meaningless.
  CHECK(std::count(seen.begin(), seen.end(), true) >= 3);
  std::filesystem::remove_all(dir);
}

}  // namespace

TEST_CASE("the tiny network matches the PyTorch reference block by block (zeros padding)", "[model][parity]") {
  check_parity(model::config::tiny(), "tiny_zeros");
}

TEST_CASE("the tiny network matches the PyTorch reference block by block (wrap_x padding)", "[model][parity]") {
  auto c = model::config::tiny();
  c.padding = "wrap_x";
  check_parity(c, "tiny_wrap_x");
}

TEST_CASE("the tiny InternImage network matches the PyTorch reference block by block", "[model][parity]") {
  check_parity(model::config::tiny_sphereocc(), "tiny_sphereocc");
}

TEST_CASE("InternImage with layer_scale and stage norms matches the PyTorch reference", "[model][parity]") {
  auto c = model::config::tiny_sphereocc();
  c.internimage_layer_scale = 1.0;
  c.internimage_post_norm = false;
  check_parity(c, "tiny_internimage_upstream");
}

#ifdef NDEBUG
// docs/spec.md §4's full size: ResNet-101-DCN, 2496 × 512, 200 × 200 × 16 (optimised builds only).
TEST_CASE("the full-size network matches the PyTorch reference block by block", "[model][parity][full]") {
  check_parity(model::config::baseline(), "full");
}

// The paper's final model at full size: InternImage-T, CSRR, SER (optimised builds only).
TEST_CASE("the full-size sphereocc network matches the PyTorch reference block by block",
          "[model][parity][full][sphereocc]") {
  check_parity(model::config::sphereocc(), "sphereocc");
}
#endif
