// The runtime's ops, one struct each in rt::ops: everything the runtime knows
// about an op is in its struct, and a graph node (runtime/graph.hpp) holds
// one of them in the variant `any_op`.
//
// An op struct's data members are its attributes and what its shape
// inference keeps for the kernel (a convolution's problem, a linear's K and
// N); every member has a default initialiser. Its member functions:
//   name()                 the op as errors, profiles and DOT name it;
//   infer(const op_check&) checks the inputs' dtypes and shapes (throwing
//                          graph_error through op_check::fail), keeps what
//                          run() needs, returns the output's dtype and shape;
//   run(const run_args&)   computes the output (ops that compute nothing,
//                          inputs, constants and reshape views, have none);
// and, where the default does not fit:
//   flops(out)             the work profiles report; default out.numel(),
//                          a multiply-add counts two;
//   packed_layout(pr)      the layout input 1 (the weight) is packed into for
//                          the microkernel, asked for precision pr (float or
//                          bf16; an op without a bf16 kernel answers float);
//                          default none (blocks == 0);
//   pack(w, l, dst)        packs the weight into layout l at dst;
//   in_place(first, out)   whether the planner may write the output over
//                          input 0's buffer; default false;
//   scratch_floats()       per-thread scratch the planner reserves; default 0.
// The op_* functions at the end read any op through the variant (std::visit:
// a jump table, no virtual call) and hold those defaults.
//
// Adding an op: its struct here, its type in `any_op`, and a builder call in
// graph.hpp that names its inputs (docs/runtime.md, "Adding an op").
//
// Layouts are the runtime's (runtime/tensor.hpp): channels-last features;
// conv weights tap-major [K..][C_in/g][C_out]; linear weights [K][N].
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/runtime/kernels/conv.hpp"
#include "sphereocc/runtime/kernels/elementwise.hpp"
#include "sphereocc/runtime/kernels/layout.hpp"
#include "sphereocc/runtime/kernels/norm.hpp"
#include "sphereocc/runtime/kernels/pool.hpp"
#include "sphereocc/runtime/kernels/winograd.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt {

class graph_error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

using node_id = std::uint32_t;
inline constexpr node_id no_node = std::numeric_limits<node_id>::max();

// Throws graph_error naming the node and its op.
[[noreturn]] inline void fail_node(std::string_view node, std::string_view op, const std::string& what) {
  throw graph_error("graph: node '" + std::string(node) + "' (" + std::string(op) + "): " + what);
}

// The attributes the builders take (graph.hpp).
struct conv_attrs {
  std::vector<std::int64_t> stride, padding, dilation;  // one per spatial axis
  std::int64_t groups = 1;
  bool relu = false;  // ReLU in the write-back (after the residual, when there is one)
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

// A user-defined op: the runtime calls run(inputs, output, pool) with the
// node's input tensors and its planned output; flops and scratch are what the
// profiler reports and the planner reserves.
struct custom_op {
  std::string kind;  // shown in profiles and DOT
  std::function<void(std::span<const tensor* const>, tensor&, thread_pool&, std::span<float> scratch)> run;
  std::int64_t flops = 0;
  std::int64_t scratch_floats_per_thread = 0;
};

// The dtype and shape of a value (what infer() returns).
struct typed_shape {
  dtype type = dtype::f32;
  rt::shape shape;
};

// An input of a node being built, as its shape inference sees it; an absent
// optional input (a bias given as no_node) is not present.
struct operand {
  bool present = false;
  std::string_view name;
  typed_shape value;
};

// What an op's infer() reads: the node's inputs, and how to fail naming the
// node and its op.
class op_check {
 public:
  op_check(std::string_view node, std::string_view op, std::span<const operand> inputs)
      : node_(node), op_(op), inputs_(inputs) {}

  [[noreturn]] void fail(const std::string& what) const { fail_node(node_, op_, what); }

  std::string_view node() const { return node_; }
  std::size_t size() const { return inputs_.size(); }
  // Returns: whether the node has an input k that is present.
  bool present(std::size_t k) const { return k < inputs_.size() && inputs_[k].present; }

