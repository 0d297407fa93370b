// A tensor graph: building records nodes and infers their shapes; nothing is
// computed until an executor (runtime/executor.hpp) runs a plan of it.
//
// Nodes are appended in order and may only consume earlier nodes, so every
// graph is acyclic and in topological order by construction; an input id that
// does not name an earlier node is rejected as dangling. Every builder call
// checks dtypes and shapes and throws graph_error naming the node, its op and
// the mismatch.
//
// Layouts are the runtime's (runtime/tensor.hpp): channels-last features;
// conv weights tap-major [K..][C_in/g][C_out]; linear weights [K][N] (PyTorch's
// [N][K] transposed at load).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/runtime/kernels/elementwise.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt {

class graph_error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

using node_id = std::uint32_t;
inline constexpr node_id no_node = std::numeric_limits<node_id>::max();

enum class op_kind : std::uint8_t {
  input,
  constant,
  conv2d,
  conv3d,
  conv_transpose3d,
  linear,
  layer_norm,
  group_norm,
  unary,
  binary,
  softmax,
  max_pool2d,
  avg_pool,
  upsample_nearest,
  concat,
  reshape,
  permute,
  gather_rows,
  scatter_rows,
  custom
};

const char* op_name(op_kind k);

struct conv_attrs {
  std::vector<std::int64_t> stride, padding, dilation;  // one per spatial axis
  std::int64_t groups = 1;
};
struct norm_attrs {
  std::int64_t groups = 1;  // group_norm only
  float eps = 1e-5f;
};
struct pool_attrs {
  std::int64_t kernel = 3, stride = 2, padding = 1;
};
struct avg_pool_attrs {
  std::vector<std::int64_t> kernel, stride;  // per spatial axis
};
struct resample_attrs {
  std::vector<std::int64_t> factor;  // per spatial axis
};
struct permute_attrs {
  std::vector<std::size_t> perm;
};
struct scatter_attrs {
  std::int64_t rows = 0;
};

// A user-defined op: the runtime calls run(inputs, output, pool) with the
// node's input tensors and its planned output; flops and scratch are what the
// profiler reports and the planner reserves.
struct custom_op {
  std::string kind;  // shown in profiles and DOT
  std::function<void(std::span<const tensor* const>, tensor&, thread_pool&, std::span<float> scratch)> run;
  std::int64_t flops = 0;
  std::int64_t scratch_floats_per_thread = 0;
};

using op_attrs = std::variant<std::monostate, conv_attrs, norm_attrs, pool_attrs, avg_pool_attrs, resample_attrs,
                              permute_attrs, scatter_attrs, kernels::unary_op, kernels::binary_op, custom_op>;

struct node {
  op_kind kind;
  std::string name;
  std::vector<node_id> inputs;  // no_node for an absent optional input (a bias)
  dtype type;
  rt::shape shape;
  op_attrs attrs;
  tensor value;  // constants only
};

class graph {
 public:
  const std::vector<node>& nodes() const { return nodes_; }
  const node& at(node_id id) const { return nodes_.at(id); }
  const std::vector<node_id>& outputs() const { return outputs_; }
  const std::vector<node_id>& inputs() const { return inputs_; }

  // A tensor supplied at run time, by name.
  node_id input(std::string name, dtype type, const rt::shape& s) {
    for (auto i : inputs_)
      if (nodes_[i].name == name) throw graph_error("graph: duplicate input '" + name + "'");
    inputs_.push_back(append({op_kind::input, std::move(name), {}, type, s, {}, {}}));
    return inputs_.back();
  }

  // A tensor known at build time (a weight, a table); the graph keeps it alive.
  node_id constant(tensor t) {
    node n{op_kind::constant, t.name(), {}, t.type(), t.shape(), {}, std::move(t)};
    return append(std::move(n));
  }

  // Marks a node as a graph output; its buffer is never reused.
  void output(node_id id, std::string name) {
    check_id(id, name, "output");
    nodes_[id].name = std::move(name);
    outputs_.push_back(id);
  }

