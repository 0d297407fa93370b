// Runs a planned graph: one arena for the intermediates (allocated once, at
// construction), one scratch buffer per thread, the weights of every conv,
// conv-transpose and linear node packed for the microkernel (at construction
// for constant weights, once per constant even when nodes share it; per run,
// into storage reserved at construction, for weights fed as inputs), and the
// outputs: a run hands out the previous run's output storage again when the
// caller no longer holds any of it, else fresh storage. A run allocates
// nothing else, so repeated runs fault no new pages in.
//
// Peak memory of a run = arena + packed weights + outputs + threads ×
// scratch, plus the weights the graph's constants view (memory()).
// Precision bf16 (opt-in, a constructor argument): every op with a bf16
// kernel (direct convolutions, the transposed convolution, linear layers) has
// its weights packed to bf16 and multiplies in bf16, accumulating in float;
// everything else is unchanged (kernels/conv.hpp).
// Results are bit-identical for the same inputs at any thread count: every
// kernel splits work by the problem, not by the threads.
// Thread safety: one run at a time per executor (a run writes its arena);
// distinct executors may run at once from any threads, sharing one pool or
// not (sphereocc/core/thread_pool.hpp), with the same results as run serially.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/runtime/planner.hpp"

namespace sphereocc::rt {

struct node_profile {
  double seconds = 0;
  std::int64_t flops = 0;
  std::int64_t bytes = 0;  // read and written
  std::int64_t runs = 0;
};

// Tag of the executor constructor that drops the graph's copies of the
// weights it packs.
struct release_packed_t {
  explicit release_packed_t() = default;
};
inline constexpr release_packed_t release_packed{};

struct memory_report {
  std::int64_t arena = 0, outputs = 0, scratch = 0, packed = 0, constants = 0, unplanned = 0;
};

class executor {
 public:
  // Plans g and allocates the arena and scratch. The graph must outlive the executor.
  // Throws std::length_error, before allocating, when the plan's arena,
  // outputs and scratch together exceed max_bytes.
  // Throws std::logic_error when a weight it must pack was released
  // (graph::release_constant), std::runtime_error for precision bf16 where
  // kernels::bf16_supported() is false (the CPU has no AVX-512 BF16).
  explicit executor(const graph& g, thread_pool& pool = default_pool(),
                    std::uint64_t max_bytes = std::numeric_limits<std::uint64_t>::max(),
                    kernels::precision pr = kernels::precision::f32)
      : executor(g, pool, max_bytes, nullptr, pr) {}
  // The same, and every constant it packs that no node reads otherwise (a
  // weight only convolutions and linear layers consume) is released from g
  // once packed, so that one copy of it is kept, not two, and peak memory
  // holds at most the weights not yet packed plus those packed.
  executor(graph& g, thread_pool& pool, std::uint64_t max_bytes, release_packed_t,
           kernels::precision pr = kernels::precision::f32)
      : executor(g, pool, max_bytes, &g, pr) {}
  // Non-copyable and non-movable: it refers to its graph and pool, and its
  // arena is its own (a copy would share it).
  executor(const executor&) = delete;
  executor& operator=(const executor&) = delete;
  ~executor() = default;

 private:
  executor(const graph& g, thread_pool& pool, std::uint64_t max_bytes, graph* releasable, kernels::precision pr)
      : graph_(g), pool_(pool), plan_(make_plan(g)), output_storage_(g.nodes().size()), profile_(g.nodes().size()) {
    if (pr == kernels::precision::bf16 && !kernels::bf16_supported())
      throw std::runtime_error(
          "executor: precision bf16 needs a CPU with AVX-512 BF16 (vdpbf16ps) and a SIMD build; this one has none");
    const double scratch_bytes =
        static_cast<double>(pool.size()) * static_cast<double>(plan_.scratch_floats_per_thread) * 4;
    const double planned =
        static_cast<double>(plan_.arena_bytes) + static_cast<double>(plan_.output_bytes) + scratch_bytes;
    if (!(planned <= static_cast<double>(max_bytes)))
      throw std::length_error("executor: the plan needs " + std::to_string(planned) + " bytes (arena " +
                              std::to_string(plan_.arena_bytes) + ", outputs " + std::to_string(plan_.output_bytes) +
                              ", scratch " + std::to_string(scratch_bytes) + "), more than the limit of " +
                              std::to_string(max_bytes));
    arena_ = allocate_storage(static_cast<std::size_t>(plan_.arena_bytes));
    const std::size_t floats = pool.size() * static_cast<std::size_t>(plan_.scratch_floats_per_thread);
    scratch_storage_ = allocate_storage(floats * sizeof(float));
    scratch_ = {reinterpret_cast<float*>(scratch_storage_.get()), floats};
    pack_all_weights(releasable, pr);
  }

