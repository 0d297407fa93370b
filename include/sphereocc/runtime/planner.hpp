// Memory planning: every intermediate tensor gets an offset in one arena.
//
// Walking the nodes in order, the planner allocates each node's buffer
// (first fit in a free list that coalesces neighbours), then frees the
// buffers whose last consumer this node is. A node whose op allows it
// (in_place() in runtime/ops.hpp: unary, binary of the left input's shape,
// layer/group norm, softmax) takes over its first input's buffer when that
// input dies here. A reshape is a view: it shares its input's buffer and
// extends its life. Graph inputs and constants live outside the arena;
// outputs get buffers of their own; none of them is ever reused.
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <vector>

#include "sphereocc/runtime/graph.hpp"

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

namespace detail {

// Fills p.root (a reshape's root is its input's) and p.last_use (the last
// node reading each root; outputs, and the buffers they view, live to the end).
inline void find_last_uses(const graph& g, plan& p) {
  const auto& nodes = g.nodes();
  const std::size_t count = nodes.size();
  for (std::size_t i = 0; i < count; ++i) {
    const auto& n = nodes[i];
    p.root[i] = n.is<ops::reshape>() ? p.root[n.inputs[0]] : static_cast<node_id>(i);
    p.last_use[p.root[i]] = std::max(p.last_use[p.root[i]], i);
    for (auto in : n.inputs)
      if (in != no_node) p.last_use[p.root[in]] = std::max(p.last_use[p.root[in]], i);
  }
  for (auto o : g.outputs()) p.last_use[p.root[o]] = count;
}

// The arena's free list: first fit, neighbours coalesced, the arena grown at
// its end when no free block fits.
class arena_allocator {
 public:
  explicit arena_allocator(std::int64_t& arena_bytes) : arena_bytes_(arena_bytes) {}

  void release(std::int64_t offset, std::int64_t bytes) {
    auto it = free_blocks_.emplace(offset, bytes).first;
    if (auto next = std::next(it); next != free_blocks_.end() && it->first + it->second == next->first) {
      it->second += next->second;
      free_blocks_.erase(next);
    }
    if (it != free_blocks_.begin())
      if (auto prev = std::prev(it); prev->first + prev->second == it->first) {
        prev->second += it->second;
        free_blocks_.erase(it);
      }
  }

  std::int64_t allocate(std::int64_t bytes) {
    for (auto it = free_blocks_.begin(); it != free_blocks_.end(); ++it)
      if (it->second >= bytes) {
        const std::int64_t offset = it->first, rest = it->second - bytes;
        free_blocks_.erase(it);
        if (rest > 0) free_blocks_.emplace(offset + bytes, rest);
        return offset;
      }
    // Grow the arena; a free block at its end is merged into the new one.
    std::int64_t offset = arena_bytes_;
    if (!free_blocks_.empty()) {
      auto last = std::prev(free_blocks_.end());
      if (last->first + last->second == arena_bytes_) {
        offset = last->first;
        free_blocks_.erase(last);
      }
    }
    arena_bytes_ = offset + bytes;
    return offset;
  }

 private:
  std::int64_t& arena_bytes_;
  std::map<std::int64_t, std::int64_t> free_blocks_;  // offset → bytes
};

}  // namespace detail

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
  detail::find_last_uses(g, p);
  detail::arena_allocator arena(p.arena_bytes);

  std::vector<bool> freed(count);
  for (std::size_t i = 0; i < count; ++i) {
    const auto& n = nodes[i];
    p.scratch_floats_per_thread = std::max(p.scratch_floats_per_thread, op_scratch_floats(n.op));
    if (p.root[i] != i) {
      p.where[i] = p.where[p.root[i]];
      continue;
    }
    if (n.is<ops::input>()) {
      p.where[i] = storage::input;
    } else if (n.is<ops::constant>()) {
      p.where[i] = storage::constant;
    } else if (is_output[i]) {
      p.where[i] = storage::output;
      p.output_bytes += aligned_bytes(n);
    } else {
      p.where[i] = storage::arena;
      p.unplanned_bytes += aligned_bytes(n);
      const node_id first = n.inputs.empty() ? no_node : p.root[n.inputs[0]];
      if (first != no_node && op_in_place(n.op, nodes[n.inputs[0]].shape, n.shape) &&
          p.where[first] == storage::arena && !freed[first] && p.last_use[first] == i &&
          aligned_bytes(nodes[first]) == aligned_bytes(n)) {
        p.offset[i] = p.offset[first];
        p.in_place[i] = true;
        freed[first] = true;  // its block now belongs to node i
      } else {
        p.offset[i] = arena.allocate(aligned_bytes(n));
      }
    }
    // Free the arena buffers whose last reader is this node (this node's own
    // buffer too, if nothing reads it).
    auto retire = [&](node_id r) {
      if (p.where[r] == storage::arena && !freed[r] && p.last_use[r] == i) {
        arena.release(p.offset[r], aligned_bytes(nodes[r]));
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