  // Returns: input k, which must be present.
  const operand& at(std::size_t k) const {
    if (!inputs_[k].present) fail("input is missing");
    return inputs_[k];
  }
  // Returns: the shape of input k, which must be present and of dtype t;
  // `role` names it in the message.
  const rt::shape& typed(std::size_t k, dtype t, const char* role) const {
    const auto& in = at(k);
    if (in.value.type != t)
      fail(std::string(role) + " '" + std::string(in.name) + "' is " + std::string(name_of(in.value.type)) +
           ", needs " + std::string(name_of(t)));
    return in.value.shape;
  }
  const rt::shape& f32(std::size_t k, const char* role) const { return typed(k, dtype::f32, role); }
  // Input k, when present, is an f32 [c] (a bias, a norm's gamma or beta).
  void per_channel(std::size_t k, std::int64_t c) const {
    if (!inputs_[k].present) return;
    const auto& s = f32(k, "per-channel parameter");
    if (s.rank() != 1 || s[0] != c)
      fail("per-channel parameter '" + std::string(inputs_[k].name) + "' is " + s.str() + ", needs [" +
           std::to_string(c) + "]");
  }

 private:
  std::string_view node_, op_;
  std::span<const operand> inputs_;
};

// What an op's run() reads and writes: every node's value by id, the node's
// input ids, its output, its packed weight, the pool and the scratch.
struct run_args {
  std::span<const tensor> values;
  std::span<const node_id> inputs;
  tensor& out;
  const kernels::packed_weights& packed;
  thread_pool& pool;
  std::span<float> scratch;

  const tensor& in(std::size_t k) const { return values[inputs[k]]; }
  // Returns: the data of input k, or nullptr when it is absent (no bias).
  const float* optional(std::size_t k) const {
    return inputs[k] == no_node ? nullptr : values[inputs[k]].data<float>();
  }
};

namespace ops {

// The extents v[first], ..., v[first + R − 1].
template <std::size_t R>
std::array<std::int64_t, R> axes(std::span<const std::int64_t> v, std::size_t first = 0) {
  std::array<std::int64_t, R> a{};
  for (std::size_t d = 0; d < R; ++d) a[d] = v[first + d];
  return a;
}

// Calls f.template operator()<R>() with R = r, for r = 1, 2 or 3.
template <class F>
void with_spatial_rank(std::size_t r, F&& f) {
  if (r == 1) f.template operator()<1>();
  else if (r == 2) f.template operator()<2>();
  else f.template operator()<3>();
}

// A tensor supplied at run time, by name.
struct input {
  std::string_view name() const { return "input"; }
};

// A tensor known at build time (a weight, a table); the node keeps it alive.
struct constant {
  tensor value{};
  std::string_view name() const { return "constant"; }
};

// Convolution over R = 2 or 3 spatial axes: x [N][S..][C_in],
// w [K..][C_in/g][C_out], bias [C_out] (optional), residual (optional, the
// output's shape) → relu?(conv + bias + residual) [N][S_o..][C_out], the
// residual and the ReLU applied in the write-back (kernels::epilogue; after
// the depthwise kernel, in a pass of its own).
// A depthwise 2-D convolution (groups = C_in = C_out) reads its weight
// unpacked; a 3×3(×3) stride-1 one of enough channels runs as Winograd
// F(4×4, 3×3) on its transformed weight (kernels/winograd.hpp); every other
// one runs direct on the packed weight, in bf16 where asked. Winograd stays
// float: its transformed weights and tiles span a wider range of magnitudes
// than bf16's 8 bits resolve (docs/runtime.md).
template <std::size_t R>
struct conv {
  conv_attrs attrs{};
  kernels::conv_problem<R> problem{};

  std::string_view name() const { return R == 2 ? "conv2d" : "conv3d"; }

