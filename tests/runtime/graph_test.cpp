// Graph building, planning and execution: shape errors name the node, the
// planner reuses what it may and nothing it may not, and the memory the
// executor reports is the memory it allocates.
#include <catch2/catch.hpp>

#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "sphereocc/runtime.hpp"

using namespace sphereocc;
using namespace sphereocc::rt;

namespace {

tensor random_tensor(const shape& s, std::uint32_t seed, const std::string& name) {
  tensor t = tensor::empty(dtype::f32, s, name);
  std::mt19937 rng(seed);
  std::normal_distribution<float> d(0.0f, 1.0f);
  for (auto& v : t.values<float>()) v = d(rng);
  return t;
}

// A chain of elementwise and conv ops with a branch, for the planner.
graph chain(int length) {
  graph g;
  node_id x = g.input("x", dtype::f32, {1, 6, 7, 8});
  const node_id w = g.constant(random_tensor({3, 3, 8, 8}, 1, "w"));
  for (int i = 0; i < length; ++i) {
    const node_id c = g.conv(x, w, no_node, {{1, 1}, {1, 1}, {1, 1}, 1}, "conv" + std::to_string(i));
    const node_id r = g.relu(c, "relu" + std::to_string(i));
    x = g.add(r, x, "add" + std::to_string(i));
  }
  g.output(x, "y");
  return g;
}

}  // namespace

TEST_CASE("building checks shapes and names the node", "[runtime][graph]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {1, 8, 8, 4});
  const node_id w = g.constant(tensor::zeros(dtype::f32, {3, 3, 5, 6}, "w"));
  const node_id idx = g.constant(tensor::zeros(dtype::f32, {3}, "idx"));
  CHECK_THROWS_WITH(g.conv(x, w, no_node, {}, "stem"),
                    Catch::Contains("'stem' (conv2d)") && Catch::Contains("input channels 4"));
  CHECK_THROWS_WITH(g.conv(x, no_node, no_node, {}, "stem"), Catch::Contains("'stem'") && Catch::Contains("missing"));
  CHECK_THROWS_WITH(g.relu(node_id{99}, "act"), Catch::Contains("'act'") && Catch::Contains("99 is dangling"));
  CHECK_THROWS_WITH(g.add(x, g.constant(tensor::zeros(dtype::f32, {3}, "b")), "sum"),
                    Catch::Contains("'sum' (add)") && Catch::Contains("do not broadcast"));
  CHECK_THROWS_WITH(g.gather_rows(g.reshape(x, {64, 4}, "flat"), idx, "pick"),
                    Catch::Contains("'pick'") && Catch::Contains("is f32, needs i64"));
  CHECK_THROWS_WITH(g.linear(x, g.constant(tensor::zeros(dtype::f32, {5, 2}, "lw")), no_node, "fc"),
                    Catch::Contains("'fc' (linear)"));
  CHECK_THROWS_WITH(g.layer_norm(x, g.constant(tensor::zeros(dtype::f32, {5}, "gamma")), no_node, 1e-5f, "ln"),
                    Catch::Contains("'gamma' is [5], needs [4]"));
  CHECK_THROWS_WITH(g.group_norm(x, no_node, no_node, 3, 1e-5f, "gn"), Catch::Contains("3 groups"));
  CHECK_THROWS_WITH(g.reshape(x, {7, 7}, "r"), Catch::Contains("cannot reshape"));
  CHECK_THROWS_WITH(g.permute(x, {0, 1, 1, 2}, "p"), Catch::Contains("not a permutation"));
  CHECK_THROWS_WITH(g.max_pool2d(x, {9, 1, 0}, "mp"), Catch::Contains("smaller than the kernel"));
  CHECK_THROWS_WITH(g.input("x", dtype::f32, {1}), Catch::Contains("duplicate input"));
  // Ids are only ever earlier nodes: a cycle cannot be expressed, a later id is dangling.
  CHECK_THROWS_WITH(g.relu(static_cast<node_id>(g.nodes().size()), "ahead"), Catch::Contains("dangling"));
}