  // x [N][S..][C_in] (R spatial axes, R = 2 or 3), w [K..][C_in/g][C_out], bias [C_out].
  node_id conv(node_id x, node_id w, node_id bias, conv_attrs a, std::string name) {
    const auto& sx = f32(x, name, "conv", "input");
    const auto& sw = f32(w, name, "conv", "weight");
    const std::size_t r = sx.rank() - 2;
    if ((r != 2 && r != 3) || sw.rank() != r + 2)
      fail(name, "conv",
           "needs a [N][S..][C] input of 2 or 3 spatial axes and a weight of rank " + std::to_string(r + 2) + ", got " +
               sx.str() + " and " + sw.str());
    for (auto* v : {&a.stride, &a.padding, &a.dilation})
      if (v->empty()) v->assign(r, v == &a.padding ? 0 : 1);
    if (a.stride.size() != r || a.padding.size() != r || a.dilation.size() != r)
      fail(name, "conv", "stride, padding and dilation need one value per spatial axis");
    if (a.groups < 1 || sx.back() % a.groups || sw.back() % a.groups || sw.back(1) * a.groups != sx.back())
      fail(name, "conv",
           "input channels " + std::to_string(sx.back()) + " do not match weight " + sw.str() + " with groups " +
               std::to_string(a.groups));
    std::vector<std::int64_t> out{sx[0]};
    for (std::size_t d = 0; d < r; ++d) {
      if (a.stride[d] < 1 || a.dilation[d] < 1 || a.padding[d] < 0)
        fail(name, "conv", "stride and dilation must be >= 1 and padding >= 0");
      const std::int64_t o = (sx[1 + d] + 2 * a.padding[d] - a.dilation[d] * (sw[d] - 1) - 1) / a.stride[d] + 1;
      if (o < 1) fail(name, "conv", "input " + sx.str() + " is too small for kernel " + sw.str());
      out.push_back(o);
    }
    out.push_back(sw.back());
    check_bias(bias, sw.back(), name, "conv");
    return append({r == 2 ? op_kind::conv2d : op_kind::conv3d,
                   std::move(name),
                   {x, w, bias},
                   dtype::f32,
                   rt::shape(out),
                   std::move(a),
                   {}});
  }

  // ConvTranspose3d kernel 2 stride 2: x [N][D0][D1][D2][C_in], w [C_in][2][2][2][C_out].
  node_id conv_transpose3d(node_id x, node_id w, node_id bias, std::string name) {
    const auto& sx = f32(x, name, "conv_transpose3d", "input");
    const auto& sw = f32(w, name, "conv_transpose3d", "weight");
    if (sx.rank() != 5 || sw.rank() != 5 || sw[0] != sx.back() || sw[1] != 2 || sw[2] != 2 || sw[3] != 2)
      fail(name, "conv_transpose3d",
           "needs x [N][D0][D1][D2][C] and w [C][2][2][2][C_out], got " + sx.str() + " and " + sw.str());
    check_bias(bias, sw.back(), name, "conv_transpose3d");
    return append({op_kind::conv_transpose3d,
                   std::move(name),
                   {x, w, bias},
                   dtype::f32,
                   rt::shape{sx[0], 2 * sx[1], 2 * sx[2], 2 * sx[3], sw.back()},
                   {},
                   {}});
  }

  // x [.., K], w [K][N], bias [N] → [.., N].
  node_id linear(node_id x, node_id w, node_id bias, std::string name) {
    const auto& sx = f32(x, name, "linear", "input");
    const auto& sw = f32(w, name, "linear", "weight");
    if (sx.rank() < 1 || sw.rank() != 2 || sw[0] != sx.back())
      fail(name, "linear", "input " + sx.str() + " does not match weight " + sw.str() + " ([K][N])");
    check_bias(bias, sw[1], name, "linear");
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    out.back() = sw[1];
    return append({op_kind::linear, std::move(name), {x, w, bias}, dtype::f32, rt::shape(out), {}, {}});
  }

  // Normalises over the last axis; gamma, beta [C] (either may be no_node).
  node_id layer_norm(node_id x, node_id gamma, node_id beta, float eps, std::string name) {
    const auto& sx = f32(x, name, "layer_norm", "input");
    check_bias(gamma, sx.back(), name, "layer_norm");
    check_bias(beta, sx.back(), name, "layer_norm");
    return append({op_kind::layer_norm, std::move(name), {x, gamma, beta}, dtype::f32, sx, norm_attrs{1, eps}, {}});
  }

