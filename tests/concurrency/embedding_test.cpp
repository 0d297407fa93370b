// The library inside a multi-threaded program: four threads, each with its
// own network (weights loaded on its own, its own image; its own accumulator,
// its own sampler inputs), all on the default pool at once,
// 20 runs each; every output must be bit-identical to a serial run's.
#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <thread>
#include <type_traits>
#include <vector>

#include "sphereocc/grid/volumes.hpp"
#include "sphereocc/metrics/occupancy_accumulator.hpp"
#include "sphereocc/model/sphereocc.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"
#include "sphereocc/sampling/grid_sample.hpp"
#include "support/python_oracle.hpp"

using namespace sphereocc;

namespace {

constexpr int callers = 4, runs = 20;

// Runs body(caller) on `callers` threads at once; returns how many calls
// reported a mismatch (body returns false).
int concurrently(const std::function<bool(int)>& body) {
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < callers; ++c)
    threads.emplace_back([&, c] {
      for (int r = 0; r < runs; ++r)
        if (!body(c)) ++mismatches;
    });
  for (auto& t : threads) t.join();
  return mismatches;
}

template <class T>
bool same_bits(std::span<const T> a, std::span<const T> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

// A network small enough to run 160 times in a test, every block present.
model::config small_config() {
  model::config c = model::config::tiny();
  c.depth = 18;
  c.stage_with_dcn = {false, false, false, false};
  c.image_width = 64;
  c.image_height = 32;
  c.grid_levels = {{8, 8, 4}, {4, 4, 2}, {2, 2, 1}};
  c.csrr_regions = {{2, 2, 2}, {2, 2, 2}, {2, 2, 1}};
  c.fpn_channels = 16;
  c.embed_dims = c.ffn_dims = {16, 16, 16};
  c.num_layers = {1, 1, 1};
  c.num_points = {2, 2, 2};
  c.conv_input = c.conv_output = std::vector<std::int64_t>(7, 16);
  return c;
}

std::vector<float> copy_of(const rt::tensor& t) {
  const auto v = t.values<float>();
  return {v.begin(), v.end()};
}

// Objects other objects refer into can neither be copied nor moved (a
// moved network's executor would run the old graph).
template <class T>
constexpr bool pinned = !std::is_copy_constructible_v<T> && !std::is_move_constructible_v<T> &&
                        !std::is_copy_assignable_v<T> && !std::is_move_assignable_v<T>;
static_assert(pinned<model::network> && pinned<rt::executor> && pinned<thread_pool>);

}  // namespace

TEST_CASE("networks of their own, run from 4 threads on the default pool, match serial runs", "[concurrency]") {
  const auto dir = std::filesystem::temp_directory_path() / "sphereocc_concurrency_networks";
  std::filesystem::create_directories(dir);
  const auto config_path = dir / "config.json";
  std::ofstream(config_path) << small_config().to_json();
  std::vector<std::unique_ptr<rt::weight_store>> weights;
  std::vector<std::unique_ptr<model::network>> nets;
  std::vector<rt::tensor> inputs;
  // Serial runs first: the outputs every concurrent run must reproduce.
  std::vector<std::vector<std::uint8_t>> labels;
  std::vector<std::array<std::vector<float>, 4>> logits;
  const auto path = dir / "weights.safetensors";
  test::run_python("tools/reference/sphereocc_ref/run.py",
                   "--config " + config_path.string() + " --seed 3 --write-weights " + path.string());
  for (int c = 0; c < callers; ++c) {
    weights.push_back(std::make_unique<rt::weight_store>(path));
    nets.push_back(std::make_unique<model::network>(model::network::config_of(*weights.back()), *weights.back()));
    std::mt19937 rng(100 + static_cast<unsigned>(c));
    std::vector<std::uint8_t> rgb(64 * 32 * 3);
    for (auto& v : rgb) v = static_cast<std::uint8_t>(rng());
    inputs.push_back(nets.back()->preprocess(rgb, 64, 32, 3));
    const auto r = nets.back()->run(inputs.back());
    labels.push_back(r.labels);
    logits.push_back({copy_of(r.logits[0]), copy_of(r.logits[1]), copy_of(r.logits[2]), copy_of(r.logits[3])});
  }
  // Different images give different outputs (else the test could not tell callers apart).
  CHECK(logits[0][3] != logits[1][3]);

  CHECK(concurrently([&](int c) {
          const auto r = nets[static_cast<std::size_t>(c)]->run(inputs[static_cast<std::size_t>(c)]);
          bool same = r.labels == labels[static_cast<std::size_t>(c)];
          for (std::size_t s = 0; s < 4; ++s)
            same = same && same_bits(r.logits[s].values<float>(),
                                     std::span<const float>(logits[static_cast<std::size_t>(c)][s]));
          return same;
        }) == 0);
  nets.clear();
  weights.clear();
  std::filesystem::remove_all(dir);
}