 public:
  const rt::plan& plan() const { return plan_; }

  memory_report memory() const {
    memory_report m{
        plan_.arena_bytes,    plan_.output_bytes, static_cast<std::int64_t>(scratch_.size_bytes()), packed_bytes_, 0,
        plan_.unplanned_bytes};
    for (const auto& n : graph_.nodes())
      if (const auto* c = std::get_if<ops::constant>(&n.op)) m.constants += static_cast<std::int64_t>(c->value.bytes());
    return m;
  }

  // Runs the graph on `inputs` (by graph input name).
  // Returns: the graph outputs by name, owned by the caller.
  // Throws graph_error for a missing, unknown or mis-shaped input.
  std::map<std::string, tensor> run(const std::map<std::string, tensor>& inputs) {
    const auto& nodes = graph_.nodes();
    std::vector<tensor> values(nodes.size());
    for (const auto& [name, t] : inputs) {
      bool known = false;
      for (auto i : graph_.inputs()) known = known || nodes[i].name == name;
      if (!known) throw graph_error("run: '" + name + "' is not an input of the graph");
    }
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const auto& n = nodes[i];
      switch (plan_.where[i]) {
        case storage::input: {
          if (plan_.root[i] != i) break;
          const auto it = inputs.find(n.name);
          if (it == inputs.end()) throw graph_error("run: input '" + n.name + "' is missing");
          if (it->second.type() != n.type || !(it->second.shape() == n.shape))
            throw graph_error("run: input '" + n.name + "' is " + std::string(name_of(it->second.type())) +
                              it->second.shape().str() + ", the graph needs " + std::string(name_of(n.type)) +
                              n.shape.str());
          values[i] = it->second;
          break;
        }
        case storage::constant:
          if (plan_.root[i] == i) values[i] = std::get<ops::constant>(n.op).value;
          break;
        case storage::arena:
          if (plan_.root[i] == i) values[i] = tensor::view(n.type, n.shape, arena_.get() + plan_.offset[i], n.name);
          break;
        case storage::output:
          if (plan_.root[i] == i) {
            auto& kept = output_storage_[i];
            if (!kept || kept.use_count() > 1)
              kept = allocate_storage(static_cast<std::size_t>(n.shape.numel()) * dtype_size(n.type));
            values[i] = tensor::view(n.type, n.shape, kept.get(), n.name, kept);
          }
          break;
      }
      if (plan_.root[i] != i) values[i] = values[plan_.root[i]].reshaped(n.shape);
      if (!op_computes(n.op)) continue;
      const auto start = std::chrono::steady_clock::now();
      if (repack_[i]) pack(i, values[n.inputs[1]].data<float>());
      op_run(n.op, {values, n.inputs, values[i], packed_[i], pool_, scratch_});
      auto& prof = profile_[i];
      prof.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      prof.runs += 1;
      prof.flops = op_flops(n.op, n.shape);
      prof.bytes = static_cast<std::int64_t>(values[i].bytes());
      for (auto in : n.inputs)
        if (in != no_node) prof.bytes += static_cast<std::int64_t>(values[in].bytes());
    }
    std::map<std::string, tensor> out;
    for (auto o : graph_.outputs()) {
      tensor t = values[o];
      if (plan_.where[o] != storage::output || plan_.root[o] != o) {
        tensor copy = tensor::empty(t.type(), t.shape(), nodes[o].name);
        std::memcpy(copy.raw(), t.raw(), t.bytes());
        t = std::move(copy);
      }
      t.set_name(nodes[o].name);
      out.emplace(nodes[o].name, std::move(t));
    }
    return out;
  }

  const std::vector<node_profile>& profile() const { return profile_; }
  void reset_profile() { profile_.assign(profile_.size(), {}); }