  typed_shape infer(const op_check& c) {
    const auto& sx = c.f32(0, "input");
    const auto& sw = c.f32(1, "weight");
    if (sx.rank() != R + 2 || sw.rank() != R + 2)
      c.fail("needs a [N][S..][C] input of 2 or 3 spatial axes and a weight of rank " + std::to_string(sx.rank()) +
             ", got " + sx.str() + " and " + sw.str());
    for (auto* v : {&attrs.stride, &attrs.padding, &attrs.dilation})
      if (v->empty()) v->assign(R, v == &attrs.padding ? 0 : 1);
    if (attrs.stride.size() != R || attrs.padding.size() != R || attrs.dilation.size() != R)
      c.fail("stride, padding and dilation need one value per spatial axis");
    if (attrs.groups < 1 || sx.back() % attrs.groups || sw.back() % attrs.groups ||
        sw.back(1) * attrs.groups != sx.back())
      c.fail("input channels " + std::to_string(sx.back()) + " do not match weight " + sw.str() + " with groups " +
             std::to_string(attrs.groups));
    std::vector<std::int64_t> out{sx[0]};
    for (std::size_t d = 0; d < R; ++d) {
      if (attrs.stride[d] < 1 || attrs.dilation[d] < 1 || attrs.padding[d] < 0)
        c.fail("stride and dilation must be >= 1 and padding >= 0");
      const std::int64_t o =
          (sx[1 + d] + 2 * attrs.padding[d] - attrs.dilation[d] * (sw[d] - 1) - 1) / attrs.stride[d] + 1;
      if (o < 1) c.fail("input " + sx.str() + " is too small for kernel " + sw.str());
      out.push_back(o);
    }
    out.push_back(sw.back());
    c.per_channel(2, sw.back());
    if (c.present(3) && !(c.f32(3, "residual") == rt::shape(out)))
      c.fail("residual " + c.f32(3, "residual").str() + " is not the output's shape " + rt::shape(out).str());
    problem.batch = sx[0];
    problem.in = axes<R>(sx.dims(), 1);
    problem.kernel = axes<R>(sw.dims());
    problem.stride = axes<R>(attrs.stride);
    problem.padding = axes<R>(attrs.padding);
    problem.dilation = axes<R>(attrs.dilation);
    problem.c_in = sx.back();
    problem.c_out = sw.back();
    problem.groups = attrs.groups;
    return {dtype::f32, rt::shape(out)};
  }

  bool depthwise() const {
    if constexpr (R == 2) return kernels::is_depthwise(problem);
    else return false;
  }
  bool winograd() const { return kernels::winograd_eligible(problem); }

  kernels::epilogue epilogue(const run_args& r) const {
    return {r.inputs.size() > 3 ? r.optional(3) : nullptr, attrs.relu};
  }

  void run(const run_args& r) const {
    if constexpr (R == 2)
      if (depthwise()) {
        kernels::depthwise_conv2d(problem, r.in(0).data<float>(), r.in(1).data<float>(), r.optional(2),
                                  r.out.data<float>(), r.pool);
        const auto ep = epilogue(r);
        if (ep.active()) ep.apply(r.out.data<float>(), r.out.numel(), r.out.data<float>());
        return;
      }
    if (winograd()) {
      kernels::winograd_conv(problem, r.in(0).data<float>(), r.packed, r.optional(2), r.out.data<float>(), r.scratch,
                             r.pool, epilogue(r));
      return;
    }
    kernels::conv<R>(problem, r.in(0).data<float>(), r.packed, r.optional(2), r.out.data<float>(), r.pool, epilogue(r));
  }

  // Per output pixel, one product with the whole weight.
  std::int64_t flops(const rt::shape& out) const {
    return 2 * (out.numel() / out.back()) * problem.taps() * (problem.c_in / problem.groups) * problem.c_out;
  }
  kernels::packed_weights packed_layout(kernels::precision pr) const {
    if (winograd()) return kernels::winograd_weight_layout(problem);
    return depthwise() ? kernels::packed_weights{} : kernels::conv_weight_layout(problem, pr);
  }
  kernels::packed_weights pack(const float* w, const kernels::packed_weights& l, float* dst) const {
    if (winograd()) return kernels::pack_winograd_weights(problem, w, dst);
    return kernels::pack_weights(w, l.cols, problem.c_out, l, dst);
  }
  std::int64_t scratch_floats() const { return winograd() ? kernels::winograd_scratch_floats(problem) : 0; }
};

// ConvTranspose3d kernel 2 stride 2: x [N][D0][D1][D2][C_in],
// w [C_in][2][2][2][C_out], bias [C_out] (optional) → [N][2D0][2D1][2D2][C_out].
struct conv_transpose3d {
  std::int64_t c_in = 0, c_out = 0;

  std::string_view name() const { return "conv_transpose3d"; }