  // GroupNorm over x [N][S..][C]; gamma, beta [C].
  node_id group_norm(node_id x, node_id gamma, node_id beta, std::int64_t groups, float eps, std::string name) {
    const auto& sx = f32(x, name, "group_norm", "input");
    if (sx.rank() < 2 || groups < 1 || sx.back() % groups)
      fail(name, "group_norm", std::to_string(groups) + " groups do not divide the channels of " + sx.str());
    check_bias(gamma, sx.back(), name, "group_norm");
    check_bias(beta, sx.back(), name, "group_norm");
    return append(
        {op_kind::group_norm, std::move(name), {x, gamma, beta}, dtype::f32, sx, norm_attrs{groups, eps}, {}});
  }

  node_id unary(kernels::unary_op op, node_id x, std::string name) {
    const auto s = f32(x, name, kernels::op_name(op), "input");
    return append({op_kind::unary, std::move(name), {x}, dtype::f32, s, op, {}});
  }
  node_id relu(node_id x, std::string name) { return unary(kernels::unary_op::relu, x, std::move(name)); }
  node_id silu(node_id x, std::string name) { return unary(kernels::unary_op::silu, x, std::move(name)); }
  node_id sigmoid(node_id x, std::string name) { return unary(kernels::unary_op::sigmoid, x, std::move(name)); }
  node_id gelu(node_id x, std::string name) { return unary(kernels::unary_op::gelu, x, std::move(name)); }