TEST_CASE("run checks its inputs", "[runtime][graph]") {
  graph g;
  g.output(g.relu(g.input("x", dtype::f32, {2, 3}), "r"), "y");
  executor e(g);
  CHECK_THROWS_WITH(e.run({}), Catch::Contains("'x' is missing"));
  CHECK_THROWS_WITH(e.run({{"x", tensor::zeros(dtype::f32, {3, 2})}}), Catch::Contains("[2, 3]"));
  CHECK_THROWS_WITH(e.run({{"x", tensor::zeros(dtype::i32, {2, 3})}}), Catch::Contains("i32"));
  CHECK_THROWS_WITH(e.run({{"x", tensor::zeros(dtype::f32, {2, 3})}, {"z", tensor::zeros(dtype::f32, {1})}}),
                    Catch::Contains("'z' is not an input"));
}

TEST_CASE("the planner reuses dead buffers and runs elementwise ops in place", "[runtime][planner]") {
  const graph g = chain(6);
  const plan p = make_plan(g);
  const auto& nodes = g.nodes();
  const std::int64_t tensor_bytes = 1 * 6 * 7 * 8 * 4;  // 1344, a multiple of 64
  // Without reuse: 6 × (conv, relu, add) minus the output = 17 buffers.
  CHECK(p.unplanned_bytes == 17 * tensor_bytes);
  // conv reads the running sum while it writes; relu overwrites conv; add
  // overwrites relu: at most three buffers are ever live.
  CHECK(p.arena_bytes <= 3 * tensor_bytes);
  std::size_t in_place = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    in_place += p.in_place[i];
    if (nodes[i].is<ops::input>()) CHECK(p.where[i] == storage::input);
    if (nodes[i].is<ops::constant>()) CHECK(p.where[i] == storage::constant);
  }
  CHECK(in_place >= 6);
  CHECK(p.where[g.outputs()[0]] == storage::output);

  SECTION("no two live buffers overlap") {
    for (std::size_t i = 0; i < nodes.size(); ++i)
      for (std::size_t j = i + 1; j < nodes.size(); ++j) {
        if (p.where[i] != storage::arena || p.where[j] != storage::arena || p.root[i] != i || p.root[j] != j) continue;
        if (p.in_place[j] && nodes[j].inputs[0] == i) continue;  // j takes over i's buffer
        // i is live from i to last_use[i]; j is written at j.
        const bool live_together = j <= p.last_use[i];
        const bool overlap =
            p.offset[i] < p.offset[j] + aligned_bytes(nodes[j]) && p.offset[j] < p.offset[i] + aligned_bytes(nodes[i]);
        INFO("nodes " << nodes[i].name << " and " << nodes[j].name);
        CHECK_FALSE((live_together && overlap));
      }
  }
}

TEST_CASE("inputs and outputs are never overwritten", "[runtime][planner]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {4, 5});
  const node_id r = g.relu(x, "r");  // must not run in place over the input
  const node_id s = g.sigmoid(r, "s");
  g.output(r, "relu_out");  // an output that is also read later
  g.output(g.relu(s, "t"), "final");
  const plan p = make_plan(g);
  CHECK_FALSE(p.in_place[r]);
  CHECK_FALSE(p.in_place[s]);  // r is an output
  executor e(g);
  tensor in = random_tensor({4, 5}, 3, "x");
  const std::vector<float> before(in.values<float>().begin(), in.values<float>().end());
  const auto out = e.run({{"x", in}});
  CHECK(std::equal(before.begin(), before.end(), in.values<float>().begin()));
  for (std::size_t i = 0; i < before.size(); ++i) {
    CHECK(out.at("relu_out").values<float>()[i] == std::max(before[i], 0.0f));
    CHECK(out.at("final").values<float>()[i] == Approx(1 / (1 + std::exp(-std::max(before[i], 0.0f)))));
  }
}

TEST_CASE("reported memory is the memory a run allocates", "[runtime][executor]") {
  const graph g = chain(5);
  const std::int64_t before = allocation_counter::current;
  executor e(g);
  const auto m = e.memory();
  // The executor owns exactly the arena, the scratch and the packed weights
  // (rounded to 64 bytes); the five convolutions share one packed weight.
  CHECK(m.packed == 9 * 8 * kernels::packed_weights::width * 4);
  CHECK(allocation_counter::current - before ==
        (m.arena + 63) / 64 * 64 + (m.scratch + 63) / 64 * 64 + (m.packed + 63) / 64 * 64);
  tensor x = random_tensor({1, 6, 7, 8}, 4, "x");
  allocation_counter::reset_peak();
  const std::int64_t base = allocation_counter::current;
  auto out = e.run({{"x", x}});
  // A run allocates its outputs and nothing else.
  CHECK(allocation_counter::peak - base == m.outputs);
  CHECK(allocation_counter::current - base == m.outputs);
  CHECK(m.arena < m.unplanned);
}

