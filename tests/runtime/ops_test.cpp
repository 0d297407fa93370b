// Every runtime op against PyTorch (tools/runtime_oracle.py) on random
// inputs: each case is run as a one-op graph (the composite case as a small
// network) through the planner and executor, at 1 and 2 threads.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "sphereocc/runtime.hpp"
#include "sphereocc/runtime/sampler_ops.hpp"
#include "sphereocc/runtime/torch_layout.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;
using namespace sphereocc::rt;

namespace {

constexpr int seed = 20261214;

tensor from_oracle(const test::oracle_array& a, const std::string& name) {
  const auto values = a.as<float>();
  tensor t = tensor::empty(dtype::f32, shape(std::span<const std::int64_t>(a.shape)), name);
  std::copy(values.begin(), values.end(), t.data<float>());
  return t;
}

// max |got − want| / max(1, max |want|): errors relative to the output's scale.
double scaled_error(const tensor& got, const tensor& want) {
  INFO("got " << got.shape().str() << ", want " << want.shape().str());
  REQUIRE(got.shape() == want.shape());
  double worst = 0, scale = 1;
  const auto g = got.values<float>(), w = want.values<float>();
  for (std::size_t i = 0; i < w.size(); ++i) scale = std::max(scale, static_cast<double>(std::abs(w[i])));
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (std::isnan(w[i]) || std::isnan(g[i])) {
      if (std::isnan(w[i]) != std::isnan(g[i])) return INFINITY;
      continue;
    }
    worst = std::max(worst, std::abs(static_cast<double>(g[i]) - w[i]));
  }
  return worst / scale;
}

struct built {
  graph g;
  std::map<std::string, tensor> inputs;
  bool channels_first_output = true;  // convert the result back to PyTorch's layout
  double tolerance = 1e-5;            // of scaled_error
};