  // a op b with numpy broadcasting.
  node_id binary(kernels::binary_op op, node_id a, node_id b, std::string name) {
    const auto& sa = f32(a, name, kernels::op_name(op), "left input");
    const auto& sb = f32(b, name, kernels::op_name(op), "right input");
    rt::shape s;
    try {
      s = kernels::broadcast_shape(sa, sb, name);
    } catch (const std::invalid_argument& e) {
      fail(name, kernels::op_name(op), e.what());
    }
    return append({op_kind::binary, std::move(name), {a, b}, dtype::f32, s, op, {}});
  }
  node_id add(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::add, a, b, std::move(name)); }
  node_id sub(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::sub, a, b, std::move(name)); }
  node_id mul(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::mul, a, b, std::move(name)); }

  // Softmax over the last axis.
  node_id softmax(node_id x, std::string name) {
    const auto s = f32(x, name, "softmax", "input");
    return append({op_kind::softmax, std::move(name), {x}, dtype::f32, s, {}, {}});
  }

  // 2D max pooling of x [N][H][W][C].
  node_id max_pool2d(node_id x, pool_attrs a, std::string name) {
    const auto& sx = f32(x, name, "max_pool2d", "input");
    if (sx.rank() != 4 || a.kernel < 1 || a.stride < 1 || a.padding < 0 || 2 * a.padding > a.kernel)
      fail(name, "max_pool2d", "needs [N][H][W][C] and 0 <= 2*padding <= kernel, got " + sx.str());
    const std::int64_t ho = (sx[1] + 2 * a.padding - a.kernel) / a.stride + 1;
    const std::int64_t wo = (sx[2] + 2 * a.padding - a.kernel) / a.stride + 1;
    if (ho < 1 || wo < 1) fail(name, "max_pool2d", "input " + sx.str() + " smaller than the kernel");
    return append({op_kind::max_pool2d, std::move(name), {x}, dtype::f32, rt::shape{sx[0], ho, wo, sx[3]}, a, {}});
  }

  // Average pooling of x [N][S..][C] (1 to 3 spatial axes), no padding; an
  // empty stride means stride = kernel (non-overlapping windows).
  node_id avg_pool(node_id x, avg_pool_attrs a, std::string name) {
    const auto& sx = f32(x, name, "avg_pool", "input");
    if (sx.rank() < 3 || sx.rank() > 5 || a.kernel.size() != sx.rank() - 2)
      fail(name, "avg_pool", "needs one kernel extent per spatial axis of " + sx.str());
    if (a.stride.empty()) a.stride = a.kernel;
    if (a.stride.size() != a.kernel.size()) fail(name, "avg_pool", "needs one stride per spatial axis");
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    for (std::size_t d = 0; d < a.kernel.size(); ++d) {
      if (a.kernel[d] < 1 || a.stride[d] < 1 || a.kernel[d] > sx[1 + d])
        fail(name, "avg_pool", "kernel and stride must be >= 1 and the kernel fit " + sx.str());
      out[1 + d] = (sx[1 + d] - a.kernel[d]) / a.stride[d] + 1;
    }
    return append({op_kind::avg_pool, std::move(name), {x}, dtype::f32, rt::shape(out), std::move(a), {}});
  }

  // Nearest upsampling of x [N][S..][C] by an integer factor per spatial axis.
  node_id upsample_nearest(node_id x, resample_attrs a, std::string name) {
    const auto& sx = f32(x, name, "upsample_nearest", "input");
    if (sx.rank() < 3 || sx.rank() > 5 || a.factor.size() != sx.rank() - 2)
      fail(name, "upsample_nearest", "needs one factor per spatial axis of " + sx.str());
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    for (std::size_t d = 0; d < a.factor.size(); ++d) {
      if (a.factor[d] < 1) fail(name, "upsample_nearest", "factors must be >= 1");
      out[1 + d] *= a.factor[d];
    }
    return append({op_kind::upsample_nearest, std::move(name), {x}, dtype::f32, rt::shape(out), std::move(a), {}});
  }

  // Concatenation over the last axis; all other extents equal.
  node_id concat(node_id a, node_id b, std::string name) {
    const auto& sa = f32(a, name, "concat", "left input");
    const auto& sb = f32(b, name, "concat", "right input");
    bool ok = sa.rank() == sb.rank() && sa.rank() >= 1;
    for (std::size_t d = 0; ok && d + 1 < sa.rank(); ++d) ok = sa[d] == sb[d];
    if (!ok) fail(name, "concat", "shapes " + sa.str() + " and " + sb.str() + " differ before the last axis");
    std::vector<std::int64_t> out(sa.dims().begin(), sa.dims().end());
    out.back() += sb.back();
    return append({op_kind::concat, std::move(name), {a, b}, dtype::f32, rt::shape(out), {}, {}});
  }

  // The same elements under another shape of equal size (a view, no copy).
  node_id reshape(node_id x, const rt::shape& s, std::string name) {
    check_id(x, name, "reshape");
    if (nodes_[x].shape.numel() != s.numel())
      fail(name, "reshape", "cannot reshape " + nodes_[x].shape.str() + " to " + s.str());
    return append({op_kind::reshape, std::move(name), {x}, nodes_[x].type, s, {}, {}});
  }

  // Output axis i is input axis perm[i].
  node_id permute(node_id x, std::vector<std::size_t> perm, std::string name) {
    check_id(x, name, "permute");
    const auto& sx = nodes_[x].shape;
    std::vector<bool> seen(sx.rank());
    std::vector<std::int64_t> out;
    for (auto p : perm) {
      if (p >= sx.rank() || seen[p]) fail(name, "permute", "not a permutation of the axes of " + sx.str());
      seen[p] = true;
      out.push_back(sx[p]);
    }
    if (perm.size() != sx.rank()) fail(name, "permute", "not a permutation of the axes of " + sx.str());
    return append(
        {op_kind::permute, std::move(name), {x}, nodes_[x].type, rt::shape(out), permute_attrs{std::move(perm)}, {}});
  }

  // Rows of x [R][C] picked by index [M] (i64) → [M][C].
  node_id gather_rows(node_id x, node_id index, std::string name) {
    const auto& sx = f32(x, name, "gather_rows", "input");
    const auto& si = typed(index, dtype::i64, name, "gather_rows", "index");
    if (sx.rank() != 2 || si.rank() != 1) fail(name, "gather_rows", "needs x [R][C] and index [M]");
    return append({op_kind::gather_rows, std::move(name), {x, index}, dtype::f32, rt::shape{si[0], sx[1]}, {}, {}});
  }

  // zeros [rows][C] with row index[i] = x[i]: the inverse of gather_rows.
  node_id scatter_rows(node_id x, node_id index, std::int64_t rows, std::string name) {
    const auto& sx = f32(x, name, "scatter_rows", "input");
    const auto& si = typed(index, dtype::i64, name, "scatter_rows", "index");
    if (sx.rank() != 2 || si.rank() != 1 || si[0] != sx[0] || rows < sx[0])
      fail(name, "scatter_rows", "needs x [M][C], index [M] and rows >= M");
    return append({op_kind::scatter_rows,
                   std::move(name),
                   {x, index},
                   dtype::f32,
                   rt::shape{rows, sx[1]},
                   scatter_attrs{rows},
                   {}});
  }

  // A user-defined f32 op with a given output shape.
  node_id custom(custom_op op, std::vector<node_id> inputs, const rt::shape& out, std::string name) {
    for (auto i : inputs) check_id(i, name, op.kind.c_str());
    return append({op_kind::custom, std::move(name), std::move(inputs), dtype::f32, out, std::move(op), {}});
  }

  // Returns: the graph in Graphviz DOT, one box per node labelled with its
  // name, op and shape.
  std::string to_dot() const;

 private:
  node_id append(node n) {
    if (nodes_.size() >= no_node) throw graph_error("graph: too many nodes");
    nodes_.push_back(std::move(n));
    return static_cast<node_id>(nodes_.size() - 1);
  }
  [[noreturn]] static void fail(const std::string& name, const std::string& op, const std::string& what) {
    throw graph_error("graph: node '" + name + "' (" + op + "): " + what);
  }
  void check_id(node_id id, const std::string& name, const char* op) const {
    if (id >= nodes_.size())
      fail(name, op, "input " + (id == no_node ? std::string("is missing") : std::to_string(id) + " is dangling"));
  }
  const rt::shape& typed(node_id id, dtype t, const std::string& name, const char* op, const char* role) const {
    check_id(id, name, op);
    if (nodes_[id].type != t)
      fail(name, op,
           std::string(role) + " '" + nodes_[id].name + "' is " + std::string(name_of(nodes_[id].type)) + ", needs " +
               std::string(name_of(t)));
    return nodes_[id].shape;
  }
  const rt::shape& f32(node_id id, const std::string& name, const char* op, const char* role) const {
    return typed(id, dtype::f32, name, op, role);
  }
  void check_bias(node_id id, std::int64_t c, const std::string& name, const char* op) const {
    if (id == no_node) return;
    const auto& s = f32(id, name, op, "per-channel parameter");
    if (s.rank() != 1 || s[0] != c)
      fail(name, op,
           "per-channel parameter '" + nodes_[id].name + "' is " + s.str() + ", needs [" + std::to_string(c) + "]");
  }

  std::vector<node> nodes_;
  std::vector<node_id> inputs_, outputs_;
};