  typed_shape infer(const op_check& c) {
    const auto& sx = c.f32(0, "input");
    const auto& sw = c.f32(1, "weight");
    if (sx.rank() != 5 || sw.rank() != 5 || sw[0] != sx.back() || sw[1] != 2 || sw[2] != 2 || sw[3] != 2)
      c.fail("needs x [N][D0][D1][D2][C] and w [C][2][2][2][C_out], got " + sx.str() + " and " + sw.str());
    c.per_channel(2, sw.back());
    c_in = sw[0];
    c_out = sw.back();
    return {dtype::f32, rt::shape{sx[0], 2 * sx[1], 2 * sx[2], 2 * sx[3], sw.back()}};
  }

  void run(const run_args& r) const {
    const auto& s = r.in(0).shape();
    kernels::conv_transpose3d_k2s2(s[0], {s[1], s[2], s[3]}, s[4], c_out, r.in(0).data<float>(), r.packed,
                                   r.optional(2), r.out.data<float>(), r.pool);
  }

  // Each output voxel is one input voxel times one of the 8 C_in × C_out taps.
  std::int64_t flops(const rt::shape& out) const { return 2 * (out.numel() / out.back()) * c_in * c_out; }
  kernels::packed_weights packed_layout(kernels::precision pr) const {
    return kernels::conv_transpose_weight_layout(c_in, c_out, pr);
  }
  kernels::packed_weights pack(const float* w, const kernels::packed_weights& l, float* dst) const {
    return kernels::pack_weights(w, c_out, 8 * c_out, l, dst);
  }
};

// x [.., K], w [K][N], bias [N] (optional) → [.., N].
struct linear {
  std::int64_t k = 0, n = 0;

  std::string_view name() const { return "linear"; }

  typed_shape infer(const op_check& c) {
    const auto& sx = c.f32(0, "input");
    const auto& sw = c.f32(1, "weight");
    if (sx.rank() < 1 || sw.rank() != 2 || sw[0] != sx.back())
      c.fail("input " + sx.str() + " does not match weight " + sw.str() + " ([K][N])");
    c.per_channel(2, sw[1]);
    k = sw[0];
    n = sw[1];
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    out.back() = n;
    return {dtype::f32, rt::shape(out)};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    kernels::linear(x.numel() / k, k, n, x.data<float>(), r.packed, r.optional(2), r.out.data<float>(), r.pool);
  }

  std::int64_t flops(const rt::shape& out) const { return 2 * (out.numel() / out.back()) * k * n; }
  kernels::packed_weights packed_layout(kernels::precision pr) const { return kernels::weight_layout(1, k, n, k, pr); }
  kernels::packed_weights pack(const float* w, const kernels::packed_weights& l, float* dst) const {
    return kernels::pack_weights(w, 0, n, l, dst);
  }
};

// LayerNorm over the last axis; gamma, beta [C] (either may be absent).
struct layer_norm {
  float eps = 1e-5f;

  std::string_view name() const { return "layer_norm"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    c.per_channel(1, sx.back());
    c.per_channel(2, sx.back());
    return {dtype::f32, sx};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    const auto c = x.shape().back();
    kernels::layer_norm(x.numel() / c, c, x.data<float>(), r.optional(1), r.optional(2), eps, r.out.data<float>(),
                        r.pool);
  }

  bool in_place(const rt::shape&, const rt::shape&) const { return true; }
};

// GroupNorm over x [N][S..][C]; gamma, beta [C] (either may be absent).
struct group_norm {
  std::int64_t groups = 1;
  float eps = 1e-5f;

  std::string_view name() const { return "group_norm"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    if (sx.rank() < 2 || groups < 1 || sx.back() % groups)
      c.fail(std::to_string(groups) + " groups do not divide the channels of " + sx.str());
    c.per_channel(1, sx.back());
    c.per_channel(2, sx.back());
    return {dtype::f32, sx};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    const auto& s = x.shape();
    kernels::group_norm(s[0], x.numel() / (s[0] * s.back()), s.back(), groups, x.data<float>(), r.optional(1),
                        r.optional(2), eps, r.out.data<float>(), r.pool);
  }

  bool in_place(const rt::shape&, const rt::shape&) const { return true; }
};

// An activation, elementwise.
struct unary {
  kernels::unary_op fn = kernels::unary_op::relu;

  std::string_view name() const { return kernels::op_name(fn); }

  typed_shape infer(const op_check& c) const { return {dtype::f32, c.f32(0, "input")}; }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    kernels::unary(fn, x.numel(), x.data<float>(), r.out.data<float>(), r.pool);
  }