// Builds the graph of case `k` from the oracle's params and inputs.
built build_case(const test::oracle_result& r, int k) {
  const auto p = r.at(std::to_string(k) + ".params").as<std::int64_t>();
  auto in = [&](int i) {
    return from_oracle(r.at(std::to_string(k) + ".in" + std::to_string(i)), "in" + std::to_string(i));
  };
  auto has = [&](int i) { return r.count(std::to_string(k) + ".in" + std::to_string(i)) > 0; };
  built b;
  auto& g = b.g;
  auto feed = [&](tensor t) {
    const std::string name = t.name();
    const node_id id = g.input(name, dtype::f32, t.shape());
    b.inputs.emplace(name, std::move(t));
    return id;
  };
  switch (p[0]) {
    case 1: {  // conv2d
      const node_id x = feed(channels_last(in(0)));
      const node_id w = g.constant(conv_weight_from_torch(in(1)));
      const node_id bias = has(2) ? g.constant(in(2)) : no_node;
      const node_id y = g.conv(x, w, bias, {{p[7], p[7]}, {p[8], p[8]}, {p[9], p[9]}, p[10]}, "conv2d");
      g.output(y, "out");
      if (std::get<ops::conv<2>>(g.at(y).op).winograd()) b.tolerance = kernels::winograd_error_bound;
      break;
    }
    case 2: {  // conv3d
      const node_id x = feed(channels_last(in(0)));
      const node_id w = g.constant(conv_weight_from_torch(in(1)));
      const node_id bias = has(2) ? g.constant(in(2)) : no_node;
      const node_id y = g.conv(x, w, bias, {{}, {p[8], p[8], p[8]}, {}, 1}, "conv3d");
      g.output(y, "out");
      if (std::get<ops::conv<3>>(g.at(y).op).winograd()) b.tolerance = kernels::winograd_error_bound;
      break;
    }
    case 3: {  // conv_transpose3d
      const node_id x = feed(channels_last(in(0)));
      const node_id w = g.constant(conv_transpose_weight_from_torch(in(1)));
      const node_id bias = has(2) ? g.constant(in(2)) : no_node;
      g.output(g.conv_transpose3d(x, w, bias, "deconv"), "out");
      break;
    }
    case 4: {  // linear
      const node_id x = feed(in(0));
      const node_id w = g.constant(linear_weight_from_torch(in(1)));
      const node_id bias = has(2) ? g.constant(in(2)) : no_node;
      g.output(g.linear(x, w, bias, "linear"), "out");
      b.channels_first_output = false;
      break;
    }
    case 5:
      g.output(g.layer_norm(feed(in(0)), g.constant(in(1)), g.constant(in(2)), 1e-5f, "ln"), "out");
      b.channels_first_output = false;
      break;
    case 6:
      g.output(g.group_norm(feed(channels_last(in(0))), g.constant(in(1)), g.constant(in(2)), p[3], 1e-5f, "gn"),
               "out");
      break;
    case 7:
      g.output(g.softmax(feed(in(0)), "softmax"), "out");
      b.channels_first_output = false;
      break;
    case 8:
      g.output(g.unary(static_cast<kernels::unary_op>(p[1]), feed(in(0)), "unary"), "out");
      b.channels_first_output = false;
      break;
    case 9:
      g.output(g.binary(static_cast<kernels::binary_op>(p[1]), feed(in(0)), feed(in(1)), "binary"), "out");
      b.channels_first_output = false;
      break;
    case 10: g.output(g.max_pool2d(feed(channels_last(in(0))), {p[5], p[6], p[7]}, "maxpool"), "out"); break;
    case 11: {
      const std::vector<std::int64_t> factor(p.size() - 4, p[3]);
      g.output(g.upsample_nearest(feed(channels_last(in(0))), {factor}, "upsample"), "out");
      break;
    }
    case 12: {  // conv3d → GN → ReLU → conv-transpose → linear
      node_id y = g.conv(feed(channels_last(in(0))), g.constant(conv_weight_from_torch(in(1))), no_node,
                         {{}, {1, 1, 1}, {}, 1}, "conv");
      y = g.relu(g.group_norm(y, g.constant(in(2)), g.constant(in(3)), 4, 1e-5f, "gn"), "relu");
      y = g.conv_transpose3d(y, g.constant(conv_transpose_weight_from_torch(in(4))), no_node, "deconv");
      g.output(g.linear(y, g.constant(linear_weight_from_torch(in(5))), g.constant(in(6)), "linear"), "out");
      break;
    }
    case 13:
      g.output(g.avg_pool(feed(channels_last(in(0))), {{p[6], p[7], p[8]}, {p[9], p[10], p[11]}}, "avgpool"), "out");
      break;
    case 14: {
      const node_id x = feed(channels_last(in(0)));
      const node_id offset = feed(channels_last(in(1)));
      const node_id mask = feed(channels_last(in(2)));
      // PyTorch's [C_out][C_in/g][kH][kW] → OHWI [C_out][kH][kW][C_in/g]
      const node_id w = g.constant(rt::detail::permuted(in(3), {0, 2, 3, 1}, "ohwi"));
      const node_id bias = has(4) ? g.constant(in(4)) : no_node;
      deformable_conv_params dp;
      dp.stride_h = dp.stride_w = p[7];
      dp.pad_h = dp.pad_w = p[8];
      dp.dilation_h = dp.dilation_w = p[9];
      dp.groups = p[10];
      dp.deform_groups = p[11];
      g.output(modulated_deform_conv(g, x, offset, mask, w, bias, "dcn", dp), "out");
      break;
    }
    case 15: {
      dcnv3_params dp;
      dp.groups = p[5];
      g.output(dcnv3(g, feed(in(0)), feed(in(1)), feed(in(2)), dp, "dcnv3"), "out");
      b.channels_first_output = false;
      break;
    }
    case 16: {
      const auto rank = static_cast<std::size_t>(p[1]);
      g.output(g.permute(feed(in(0)), {p.begin() + 2 + static_cast<std::ptrdiff_t>(rank), p.end()}, "permute"), "out");
      b.channels_first_output = false;
      break;
    }
    default: FAIL("unknown op code " << p[0]);
  }
  return b;
}

void run_suite(bool full) {
  const auto r =
      test::run_python_oracle("tools/runtime_oracle.py", "--seed " + std::to_string(seed) + (full ? " --full" : ""));
  const auto count = r.at("count").as<std::int64_t>()[0];
  for (int k = 0; k < count; ++k) {
    auto b = build_case(r, k);
    const auto params = r.at(std::to_string(k) + ".params").as<std::int64_t>();
    std::string described = "case " + std::to_string(k) + ", seed " + std::to_string(seed) + ", params";
    for (auto v : params) described += " " + std::to_string(v);
    INFO(described);
    const tensor want = from_oracle(r.at(std::to_string(k) + ".out"), "want");
    tensor first;
    for (std::size_t threads : {1u, 2u}) {
      thread_pool pool(threads);
      executor e(b.g, pool);
      tensor got = e.run(b.inputs).at("out");
      if (b.channels_first_output) got = channels_first(got);
      INFO(threads << " threads");
      CHECK(scaled_error(got, want) <= b.tolerance);
      if (threads == 1) {
        first = got;
      } else {
        // Bit-identical at 1 and 2 threads.
        CHECK(std::memcmp(first.raw(), got.raw(), got.bytes()) == 0);
      }
    }
  }
}

}  // namespace

TEST_CASE("runtime ops match PyTorch, bit-identical at 1 and 2 threads", "[runtime][ops]") { run_suite(false); }

#ifdef NDEBUG
// The full-size shapes of docs/spec.md §4 (tens of GFLOP): optimised builds only.
TEST_CASE("runtime ops match PyTorch at SphereOcc's shapes", "[runtime][ops][full]") { run_suite(true); }
#endif
