// A tensor graph: building records nodes and infers their shapes; nothing is
// computed until an executor (runtime/executor.hpp) runs a plan of it.
//
// Nodes are appended in order and may only consume earlier nodes, so every
// graph is acyclic and in topological order by construction; an input id that
// does not name an earlier node is rejected as dangling. Every builder call
// checks dtypes and shapes and throws graph_error naming the node, its op and
// the mismatch. The ops themselves, their shape inference included, are the
// structs of runtime/ops.hpp; a builder call names an op's inputs and
// attributes.
//
// Layouts are the runtime's (runtime/tensor.hpp): channels-last features;
// conv weights tap-major [K..][C_in/g][C_out]; linear weights [K][N] (PyTorch's
// [N][K] transposed at load).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "sphereocc/runtime/kernels/elementwise.hpp"
#include "sphereocc/runtime/ops.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt {

struct node {
  std::string name;
  std::vector<node_id> inputs;  // no_node for an absent optional input (a bias)
  dtype type;
  rt::shape shape;
  any_op op;

  template <class Op>
  bool is() const {
    return std::holds_alternative<Op>(op);
  }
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
    inputs_.push_back(append({std::move(name), {}, type, s, ops::input{}}));
    return inputs_.back();
  }

  // A tensor known at build time (a weight, a table); the graph keeps it alive.
  node_id constant(tensor t) {
    std::string name = t.name();
    const dtype type = t.type();
    const rt::shape s = t.shape();
    return append({std::move(name), {}, type, s, ops::constant{std::move(t)}});
  }

  // Drops constant `id`'s data (its value becomes an empty view); the node,
  // its name and shape stay. For a weight
  // an executor holds packed that no node reads otherwise (executor's
  // release_packed constructor); an executor built on the graph afterwards
  // refuses the constant (std::logic_error).
  // Throws graph_error when id is not a constant.
  void release_constant(node_id id) {
    check_id(id, "release_constant", "constant");
    if (!nodes_[id].is<ops::constant>()) throw graph_error("graph: '" + nodes_[id].name + "' is not a constant");
    tensor& value = std::get<ops::constant>(nodes_[id].op).value;
    value = tensor::view(value.type(), rt::shape{0}, nullptr, value.name());
  }

  // Marks a node as a graph output; its buffer is never reused.
  void output(node_id id, std::string name) {
    check_id(id, name, "output");
    nodes_[id].name = std::move(name);
    outputs_.push_back(id);
  }

  // Appends a node running `op` on `inputs` (no_node for an absent optional
  // input), its dtype and shape from op.infer: every builder below is one
  // call of this.
  // Throws graph_error naming the node for a dangling input or what infer rejects.
  template <class Op>
  node_id add_node(Op op, std::vector<node_id> inputs, std::string name) {
    std::vector<operand> in;
    for (auto id : inputs) {
      if (id == no_node) {
        in.push_back({});
        continue;
      }
      check_id(id, name, op.name());
      in.push_back({true, nodes_[id].name, {nodes_[id].type, nodes_[id].shape}});
    }
    const typed_shape out = op.infer(op_check(name, op.name(), in));
    return append({std::move(name), std::move(inputs), out.type, out.shape, std::move(op)});
  }

  // x [N][S..][C_in] (R spatial axes, R = 2 or 3), w [K..][C_in/g][C_out], bias [C_out],
  // residual (optional) of the output's shape, added before a.relu.
  // A 5-D x makes a conv3d node, any other a conv2d one (which rejects a rank other than 4).
  node_id conv(node_id x, node_id w, node_id bias, conv_attrs a, std::string name, node_id residual = no_node) {
    check_id(x, name, "conv");
    if (nodes_[x].shape.rank() == 5)
      return add_node(ops::conv<3>{.attrs = std::move(a)}, {x, w, bias, residual}, std::move(name));
    return add_node(ops::conv<2>{.attrs = std::move(a)}, {x, w, bias, residual}, std::move(name));
  }

  // ConvTranspose3d kernel 2 stride 2: x [N][D0][D1][D2][C_in], w [C_in][2][2][2][C_out].
  node_id conv_transpose3d(node_id x, node_id w, node_id bias, std::string name) {
    return add_node(ops::conv_transpose3d{}, {x, w, bias}, std::move(name));
  }

  // x [.., K], w [K][N], bias [N] → [.., N].
  node_id linear(node_id x, node_id w, node_id bias, std::string name) {
    return add_node(ops::linear{}, {x, w, bias}, std::move(name));
  }

  // Normalises over the last axis; gamma, beta [C] (either may be no_node).
  node_id layer_norm(node_id x, node_id gamma, node_id beta, float eps, std::string name) {
    return add_node(ops::layer_norm{.eps = eps}, {x, gamma, beta}, std::move(name));
  }

  // GroupNorm over x [N][S..][C]; gamma, beta [C].
  node_id group_norm(node_id x, node_id gamma, node_id beta, std::int64_t groups, float eps, std::string name) {
    return add_node(ops::group_norm{.groups = groups, .eps = eps}, {x, gamma, beta}, std::move(name));
  }

  node_id unary(kernels::unary_op op, node_id x, std::string name) {
    return add_node(ops::unary{.fn = op}, {x}, std::move(name));
  }
  node_id relu(node_id x, std::string name) { return unary(kernels::unary_op::relu, x, std::move(name)); }
  node_id silu(node_id x, std::string name) { return unary(kernels::unary_op::silu, x, std::move(name)); }
  node_id sigmoid(node_id x, std::string name) { return unary(kernels::unary_op::sigmoid, x, std::move(name)); }
  node_id gelu(node_id x, std::string name) { return unary(kernels::unary_op::gelu, x, std::move(name)); }

  // a op b with numpy broadcasting.
  node_id binary(kernels::binary_op op, node_id a, node_id b, std::string name) {
    return add_node(ops::binary{.fn = op}, {a, b}, std::move(name));
  }
  node_id add(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::add, a, b, std::move(name)); }
  node_id sub(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::sub, a, b, std::move(name)); }
  node_id mul(node_id a, node_id b, std::string name) { return binary(kernels::binary_op::mul, a, b, std::move(name)); }

  // Softmax over the last axis.
  node_id softmax(node_id x, std::string name) { return add_node(ops::softmax{}, {x}, std::move(name)); }

  // 2D max pooling of x [N][H][W][C].
  node_id max_pool2d(node_id x, pool_attrs a, std::string name) {
    return add_node(ops::max_pool2d{.attrs = a}, {x}, std::move(name));
  }

  // Average pooling of x [N][S..][C] (1 to 3 spatial axes), no padding; an
  // empty stride means stride = kernel (non-overlapping windows).
  node_id avg_pool(node_id x, avg_pool_attrs a, std::string name) {
    return add_node(ops::avg_pool{.attrs = std::move(a)}, {x}, std::move(name));
  }

  // Nearest upsampling of x [N][S..][C] by an integer factor per spatial axis.
  node_id upsample_nearest(node_id x, resample_attrs a, std::string name) {
    return add_node(ops::upsample_nearest{.attrs = std::move(a)}, {x}, std::move(name));
  }

  // Concatenation over the last axis; all other extents equal.
  node_id concat(node_id a, node_id b, std::string name) { return add_node(ops::concat{}, {a, b}, std::move(name)); }

  // The same elements under another shape of equal size (a view, no copy).
  node_id reshape(node_id x, const rt::shape& s, std::string name) {
    return add_node(ops::reshape{.to = s}, {x}, std::move(name));
  }

  // Output axis i is input axis perm[i].
  node_id permute(node_id x, std::vector<std::size_t> perm, std::string name) {
    return add_node(ops::permute{.perm = std::move(perm)}, {x}, std::move(name));
  }

  // Rows of x [R][C] picked by index [M] (i64) → [M][C].
  node_id gather_rows(node_id x, node_id index, std::string name) {
    return add_node(ops::gather_rows{}, {x, index}, std::move(name));
  }

  // zeros [rows][C] with row index[i] = x[i]: the inverse of gather_rows.
  node_id scatter_rows(node_id x, node_id index, std::int64_t rows, std::string name) {
    return add_node(ops::scatter_rows{.rows = rows}, {x, index}, std::move(name));
  }

  // A user-defined f32 op with a given output shape.
  node_id custom(custom_op op, std::vector<node_id> inputs, const rt::shape& out, std::string name) {
    return add_node(ops::custom{.op = std::move(op), .out = out}, std::move(inputs), std::move(name));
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
  void check_id(node_id id, const std::string& name, std::string_view op) const {
    if (id >= nodes_.size())
      fail_node(name, op, "input " + (id == no_node ? std::string("is missing") : std::to_string(id) + " is dangling"));
  }

  std::vector<node> nodes_;
  std::vector<node_id> inputs_, outputs_;
};

inline std::string graph::to_dot() const {
  std::string dot = "digraph sphereocc {\n  node [shape=box, fontname=monospace];\n";
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const auto& n = nodes_[i];
    std::string label = n.name + "\\n" + std::string(op_name(n.op)) + " " + n.shape.str();
    for (auto& c : label)
      if (c == '"') c = '\'';
    dot += "  n" + std::to_string(i) + " [label=\"" + label + "\"" + (n.is<ops::constant>() ? ", style=dashed" : "") +
           "];\n";
    for (auto in : n.inputs)
      if (in != no_node) dot += "  n" + std::to_string(in) + " -> n" + std::to_string(i) + ";\n";
  }
  return dot + "}\n";
}

}  // namespace sphereocc::rt
