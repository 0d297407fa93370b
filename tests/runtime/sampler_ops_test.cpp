// The grid_sample graph op against PyTorch (tools/runtime_grid_sample.py),
// every mode, padding and align_corners, bit-identical at 1 and 2 threads;
// and its graph errors.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "sphereocc/runtime/executor.hpp"
#include "sphereocc/runtime/sampler_ops.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;
using namespace sphereocc::rt;

namespace {

constexpr int seed = 20261216;

tensor from_oracle(const test::oracle_array& a) {
  const auto values = a.as<float>();
  tensor t = tensor::empty(dtype::f32, shape(std::span<const std::int64_t>(a.shape)));
  std::copy(values.begin(), values.end(), t.data<float>());
  return t;
}

// max |got − want| / max(1, max |want|): grid_sample's outputs are convex
// combinations of at most 4 inputs of unit scale.
double scaled_error(const tensor& got, const tensor& want) {
  const auto g = got.values<float>(), w = want.values<float>();
  double scale = 1, worst = 0;
  for (float v : w) scale = std::max(scale, static_cast<double>(std::abs(v)));
  for (std::size_t i = 0; i < w.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(g[i]) - w[i]));
  return worst / scale;
}

}  // namespace

TEST_CASE("grid_sample graph op matches PyTorch", "[runtime][sampler_ops]") {
  const auto r = test::run_python_oracle("tools/runtime_grid_sample.py", "--seed " + std::to_string(seed));
  const auto count = r.at("count").as<std::int64_t>()[0];
  const std::pair<const char*, sampling_padding> paddings[] = {{"zeros", sampling_padding::zeros()},
                                                               {"border", sampling_padding::border()},
                                                               {"reflection", sampling_padding::reflection()}};
  int compared = 0;
  for (int k = 0; k < count; ++k) {
    const std::string c = std::to_string(k);
    const tensor x = from_oracle(r.at(c + ".x")), grid = from_oracle(r.at(c + ".grid"));
    for (const auto mode : {interpolation::bilinear, interpolation::nearest}) {
      for (const auto& [padding_name, padding] : paddings) {
        for (const bool align : {false, true}) {
          const std::string key = c + ".out." + (mode == interpolation::bilinear ? "bilinear" : "nearest") + "." +
                                  padding_name + "." + (align ? "1" : "0");
          INFO(key << ", seed " << seed);
          graph g;
          const node_id in = g.input("x", dtype::f32, x.shape()), at = g.input("grid", dtype::f32, grid.shape());
          g.output(rt::grid_sample(g, in, at, {mode, padding, align}, "sample"), "out");
          tensor first;
          for (std::size_t threads : {1u, 2u}) {
            thread_pool pool(threads);
            executor e(g, pool);
            const tensor got = e.run({{"x", x}, {"grid", grid}}).at("out");
            const tensor want = from_oracle(r.at(key));
            REQUIRE(got.shape() == want.shape());
            CHECK(scaled_error(got, want) <= 1e-5);
            if (threads == 1) first = got;
            else CHECK(std::memcmp(first.raw(), got.raw(), got.bytes()) == 0);
          }
          ++compared;
        }
      }
    }
  }
  CHECK(compared == count * 12);
}

TEST_CASE("grid_sample graph op rejects inconsistent shapes naming the node", "[runtime][sampler_ops]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {1, 4, 5, 3});
  const node_id good = g.input("grid", dtype::f32, {1, 2, 2, 2});
  const node_id batch = g.input("grid2", dtype::f32, {2, 2, 2, 2});
  const node_id pairs = g.input("grid3", dtype::f32, {1, 2, 2, 3});
  const node_id flat = g.input("flat", dtype::f32, {4, 3});
  CHECK_THROWS_WITH(rt::grid_sample(g, x, batch, {}, "s1"), Catch::Contains("'s1' (grid_sample): grid [2, 2, 2, 2]"));
  CHECK_THROWS_WITH(rt::grid_sample(g, x, pairs, {}, "s2"), Catch::Contains("'s2'"));
  CHECK_THROWS_WITH(rt::grid_sample(g, flat, good, {}, "s3"), Catch::Contains("is not [N][H][W][C]"));
  CHECK_THROWS_WITH(rt::grid_sample(g, x, 99, {}, "s4"), Catch::Contains("dangling"));
  const sampling_padding bad{edge_rule::wrap, edge_rule::reflection};
  CHECK_THROWS_WITH(rt::grid_sample(g, x, good, {interpolation::bilinear, bad, false}, "s5"),
                    Catch::Contains("'s5' (grid_sample): sampling_padding: unsupported"));
  CHECK(g.at(rt::grid_sample(g, x, good, {}, "ok")).shape == shape{1, 2, 2, 3});
}

TEST_CASE("dcnv3 graph op rejects inconsistent shapes naming the node", "[runtime][sampler_ops]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {1, 4, 5, 8});
  const node_id offset = g.input("offset", dtype::f32, {1, 4, 5, 36});
  const node_id mask = g.input("mask", dtype::f32, {1, 4, 5, 18});
  const node_id flat = g.input("flat", dtype::f32, {4, 8});
  dcnv3_params p;
  p.groups = 2;
  CHECK_THROWS_WITH(rt::dcnv3(g, x, mask, mask, p, "d1"), Catch::Contains("'d1' (dcnv3): offset is [1, 4, 5, 18]"));
  CHECK_THROWS_WITH(rt::dcnv3(g, x, offset, offset, p, "d2"), Catch::Contains("'d2' (dcnv3): mask is"));
  CHECK_THROWS_WITH(rt::dcnv3(g, flat, offset, mask, p, "d3"), Catch::Contains("is not [N][H][W][C]"));
  CHECK_THROWS_WITH(rt::dcnv3(g, x, offset, 99, p, "d4"), Catch::Contains("dangling"));
  p.groups = 3;
  CHECK_THROWS_WITH(rt::dcnv3(g, x, offset, mask, p, "d5"), Catch::Contains("'d5' (dcnv3): dcnv3_core: 8 channels"));
  p.groups = 2;
  CHECK(g.at(rt::dcnv3(g, x, offset, mask, p, "ok")).shape == shape{1, 4, 5, 8});
}
