// The DCNv3 module against upstream's PyTorch module (tools/sampling_dcnv3.py
// --module) with random weights at InternImage-T's four widths.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "sphereocc/io/safetensors.hpp"
#include "sphereocc/model/dcnv3.hpp"
#include "sphereocc/runtime.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

namespace {

constexpr int seed = 3;

// A weight store of case `name`'s weights (every array but its input, output
// and channel counts), under their full names `name.<state_dict name>`.
rt::weight_store weights_of(const test::oracle_result& r, const std::string& name) {
  std::vector<io::tensor_view> views;
  for (const auto& [key, a] : r) {
    if (key.rfind(name + ".", 0) != 0) continue;
    const std::string rest = key.substr(name.size() + 1);
    if (rest == "input" || rest == "out" || rest == "channels") continue;
    views.push_back({key, sphereocc::dtype::f32, sphereocc::shape(a.shape),
                     std::as_bytes(std::span<const unsigned char>(a.bytes.data(), a.bytes.size())), ""});
  }
  return rt::weight_store(io::parse_safetensors(io::serialize_safetensors(views), name));
}

rt::tensor tensor_of(const test::oracle_array& a, const std::string& name) {
  const auto v = a.as<float>();
  rt::tensor t = rt::tensor::empty(rt::dtype::f32, rt::shape(std::span<const std::int64_t>(a.shape)), name);
  std::copy(v.begin(), v.end(), t.data<float>());
  return t;
}

}  // namespace

TEST_CASE("DCNv3 module matches upstream's PyTorch module", "[model][dcnv3]") {
  const auto r =
      test::run_python_oracle("tools/sampling_dcnv3.py", "--seed " + std::to_string(seed) + " --dtype f4 --module");
  for (std::int64_t i = 0; i < r.at("m.cases").as<std::int64_t>()[0]; ++i) {
    const std::string name = "m." + std::to_string(i);
    const auto ch = r.at(name + ".channels").as<std::int64_t>();
    const rt::tensor input = tensor_of(r.at(name + ".input"), "x");
    INFO("case " << name << ": C " << ch[0] << ", " << ch[1] << " groups, input " << input.shape().str());
    auto weights = weights_of(r, name);
    rt::graph g;
    const rt::node_id x = g.input("x", rt::dtype::f32, input.shape());
    model::dcnv3_module_config c;
    c.channels = ch[0];
    c.groups = ch[1];
    g.output(model::dcnv3_module(g, weights, x, name, c), "out");
    CHECK(weights.unused().empty());
    const auto want = r.at(name + ".out").as<float>();
    std::vector<float> first;
    for (std::size_t threads : {1u, 2u}) {
      thread_pool pool(threads);
      rt::executor e(g, pool);
      const auto got = e.run({{"x", input}}).at("out");
      const auto v = got.values<float>();
      REQUIRE(v.size() == want.size());
      // max |got − want| / max(1, max |want|), as the runtime's op tests.
      double worst = 0, scale = 1;
      for (const float w : want) scale = std::max(scale, static_cast<double>(std::abs(w)));
      for (std::size_t k = 0; k < v.size(); ++k) worst = std::max(worst, std::abs(static_cast<double>(v[k]) - want[k]));
      INFO(threads << " threads");
      CHECK(worst / scale <= 1e-5);
      if (threads == 1) first.assign(v.begin(), v.end());
      else CHECK(std::memcmp(first.data(), v.data(), v.size() * sizeof(float)) == 0);
    }
  }
}

TEST_CASE("DCNv3 module rejects what it does not support", "[model][dcnv3]") {
  const auto r =
      test::run_python_oracle("tools/sampling_dcnv3.py", "--seed " + std::to_string(seed) + " --dtype f4 --module");
  auto weights = weights_of(r, "m.0");
  rt::graph g;
  const rt::node_id x = g.input("x", rt::dtype::f32, {1, 12, 29, 64});
  model::dcnv3_module_config c;
  c.center_feature_scale = true;
  CHECK_THROWS_AS(model::dcnv3_module(g, weights, x, "m.0", c), model::config_error);
  c.center_feature_scale = false;
  c.pad = 0;  // the core's output would be 10 x 27
  CHECK_THROWS_WITH(model::dcnv3_module(g, weights, x, "m.0", c), Catch::Contains("do not keep the input's size"));
  c.pad = 1;
  c.channels = 128;
  CHECK_THROWS_AS(model::dcnv3_module(g, weights, x, "m.0", c), rt::graph_error);
  c.channels = 64;
  CHECK_THROWS_WITH(model::dcnv3_module(g, weights, x, "m.1", c), Catch::Contains("missing weight 'm.1.input_proj."));
  CHECK_NOTHROW(model::dcnv3_module(g, weights, x, "m.0", c));
}