TEST_CASE("occupancy accumulators of their own, fed from 4 threads, match serial ones", "[concurrency]") {
  const voxel_grid<> grid({40, 40, 16}, surroundocc_range);
  const auto n = static_cast<std::size_t>(grid.size());
  partition_options o;
  o.fovs = {{180, 60}};
  std::vector<std::vector<std::uint8_t>> gt(callers), pred(callers);
  std::vector<occupancy_counts> want;
  for (int c = 0; c < callers; ++c) {
    std::mt19937 rng(7 + static_cast<unsigned>(c));
    for (auto* v : {&gt[static_cast<std::size_t>(c)], &pred[static_cast<std::size_t>(c)]}) {
      v->resize(n);
      for (auto& l : *v) l = rng() % 4 == 0 ? static_cast<std::uint8_t>(rng() % 17) : std::uint8_t{0};
    }
    occupancy_accumulator serial(surroundocc_protocol(16), grid, o);
    for (int r = 0; r < runs; ++r) serial.add({gt[static_cast<std::size_t>(c)], pred[static_cast<std::size_t>(c)]});
    want.push_back(serial.counts());
  }
  std::vector<std::unique_ptr<occupancy_accumulator>> accs;
  for (int c = 0; c < callers; ++c)
    accs.push_back(std::make_unique<occupancy_accumulator>(surroundocc_protocol(16), grid, o));
  CHECK(concurrently([&](int c) {
          const auto i = static_cast<std::size_t>(c);
          accs[i]->add({gt[i], pred[i]});
          return true;
        }) == 0);
  for (int c = 0; c < callers; ++c)
    CHECK(accs[static_cast<std::size_t>(c)]->counts() == want[static_cast<std::size_t>(c)]);
}

TEST_CASE("samplers called from 4 threads on the default pool match serial calls", "[concurrency]") {
  // grid_sample: [1, 8, 16, 24] maps sampled at 32 x 32 points.
  const feature_map_shape map{1, 8, 16, 24};
  constexpr std::int64_t out_h = 32, out_w = 32;
  // Deformable attention: two levels, 50 queries.
  const std::array<attention_level, 2> levels{{{8, 12, 0}, {4, 6, 96}}};
  const deformable_attention_shape att{1, 50, 2, 8, 3, 96 + 24};
  const std::size_t att_samples = 1 * 50 * 2 * 2 * 3;
  struct inputs {
    std::vector<float> map, grid, value, locations, weights, sampled, attended;
  };
  std::vector<inputs> in(callers);
  auto sample = [&](const inputs& x, std::vector<float>& out) {
    out.assign(static_cast<std::size_t>(map.batch * map.channels * out_h * out_w), 0);
    grid_sample<float>(x.map, map, x.grid, out_h, out_w, out);
  };
  auto attend = [&](const inputs& x, std::vector<float>& out) {
    out.assign(static_cast<std::size_t>(att.queries * att.heads * att.head_dim), 0);
    multi_scale_deformable_attention<float>(x.value, levels, x.locations, x.weights, out, att);
  };
  for (int c = 0; c < callers; ++c) {
    auto& x = in[static_cast<std::size_t>(c)];
    std::mt19937 rng(11 + static_cast<unsigned>(c));
    std::uniform_real_distribution<float> u(-1.2f, 1.2f), unit(0.0f, 1.0f);
    auto fill = [&](std::vector<float>& v, std::size_t size, auto& d) {
      v.resize(size);
      for (auto& e : v) e = d(rng);
    };
    fill(x.map, static_cast<std::size_t>(map.elements("test")), u);
    fill(x.grid, static_cast<std::size_t>(out_h * out_w * 2), u);
    fill(x.value, static_cast<std::size_t>(att.value_rows * att.heads * att.head_dim), u);
    fill(x.locations, att_samples * 2, unit);
    fill(x.weights, att_samples, unit);
    sample(x, x.sampled);
    attend(x, x.attended);
  }
  CHECK(in[0].sampled != in[1].sampled);
  CHECK(concurrently([&](int c) {
          const auto& x = in[static_cast<std::size_t>(c)];
          std::vector<float> s, a;
          sample(x, s);
          attend(x, a);
          return same_bits<float>(s, x.sampled) && same_bits<float>(a, x.attended);
        }) == 0);
}
