// Memory planning: every intermediate tensor gets an offset in one arena.
//
// Walking the nodes in order, the planner allocates each node's buffer
// (first fit in a free list that coalesces neighbours), then frees the
// buffers whose last consumer this node is. An elementwise-style node
// (unary, binary of the left input's shape, layer/group norm, softmax) takes
// over its first input's buffer when that input dies here. A reshape is a
// view: it shares its input's buffer and extends its life. Graph inputs and
// constants live outside the arena; outputs get buffers of their own; none of
// them is ever reused.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <vector>

#include "sphereocc/runtime/graph.hpp"
#include "sphereocc/runtime/kernels/conv.hpp"

namespace sphereocc::rt {

enum class storage : std::uint8_t { input, constant, arena, output };

struct plan {
  std::vector<storage> where;         // per node, of its root
  std::vector<node_id> root;          // the node that owns the buffer (itself unless a reshape)
  std::vector<std::int64_t> offset;   // arena byte offset of roots in the arena
  std::vector<std::size_t> last_use;  // index of the last node reading each root (node count: outputs)
  std::vector<bool> in_place;         // node writes over its first input's buffer
  std::int64_t arena_bytes = 0;       // the arena's size
  std::int64_t output_bytes = 0;      // buffers of the graph outputs
  std::int64_t unplanned_bytes = 0;   // what the intermediates would take without reuse
  std::int64_t scratch_floats_per_thread = 0;
};

inline constexpr std::int64_t arena_alignment = 64;

inline std::int64_t aligned_bytes(const node& n) {
  const auto b = n.shape.numel() * static_cast<std::int64_t>(dtype_size(n.type));
  return (b + arena_alignment - 1) / arena_alignment * arena_alignment;
}

// The convolution problem of a conv2d (R = 2) or conv3d (R = 3) node.
template <std::size_t R>
kernels::conv_problem<R> conv_problem_of(const graph& g, const node& n) {
  const auto& x = g.at(n.inputs[0]).shape;
  const auto& w = g.at(n.inputs[1]).shape;
  const auto& a = std::get<conv_attrs>(n.attrs);
  kernels::conv_problem<R> p;
  p.batch = x[0];
  for (std::size_t d = 0; d < R; ++d) {
    p.in[d] = x[1 + d];
    p.kernel[d] = w[d];
    p.stride[d] = a.stride[d];
    p.padding[d] = a.padding[d];
    p.dilation[d] = a.dilation[d];
  }
  p.c_in = x.back();
  p.c_out = w.back();
  p.groups = a.groups;
  return p;
}

// Floats of per-thread scratch node n needs while it runs (the convolution
// kernels read their input in place and need none).
inline std::int64_t scratch_floats(const graph&, const node& n) {
  return n.kind == op_kind::custom ? std::get<custom_op>(n.attrs).scratch_floats_per_thread : 0;
}

inline bool may_run_in_place(const graph& g, const node& n) {
  switch (n.kind) {
    case op_kind::unary:
    case op_kind::layer_norm:
    case op_kind::group_norm:
    case op_kind::softmax: return true;
    case op_kind::binary: return g.at(n.inputs[0]).shape == n.shape;
    default: return false;
  }
}

inline plan make_plan(const graph& g) {
  const auto& nodes = g.nodes();
  const std::size_t count = nodes.size();
  plan p;
  p.where.resize(count);
  p.root.resize(count);
  p.offset.assign(count, -1);
  p.last_use.assign(count, 0);
  p.in_place.assign(count, false);
  std::vector<bool> is_output(count);
  for (auto o : g.outputs()) is_output[o] = true;

  for (std::size_t i = 0; i < count; ++i) {
    const auto& n = nodes[i];
    p.root[i] = n.kind == op_kind::reshape ? p.root[n.inputs[0]] : static_cast<node_id>(i);
    p.last_use[p.root[i]] = std::max(p.last_use[p.root[i]], i);
    for (auto in : n.inputs)
      if (in != no_node) p.last_use[p.root[in]] = std::max(p.last_use[p.root[in]], i);
  }
  // Outputs (and the buffers they view) live to the end.
  for (auto o : g.outputs()) p.last_use[p.root[o]] = count;

  std::map<std::int64_t, std::int64_t> free_blocks;  // offset → bytes
  auto release = [&](std::int64_t offset, std::int64_t bytes) {
    auto it = free_blocks.emplace(offset, bytes).first;
    if (auto next = std::next(it); next != free_blocks.end() && it->first + it->second == next->first) {
      it->second += next->second;
      free_blocks.erase(next);
    }
    if (it != free_blocks.begin())
      if (auto prev = std::prev(it); prev->first + prev->second == it->first) {
        prev->second += it->second;
        free_blocks.erase(it);
      }
  };
  auto allocate = [&](std::int64_t bytes) {
    for (auto it = free_blocks.begin(); it != free_blocks.end(); ++it)
      if (it->second >= bytes) {
        const std::int64_t offset = it->first, rest = it->second - bytes;
        free_blocks.erase(it);
        if (rest > 0) free_blocks.emplace(offset + bytes, rest);
        return offset;
      }
    // Grow the arena; a free block at its end is merged into the new one.
    std::int64_t offset = p.arena_bytes;
    if (!free_blocks.empty()) {
      auto last = std::prev(free_blocks.end());
      if (last->first + last->second == p.arena_bytes) {
        offset = last->first;
        free_blocks.erase(last);
      }
    }
    p.arena_bytes = offset + bytes;
    return offset;
  };

  std::vector<bool> freed(count);
  for (std::size_t i = 0; i < count; ++i) {
    const auto& n = nodes[i];
    p.scratch_floats_per_thread = std::max(p.scratch_floats_per_thread, scratch_floats(g, n));
    if (p.root[i] != i) {
      p.where[i] = p.where[p.root[i]];
      continue;
    }
    if (n.kind == op_kind::input) {
      p.where[i] = storage::input;
    } else if (n.kind == op_kind::constant) {
      p.where[i] = storage::constant;
    } else if (is_output[i]) {
      p.where[i] = storage::output;
      p.output_bytes += aligned_bytes(n);
    } else {
      p.where[i] = storage::arena;
      p.unplanned_bytes += aligned_bytes(n);
      const node_id first = n.inputs.empty() ? no_node : p.root[n.inputs[0]];
      if (may_run_in_place(g, n) && first != no_node && p.where[first] == storage::arena && !freed[first] &&
          p.last_use[first] == i && aligned_bytes(nodes[first]) == aligned_bytes(n)) {
        p.offset[i] = p.offset[first];
        p.in_place[i] = true;
        freed[first] = true;  // its block now belongs to node i
      } else {
        p.offset[i] = allocate(aligned_bytes(n));
      }
    }
    // Free the arena buffers whose last reader is this node (this node's own
    // buffer too, if nothing reads it).
    auto retire = [&](node_id r) {
      if (p.where[r] == storage::arena && !freed[r] && p.last_use[r] == i) {
        release(p.offset[r], aligned_bytes(nodes[r]));
        freed[r] = true;
      }
    };
    for (auto in : n.inputs)
      if (in != no_node) retire(p.root[in]);
    retire(static_cast<node_id>(i));
  }
  return p;
}

}  // namespace sphereocc::rt