TEST_CASE("an executor can release the weights it packs from the graph", "[runtime][executor]") {
  graph g = chain(3);
  const node_id x = g.outputs()[0];
  const node_id gamma = g.constant(random_tensor({8}, 7, "gamma"));
  const node_id fc = g.constant(random_tensor({8, 5}, 8, "fc"));
  g.output(g.linear(g.layer_norm(x, gamma, no_node, 1e-5f, "ln"), fc, no_node, "head"), "z");
  const tensor in = random_tensor({1, 6, 7, 8}, 9, "x");
  const auto want = executor(g).run({{"x", in}});
  CHECK_THROWS_AS(g.release_constant(x), graph_error);
  executor e(g, default_pool(), std::numeric_limits<std::uint64_t>::max(), release_packed);
  auto value = [&](node_id id) -> const tensor& { return std::get<ops::constant>(g.at(id).op).value; };
  node_id conv_w = no_node;
  for (const auto& n : g.nodes())
    if (n.name == "conv0") conv_w = n.inputs[1];
  CHECK(value(conv_w).bytes() == 0);  // read by the three convolutions only, each packed
  CHECK(value(fc).bytes() == 0);
  CHECK(value(gamma).shape() == shape{8});  // layer_norm reads it as it is
  const auto got = e.run({{"x", in}});
  for (const char* name : {"y", "z"})
    CHECK(std::memcmp(got.at(name).raw(), want.at(name).raw(), want.at(name).bytes()) == 0);
  CHECK_THROWS_WITH(executor(g), Catch::Contains("was released"));
}

TEST_CASE("a run is deterministic across runs and thread counts", "[runtime][executor]") {
  const graph g = chain(4);
  tensor x = random_tensor({1, 6, 7, 8}, 5, "x");
  thread_pool one(1), two(2);
  executor e1(g, one), e2(g, two);
  const tensor a = e1.run({{"x", x}}).at("y");
  const tensor b = e1.run({{"x", x}}).at("y");
  const tensor c = e2.run({{"x", x}}).at("y");
  CHECK(std::memcmp(a.raw(), b.raw(), a.bytes()) == 0);
  CHECK(std::memcmp(a.raw(), c.raw(), a.bytes()) == 0);
}

TEST_CASE("profile table and DOT export", "[runtime][executor]") {
  const graph g = chain(2);
  executor e(g);
  e.run({{"x", random_tensor({1, 6, 7, 8}, 6, "x")}});
  const std::string table = e.profile_table();
  CHECK_THAT(table, Catch::Contains("conv1") && Catch::Contains("conv2d") && Catch::Contains("GFLOP/s") &&
                        Catch::Contains("total"));
  // conv: 2 · 42 output pixels · 9 taps · 8 · 8 FLOPs.
  CHECK(e.profile()[2].flops == 2 * 42 * 9 * 8 * 8);  // node 2 is conv0
  const std::string dot = g.to_dot();
  CHECK_THAT(dot, Catch::StartsWith("digraph") && Catch::Contains("n0 -> n2") && Catch::Contains("style=dashed"));
}