  // Returns: the per-node profile as a text table (mean time per run, GFLOP/s,
  // GB/s), slowest first, with totals.
  std::string profile_table() const {
    const auto& nodes = graph_.nodes();
    std::vector<std::size_t> order;
    double total = 0;
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (profile_[i].runs) {
        order.push_back(i);
        total += profile_[i].seconds / static_cast<double>(profile_[i].runs);
      }
    std::sort(order.begin(), order.end(), [&](auto a, auto b) {
      return profile_[a].seconds / static_cast<double>(profile_[a].runs) >
             profile_[b].seconds / static_cast<double>(profile_[b].runs);
    });
    std::string table;
    char line[256];
    std::snprintf(line, sizeof line, "%-40s %-18s %-22s %10s %6s %9s %8s\n", "node", "op", "shape", "ms", "%",
                  "GFLOP/s", "GB/s");
    table += line;
    for (auto i : order) {
      const auto& p = profile_[i];
      const double t = p.seconds / static_cast<double>(p.runs);
      std::snprintf(line, sizeof line, "%-40.40s %-18.18s %-22.22s %10.3f %6.1f %9.1f %8.1f\n", nodes[i].name.c_str(),
                    std::string(op_name(nodes[i].op)).c_str(), nodes[i].shape.str().c_str(), t * 1e3, 100 * t / total,
                    static_cast<double>(p.flops) / t * 1e-9, static_cast<double>(p.bytes) / t * 1e-9);
      table += line;
    }
    std::snprintf(line, sizeof line, "%-82s %10.3f\n", "total", total * 1e3);
    return table + line;
  }

 private:
  // Reserves and fills the packed weights: one copy per constant weight and
  // layout, one buffer per node whose weight is not a constant. With
  // `releasable`, releases each constant read only as a packed weight once
  // its last layout is packed.
  void pack_all_weights(graph* releasable, kernels::precision pr) {
    const auto& nodes = graph_.nodes();
    packed_.assign(nodes.size(), {});
    repack_.assign(nodes.size(), false);
    std::vector<std::int64_t> offset(nodes.size(), -1);
    std::map<std::array<std::int64_t, 5>, std::int64_t> shared;  // (constant, layout) → offset
    std::int64_t floats = 0;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const auto l = op_packed_layout(nodes[i].op, pr);
      if (l.blocks == 0) continue;
      packed_[i] = l;
      const node_id w = nodes[i].inputs[1];
      repack_[i] = !graph_.at(w).is<ops::constant>();
      if (!repack_[i]) {
        const auto [it, fresh] = shared.try_emplace({w, l.blocks, l.depth, l.cols, l.segment}, floats);
        offset[i] = it->second;
        if (!fresh) continue;
      } else {
        offset[i] = floats;
      }
      floats += (l.floats() + 15) / 16 * 16;
    }
    packed_bytes_ = floats * static_cast<std::int64_t>(sizeof(float));
    if (floats == 0) return;
    // Per constant: how many layouts of it remain to pack, -1 once anything
    // reads it other than as a packed weight (it is never released then).
    std::vector<std::int64_t> layouts_left(nodes.size(), 0);
    for (const auto& [key, at] : shared) ++layouts_left[static_cast<std::size_t>(key[0])];
    for (std::size_t i = 0; i < nodes.size(); ++i)
      for (std::size_t k = 0; k < nodes[i].inputs.size(); ++k)
        if (nodes[i].inputs[k] != no_node && (k != 1 || packed_[i].blocks == 0 || repack_[i]))
          layouts_left[nodes[i].inputs[k]] = -1;
    for (const node_id o : graph_.outputs()) layouts_left[o] = -1;
    packed_storage_ = allocate_storage(static_cast<std::size_t>(packed_bytes_));
    float* base = reinterpret_cast<float*>(packed_storage_.get());
    std::vector<bool> done(static_cast<std::size_t>(floats / 16), false);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (offset[i] < 0) continue;
      packed_[i].data = base + offset[i];
      if (repack_[i] || done[static_cast<std::size_t>(offset[i] / 16)]) continue;
      done[static_cast<std::size_t>(offset[i] / 16)] = true;
      const node_id w = nodes[i].inputs[1];
      const tensor& value = std::get<ops::constant>(graph_.at(w).op).value;
      if (value.shape() != graph_.at(w).shape)
        throw std::logic_error("executor: weight '" + graph_.at(w).name + "' was released from the graph");
      pack(i, value.data<float>());
      if (releasable && --layouts_left[w] == 0) releasable->release_constant(w);
    }
  }

  // Packs node i's weight w into the storage packed_[i] points at.
  void pack(std::size_t i, const float* w) {
    packed_[i] = op_pack(graph_.nodes()[i].op, w, packed_[i], const_cast<float*>(packed_[i].data));
  }

  const graph& graph_;
  thread_pool& pool_;
  rt::plan plan_;
  std::shared_ptr<std::byte> arena_, scratch_storage_, packed_storage_;
  std::span<float> scratch_;
  std::vector<std::shared_ptr<std::byte>> output_storage_;  // per output root, see the header
  std::vector<kernels::packed_weights> packed_;
  std::vector<bool> repack_;
  std::int64_t packed_bytes_ = 0;
  std::vector<node_profile> profile_;
};

}  // namespace sphereocc::rt