  bool in_place(const rt::shape&, const rt::shape&) const { return true; }
};

// a fn b with numpy broadcasting.
struct binary {
  kernels::binary_op fn = kernels::binary_op::add;

  std::string_view name() const { return kernels::op_name(fn); }

  typed_shape infer(const op_check& c) const {
    const auto& sa = c.f32(0, "left input");
    const auto& sb = c.f32(1, "right input");
    try {
      return {dtype::f32, kernels::broadcast_shape(sa, sb, std::string(c.node()))};
    } catch (const std::invalid_argument& e) {
      c.fail(e.what());
    }
  }

  void run(const run_args& r) const {
    const auto &a = r.in(0), &b = r.in(1);
    kernels::binary(fn, a.shape(), a.data<float>(), b.shape(), b.data<float>(), r.out.data<float>(), r.pool);
  }

  // In place only when the output is the left input's shape (no broadcast of a).
  bool in_place(const rt::shape& first, const rt::shape& out) const { return first == out; }
};

// Softmax over the last axis.
struct softmax {
  std::string_view name() const { return "softmax"; }

  typed_shape infer(const op_check& c) const { return {dtype::f32, c.f32(0, "input")}; }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    const auto c = x.shape().back();
    kernels::softmax(x.numel() / c, c, x.data<float>(), r.out.data<float>(), r.pool);
  }

  bool in_place(const rt::shape&, const rt::shape&) const { return true; }
};

// 2-D max pooling of x [N][H][W][C].
struct max_pool2d {
  pool_attrs attrs{};

  std::string_view name() const { return "max_pool2d"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    const auto& a = attrs;
    if (sx.rank() != 4 || a.kernel < 1 || a.stride < 1 || a.padding < 0 || 2 * a.padding > a.kernel)
      c.fail("needs [N][H][W][C] and 0 <= 2*padding <= kernel, got " + sx.str());
    const std::int64_t ho = (sx[1] + 2 * a.padding - a.kernel) / a.stride + 1;
    const std::int64_t wo = (sx[2] + 2 * a.padding - a.kernel) / a.stride + 1;
    if (ho < 1 || wo < 1) c.fail("input " + sx.str() + " smaller than the kernel");
    return {dtype::f32, rt::shape{sx[0], ho, wo, sx[3]}};
  }

  void run(const run_args& r) const {
    const auto& s = r.in(0).shape();
    kernels::max_pool2d(s[0], s[1], s[2], s[3], attrs.kernel, attrs.stride, attrs.padding, r.in(0).data<float>(),
                        r.out.data<float>(), r.pool);
  }
};

// Average pooling of x [N][S..][C] (1 to 3 spatial axes), no padding; an
// empty stride means stride = kernel (non-overlapping windows).
struct avg_pool {
  avg_pool_attrs attrs{};

  std::string_view name() const { return "avg_pool"; }

  typed_shape infer(const op_check& c) {
    const auto& sx = c.f32(0, "input");
    auto& a = attrs;
    if (sx.rank() < 3 || sx.rank() > 5 || a.kernel.size() != sx.rank() - 2)
      c.fail("needs one kernel extent per spatial axis of " + sx.str());
    if (a.stride.empty()) a.stride = a.kernel;
    if (a.stride.size() != a.kernel.size()) c.fail("needs one stride per spatial axis");
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    for (std::size_t d = 0; d < a.kernel.size(); ++d) {
      if (a.kernel[d] < 1 || a.stride[d] < 1 || a.kernel[d] > sx[1 + d])
        c.fail("kernel and stride must be >= 1 and the kernel fit " + sx.str());
      out[1 + d] = (sx[1 + d] - a.kernel[d]) / a.stride[d] + 1;
    }
    return {dtype::f32, rt::shape(out)};
  }

  void run(const run_args& r) const {
    const auto& s = r.in(0).shape();
    with_spatial_rank(attrs.kernel.size(), [&]<std::size_t R>() {
      kernels::avg_pool<R>(s[0], axes<R>(s.dims(), 1), axes<R>(attrs.kernel), axes<R>(attrs.stride), s.back(),
                           r.in(0).data<float>(), r.out.data<float>(), r.pool);
    });
  }
};

// Nearest upsampling of x [N][S..][C] by an integer factor per spatial axis.
struct upsample_nearest {
  resample_attrs attrs{};