TEST_CASE("each op reports its name, FLOPs and packed weight", "[runtime][ops]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {1, 4, 5, 6, 3});
  const node_id v = g.input("v", dtype::f32, {2, 6, 7, 8});
  const node_id c3 =
      g.conv(x, g.constant(tensor::zeros(dtype::f32, {3, 3, 3, 3, 5}, "w3")), no_node, {{}, {1, 1, 1}, {}, 1}, "c3");
  const node_id ct = g.conv_transpose3d(x, g.constant(tensor::zeros(dtype::f32, {3, 2, 2, 2, 4}, "wt")), no_node, "ct");
  const node_id dw =
      g.conv(v, g.constant(tensor::zeros(dtype::f32, {3, 3, 1, 8}, "wd")), no_node, {{}, {1, 1}, {}, 8}, "dw");
  const node_id fc = g.linear(v, g.constant(tensor::zeros(dtype::f32, {8, 3}, "wl")), no_node, "fc");
  const node_id r = g.relu(fc, "r");
  const node_id flat = g.reshape(r, {84, 3}, "flat");
  custom_op op;
  op.kind = "fill";
  op.flops = 1234;
  op.run = [](std::span<const tensor* const>, tensor& out, thread_pool&, std::span<float>) {
    for (auto& e : out.values<float>()) e = 1;
  };
  const node_id u = g.custom(std::move(op), {flat}, {84, 3}, "u");
  for (auto o : {c3, ct, dw, r, u}) g.output(o, g.at(o).name);
  executor e(g);
  e.run({{"x", tensor::zeros(dtype::f32, {1, 4, 5, 6, 3})}, {"v", tensor::zeros(dtype::f32, {2, 6, 7, 8})}});

  CHECK(op_name(g.at(c3).op) == "conv3d");
  CHECK(op_name(g.at(ct).op) == "conv_transpose3d");
  CHECK(op_name(g.at(dw).op) == "conv2d");
  CHECK(op_name(g.at(fc).op) == "linear");
  CHECK(op_name(g.at(r).op) == "relu");
  CHECK(op_name(g.at(u).op) == "fill");
  // A multiply-add counts two: per output pixel, the whole weight.
  const auto& p = e.profile();
  CHECK(p[c3].flops == 2 * (4 * 5 * 6) * (27 * 3 * 5));
  CHECK(p[ct].flops == 2 * (4 * 5 * 6) * (3 * 8 * 4));  // per input voxel, 8 taps of C_in × C_out
  CHECK(p[dw].flops == 2 * (2 * 6 * 7) * (9 * 1 * 8));
  CHECK(p[fc].flops == 2 * (2 * 6 * 7) * (8 * 3));
  CHECK(p[r].flops == 2 * 6 * 7 * 3);  // elementwise: one per output element
  CHECK(p[u].flops == 1234);
  for (auto id : {x, v, flat}) {
    CHECK_FALSE(op_computes(g.at(id).op));
    CHECK(p[id].runs == 0);
  }
  // Depthwise convolutions read their weight unpacked; a linear's is one [K][N] block.
  CHECK(op_packed_layout(g.at(dw).op).blocks == 0);
  CHECK(op_packed_layout(g.at(c3).op).blocks == 1);
  const auto l = op_packed_layout(g.at(fc).op);
  CHECK((l.blocks == 1 && l.depth == 8 && l.cols == 3));
  CHECK(op_packed_layout(g.at(r).op).blocks == 0);
  CHECK(op_in_place(g.at(r).op, g.at(fc).shape, g.at(r).shape));
  CHECK_FALSE(op_in_place(g.at(fc).op, g.at(v).shape, g.at(fc).shape));
}

TEST_CASE("reshape shares its buffer; reshaped outputs are copied out", "[runtime][planner]") {
  graph g;
  const node_id x = g.input("x", dtype::f32, {2, 6});
  const node_id r = g.relu(x, "r");
  const node_id v = g.reshape(r, {3, 4}, "v");
  g.output(g.reshape(g.sigmoid(v, "s"), {12}, "flat"), "y");
  const plan p = make_plan(g);
  CHECK(p.root[v] == r);
  executor e(g);
  const tensor x_in = random_tensor({2, 6}, 7, "x");
  const auto out = e.run({{"x", x_in}});
  REQUIRE(out.at("y").shape() == shape{12});
  for (std::size_t i = 0; i < 12; ++i)
    CHECK(out.at("y").values<float>()[i] == Approx(1 / (1 + std::exp(-std::max(x_in.values<float>()[i], 0.0f)))));
}

TEST_CASE("gather_rows and scatter_rows reject index tensors entirely out of range", "[runtime][hostile]") {
  thread_pool pool(2);
  const std::int64_t rows = 4, c = 3;
  for (const std::int64_t bad :
       {std::int64_t{-1}, rows, std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min()}) {
    INFO("every index " << bad);
    const std::vector<std::int64_t> index(64, bad);
    const std::vector<float> x(static_cast<std::size_t>(64 * c), 1.0f);
    std::vector<float> y(static_cast<std::size_t>(64 * c), 7.0f);
    CHECK_THROWS_AS(kernels::gather_rows(rows, c, x.data(), index, y.data(), pool), std::out_of_range);
    CHECK(y == std::vector<float>(y.size(), 7.0f));  // untouched
    std::vector<float> z(static_cast<std::size_t>(rows * c), 7.0f);
    CHECK_THROWS_AS(kernels::scatter_rows(rows, c, x.data(), index, z.data(), pool), std::out_of_range);
    CHECK(z == std::vector<float>(z.size(), 7.0f));
  }
}