inline const char* op_name(op_kind k) {
  switch (k) {
    case op_kind::input: return "input";
    case op_kind::constant: return "constant";
    case op_kind::conv2d: return "conv2d";
    case op_kind::conv3d: return "conv3d";
    case op_kind::conv_transpose3d: return "conv_transpose3d";
    case op_kind::linear: return "linear";
    case op_kind::layer_norm: return "layer_norm";
    case op_kind::group_norm: return "group_norm";
    case op_kind::unary: return "unary";
    case op_kind::binary: return "binary";
    case op_kind::softmax: return "softmax";
    case op_kind::max_pool2d: return "max_pool2d";
    case op_kind::avg_pool: return "avg_pool";
    case op_kind::upsample_nearest: return "upsample_nearest";
    case op_kind::concat: return "concat";
    case op_kind::reshape: return "reshape";
    case op_kind::permute: return "permute";
    case op_kind::gather_rows: return "gather_rows";
    case op_kind::scatter_rows: return "scatter_rows";
    case op_kind::custom: return "custom";
  }
  return "?";
}

// The op of a node as profiles and DOT show it: unary and binary ops by
// their function, custom ops by their kind.
inline std::string display_op(const node& n) {
  if (auto* u = std::get_if<kernels::unary_op>(&n.attrs)) return kernels::op_name(*u);
  if (auto* b = std::get_if<kernels::binary_op>(&n.attrs)) return kernels::op_name(*b);
  if (auto* c = std::get_if<custom_op>(&n.attrs)) return c->kind;
  return op_name(n.kind);
}

inline std::string graph::to_dot() const {
  std::string dot = "digraph sphereocc {\n  node [shape=box, fontname=monospace];\n";
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto& n = nodes_[i];
    std::string label = n.name + "\\n" + display_op(n) + " " + n.shape.str();
    for (auto& c : label)
      if (c == '"') c = '\'';
    dot += "  n" + std::to_string(i) + " [label=\"" + label + "\"" +
           (n.kind == op_kind::constant ? ", style=dashed" : "") + "];\n";
    for (auto in : n.inputs)
      if (in != no_node) dot += "  n" + std::to_string(in) + " -> n" + std::to_string(i) + ";\n";
  }
  return dot + "}\n";
}

}  // namespace sphereocc::rt