  std::string_view name() const { return "upsample_nearest"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    const auto& f = attrs.factor;
    if (sx.rank() < 3 || sx.rank() > 5 || f.size() != sx.rank() - 2)
      c.fail("needs one factor per spatial axis of " + sx.str());
    std::vector<std::int64_t> out(sx.dims().begin(), sx.dims().end());
    for (std::size_t d = 0; d < f.size(); ++d) {
      if (f[d] < 1) c.fail("factors must be >= 1");
      out[1 + d] *= f[d];
    }
    return {dtype::f32, rt::shape(out)};
  }

  void run(const run_args& r) const {
    const auto& s = r.in(0).shape();
    with_spatial_rank(attrs.factor.size(), [&]<std::size_t R>() {
      kernels::upsample_nearest<R>(s[0], axes<R>(s.dims(), 1), axes<R>(attrs.factor), s.back(), r.in(0).data<float>(),
                                   r.out.data<float>(), r.pool);
    });
  }
};

// Concatenation over the last axis; all other extents equal.
struct concat {
  std::string_view name() const { return "concat"; }

  typed_shape infer(const op_check& c) const {
    const auto& sa = c.f32(0, "left input");
    const auto& sb = c.f32(1, "right input");
    bool ok = sa.rank() == sb.rank() && sa.rank() >= 1;
    for (std::size_t d = 0; ok && d + 1 < sa.rank(); ++d) ok = sa[d] == sb[d];
    if (!ok) c.fail("shapes " + sa.str() + " and " + sb.str() + " differ before the last axis");
    std::vector<std::int64_t> out(sa.dims().begin(), sa.dims().end());
    out.back() += sb.back();
    return {dtype::f32, rt::shape(out)};
  }

  void run(const run_args& r) const {
    const auto &a = r.in(0), &b = r.in(1);
    const auto ca = a.shape().back(), cb = b.shape().back();
    kernels::concat_last(a.numel() / ca, ca, a.data<float>(), cb, b.data<float>(), r.out.data<float>(), r.pool);
  }
};

// The same elements under another shape of equal size: a view of its input's
// buffer (the planner gives it none of its own), so nothing runs.
struct reshape {
  rt::shape to{};

  std::string_view name() const { return "reshape"; }

  typed_shape infer(const op_check& c) const {
    const auto& x = c.at(0).value;
    if (x.shape.numel() != to.numel()) c.fail("cannot reshape " + x.shape.str() + " to " + to.str());
    return {x.type, to};
  }
};

// Output axis i is input axis perm[i]; any dtype.
struct permute {
  std::vector<std::size_t> perm{};

  std::string_view name() const { return "permute"; }

  typed_shape infer(const op_check& c) const {
    const auto& x = c.at(0).value;
    std::vector<bool> seen(x.shape.rank());
    std::vector<std::int64_t> out;
    for (auto p : perm) {
      if (p >= x.shape.rank() || seen[p]) c.fail("not a permutation of the axes of " + x.shape.str());
      seen[p] = true;
      out.push_back(x.shape[p]);
    }
    if (perm.size() != x.shape.rank()) c.fail("not a permutation of the axes of " + x.shape.str());
    return {x.type, rt::shape(out)};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    kernels::permute(x.shape(), perm, dtype_size(x.type()), x.raw(), r.out.raw(), r.pool);
  }
};

// Rows of x [R][C] picked by index [M] (i64) → [M][C].
struct gather_rows {
  std::string_view name() const { return "gather_rows"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    const auto& si = c.typed(1, dtype::i64, "index");
    if (sx.rank() != 2 || si.rank() != 1) c.fail("needs x [R][C] and index [M]");
    return {dtype::f32, rt::shape{si[0], sx[1]}};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    kernels::gather_rows(x.shape()[0], x.shape()[1], x.data<float>(), r.in(1).values<std::int64_t>(),
                         r.out.data<float>(), r.pool);
  }
};

// zeros [rows][C] with row index[i] = x[i]: the inverse of gather_rows.
struct scatter_rows {
  std::int64_t rows = 0;

  std::string_view name() const { return "scatter_rows"; }

  typed_shape infer(const op_check& c) const {
    const auto& sx = c.f32(0, "input");
    const auto& si = c.typed(1, dtype::i64, "index");
    if (sx.rank() != 2 || si.rank() != 1 || si[0] != sx[0] || rows < sx[0])
      c.fail("needs x [M][C], index [M] and rows >= M");
    return {dtype::f32, rt::shape{rows, sx[1]}};
  }

