// weight_store: views by name, checked shapes and dtypes, unused weights
// reported; and the deformable-attention graph op against the direct kernel.
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <random>

#include "sphereocc/runtime.hpp"
#include "sphereocc/runtime/sampler_ops.hpp"
#include "sphereocc/runtime/weights.hpp"

using namespace sphereocc;
using namespace sphereocc::rt;

namespace {

std::vector<float> random_values(std::size_t n, std::uint32_t seed, float lo = -1, float hi = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

io::tensor_view view_of(const std::string& name, const sphereocc::shape& shape, const std::vector<float>& data) {
  return {name, sphereocc::dtype::f32, shape, std::as_bytes(std::span(data)), {}};
}

}  // namespace

TEST_CASE("weight_store hands out checked views and reports what it did not use", "[runtime][weights]") {
  const auto dir = std::filesystem::temp_directory_path() / "sphereocc_weights_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "w.safetensors";
  const auto a = random_values(6, 1), b = random_values(4, 2);
  const std::vector<std::int32_t> c{1, 2, 3};
  std::vector<io::tensor_view> views{view_of("layer.weight", {2, 3}, a),
                                     view_of("layer.bias", {4}, b),
                                     {"steps", sphereocc::dtype::i32, {3}, std::as_bytes(std::span(c)), {}}};
  io::write_safetensors(path, views);

  weight_store store(path);
  const tensor w = store.get("layer.weight", {2, 3});
  CHECK(std::memcmp(w.raw(), a.data(), sizeof(float) * a.size()) == 0);
  CHECK_THROWS_WITH(store.get("layer.missing", {2}), Catch::Contains("missing weight 'layer.missing'"));
  CHECK_THROWS_WITH(store.get("layer.bias", {5}), Catch::Contains("'layer.bias' is [4], needs [5]"));
  CHECK_THROWS_WITH(store.get("steps", {3}), Catch::Contains("'steps' is I32, needs F32"));
  CHECK_THROWS_WITH(store.check_all_used(), Catch::Contains("2 unexpected weights: layer.bias, steps"));
  store.get("layer.bias", {4});
  CHECK(store.unused() == std::vector<std::string>{"steps"});
  // Views keep the mapping alive after the store is gone.
  tensor kept = store.get("layer.weight", {2, 3});
  { weight_store moved = std::move(store); }
  CHECK(kept.values<float>()[5] == a[5]);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the deformable-attention op equals the direct kernel", "[runtime][sampler]") {
  const std::int64_t h = 6, w = 9, heads = 2, dim = 8, q = 23, points = 3;
  const auto value = random_values(static_cast<std::size_t>(h * w * heads * dim), 3);
  const auto loc = random_values(static_cast<std::size_t>(q * heads * points * 2), 4, -0.2f, 1.2f);
  const auto att = random_values(static_cast<std::size_t>(q * heads * points), 5, 0, 1);
  const std::vector<attention_level> levels{{h, w, 0}};
  for (const auto padding : {sampling_padding::zeros(), sampling_padding::wrap_x()}) {
    deformable_attention_shape s{1, q, heads, dim, points, h * w};
    std::vector<float> direct(static_cast<std::size_t>(q * heads * dim));
    multi_scale_deformable_attention<float>(value, levels, loc, att, direct, s, padding);

    graph g;
    const node_id v = g.input("value", dtype::f32, {h * w, heads * dim});
    const node_id l = g.input("loc", dtype::f32, {q, heads, 1, points, 2});
    const node_id a = g.input("att", dtype::f32, {q, heads, 1, points});
    g.output(deformable_attention(g, v, l, a, levels, heads, padding, "msda"), "out");
    executor e(g);
    auto wrap = [](const std::vector<float>& data, const shape& sh) {
      return tensor::view(dtype::f32, sh, const_cast<float*>(data.data()));
    };
    const auto out = e.run({{"value", wrap(value, {h * w, heads * dim})},
                            {"loc", wrap(loc, {q, heads, 1, points, 2})},
                            {"att", wrap(att, {q, heads, 1, points})}});
    CHECK(std::memcmp(out.at("out").raw(), direct.data(), direct.size() * sizeof(float)) == 0);
  }
  graph g;
  const node_id v = g.input("value", dtype::f32, {h * w, heads * dim});
  const node_id l = g.input("loc", dtype::f32, {q, heads, 1, points, 2});
  const node_id bad = g.input("att", dtype::f32, {q, heads, 1, points + 1});
  CHECK_THROWS_WITH(deformable_attention(g, v, l, bad, levels, heads, sampling_padding::zeros(), "msda"),
                    Catch::Contains("'msda'") && Catch::Contains("do not match"));
  CHECK_THROWS_WITH(deformable_attention(g, v, l, l, {{h, w + 1, 0}}, heads, sampling_padding::zeros(), "msda2"),
                    Catch::Contains("'msda2'"));
}