  void run(const run_args& r) const {
    const auto& x = r.in(0);
    kernels::scatter_rows(r.out.shape()[0], x.shape()[1], x.data<float>(), r.in(1).values<std::int64_t>(),
                          r.out.data<float>(), r.pool);
  }
};

// A user-defined f32 op (custom_op) with the output shape its builder gives.
struct custom {
  custom_op op{};
  rt::shape out{};

  std::string_view name() const { return op.kind; }

  typed_shape infer(const op_check& c) const {
    for (std::size_t k = 0; k < c.size(); ++k) c.at(k);  // every input present
    return {dtype::f32, out};
  }

  void run(const run_args& r) const {
    std::vector<const tensor*> ins;
    for (auto i : r.inputs) ins.push_back(&r.values[i]);
    op.run(ins, r.out, r.pool, r.scratch);
  }

  std::int64_t flops(const rt::shape&) const { return op.flops; }
  std::int64_t scratch_floats() const { return op.scratch_floats_per_thread; }
};

}  // namespace ops

using any_op = std::variant<ops::input, ops::constant, ops::conv<2>, ops::conv<3>, ops::conv_transpose3d, ops::linear,
                            ops::layer_norm, ops::group_norm, ops::unary, ops::binary, ops::softmax, ops::max_pool2d,
                            ops::avg_pool, ops::upsample_nearest, ops::concat, ops::reshape, ops::permute,
                            ops::gather_rows, ops::scatter_rows, ops::custom>;

// The op as errors, profiles and DOT name it: unary and binary ops by their
// function, custom ops by their kind.
inline std::string_view op_name(const any_op& op) {
  return std::visit([](const auto& o) { return o.name(); }, op);
}

// Whether the op computes anything (inputs, constants and reshape views do not).
inline bool op_computes(const any_op& op) {
  return std::visit([](const auto& o) { return requires(const run_args& r) { o.run(r); }; }, op);
}

// Runs the op (nothing for an op that computes nothing).
inline void op_run(const any_op& op, const run_args& args) {
  std::visit(
      [&](const auto& o) {
        if constexpr (requires { o.run(args); }) o.run(args);
      },
      op);
}

// The op's work for an output of shape `out`: default one per element.
inline std::int64_t op_flops(const any_op& op, const rt::shape& out) {
  return std::visit(
      [&](const auto& o) -> std::int64_t {
        if constexpr (requires { o.flops(out); }) return o.flops(out);
        else return out.numel();
      },
      op);
}

// The layout input 1 is packed into, asked for precision pr; blocks == 0
// (the default) when the op reads no packed weight.
inline kernels::packed_weights op_packed_layout(const any_op& op, kernels::precision pr = kernels::precision::f32) {
  return std::visit(
      [&](const auto& o) -> kernels::packed_weights {
        if constexpr (requires { o.packed_layout(pr); }) return o.packed_layout(pr);
        else return {};
      },
      op);
}

// Packs the weight w into layout l (from op_packed_layout) at dst.
// Precondition: l.blocks > 0.
inline kernels::packed_weights op_pack(const any_op& op, const float* w, const kernels::packed_weights& l, float* dst) {
  return std::visit(
      [&](const auto& o) -> kernels::packed_weights {
        if constexpr (requires { o.pack(w, l, dst); }) return o.pack(w, l, dst);
        else return {};
      },
      op);
}

// Whether the output may overwrite input 0 (of shape `first`) when that input
// dies at this node; default false.
inline bool op_in_place(const any_op& op, const rt::shape& first, const rt::shape& out) {
  return std::visit(
      [&](const auto& o) {
        if constexpr (requires { o.in_place(first, out); }) return o.in_place(first, out);
        else return false;
      },
      op);
}

// Floats of per-thread scratch the op needs while it runs; default 0 (the
// direct convolution kernels read their input in place and need none;
// Winograd's transforms need some).
inline std::int64_t op_scratch_floats(const any_op& op) {
  return std::visit(
      [](const auto& o) -> std::int64_t {
        if constexpr (requires { o.scratch_floats(); }) return o.scratch_floats();
        else return 0;
      },
      op);
}

}  // namespace sphereocc::rt
