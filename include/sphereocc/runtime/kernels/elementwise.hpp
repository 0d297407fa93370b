// Elementwise kernels: unary activations and binary operations with numpy
// broadcasting (shapes aligned at the last axis; an extent of 1 stretches).
// Non-finite values follow PyTorch's CPU kernels: relu(NaN) = NaN,
// sigmoid(±Inf) = 1 / 0, silu(x) = x / (1 + exp(−x)) so silu(+Inf) = +Inf and
// silu(−Inf) = NaN, gelu (the exact erf form, torch.nn.GELU's default)
// x · 0.5 · (1 + erf(x / √2)) so gelu(+Inf) = +Inf and gelu(−Inf) = NaN;
// binary operations are IEEE arithmetic.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/detail/simd.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt::kernels {

enum class unary_op : std::uint8_t { relu, silu, sigmoid, gelu };
enum class binary_op : std::uint8_t { add, sub, mul };

inline const char* op_name(unary_op op) {
  switch (op) {
    case unary_op::relu: return "relu";
    case unary_op::silu: return "silu";
    case unary_op::sigmoid: return "sigmoid";
    case unary_op::gelu: return "gelu";
  }
  return "?";
}
inline const char* op_name(binary_op op) {
  switch (op) {
    case binary_op::add: return "add";
    case binary_op::sub: return "sub";
    case binary_op::mul: return "mul";
  }
  return "?";
}

inline float apply(unary_op op, float x) {
  switch (op) {
    case unary_op::relu: return x < 0.0f ? 0.0f : x;  // NaN stays NaN, as in PyTorch
    case unary_op::silu: return x / (1.0f + std::exp(-x));
    case unary_op::sigmoid: return 1.0f / (1.0f + std::exp(-x));
    case unary_op::gelu: return x * 0.5f * (1.0f + std::erf(x * 0.70710678118654752f));
  }
  return x;
}

// y[i] = op(x[i]); y may be x (in place).
inline void unary(unary_op op, std::int64_t n, const float* x, float* y, thread_pool& pool) {
  constexpr std::int64_t chunk = 1 << 14;
  pool.parallel_for(static_cast<std::size_t>((n + chunk - 1) / chunk), [&](std::size_t c0, std::size_t c1) {
    const auto begin = static_cast<std::int64_t>(c0) * chunk, end = std::min(n, static_cast<std::int64_t>(c1) * chunk);
    switch (op) {
      case unary_op::relu:
        for (auto i = begin; i < end; ++i) y[i] = x[i] < 0.0f ? 0.0f : x[i];
        break;
      case unary_op::gelu: {
        auto i = begin;
#if SPHEREOCC_HAS_SIMD
        // xsimd's erf: within 2 ulp of std::erf, the same form.
        using batch = xsimd::batch<float>;
        for (; i + static_cast<std::int64_t>(batch::size) <= end; i += batch::size) {
          const batch v = batch::load_unaligned(x + i);
          (v * 0.5f * (1.0f + xsimd::erf(v * 0.70710678118654752f))).store_unaligned(y + i);
        }
#endif
        for (; i < end; ++i) y[i] = apply(op, x[i]);
        break;
      }
      default:
        for (auto i = begin; i < end; ++i) y[i] = apply(op, x[i]);
    }
  });
}

// Returns: the broadcast shape of a and b. Throws std::invalid_argument
// naming `what` when they do not broadcast.
inline shape broadcast_shape(const shape& a, const shape& b, const std::string& what) {
  const std::size_t rank = std::max(a.rank(), b.rank());
  std::array<std::int64_t, max_rank> dims{};
  for (std::size_t i = 0; i < rank; ++i) {
    const std::int64_t da = i < a.rank() ? a.back(i) : 1, db = i < b.rank() ? b.back(i) : 1;
    if (da != db && da != 1 && db != 1)
      throw std::invalid_argument(what + ": shapes " + a.str() + " and " + b.str() + " do not broadcast");
    dims[rank - 1 - i] = da == 1 ? db : da;
  }
  return shape(std::span<const std::int64_t>(dims.data(), rank));
}

namespace detail {
// Element strides of t's axes within the broadcast shape `out` (0 where t
// stretches), padded at the front to max_rank.
inline std::array<std::int64_t, max_rank> broadcast_strides(const shape& t, const shape& out) {
  std::array<std::int64_t, max_rank> s{};
  std::int64_t stride = 1;
  for (std::size_t i = 0; i < t.rank(); ++i) {
    const std::int64_t d = t.back(i);
    s[max_rank - 1 - i] = (d == 1 && out.back(i) != 1) ? 0 : stride;
    stride *= d;
  }
  return s;
}
}  // namespace detail

// y = a op b with broadcasting; y has the broadcast shape and may alias a
// when a already has it.
inline void binary(binary_op op, const shape& sa, const float* a, const shape& sb, const float* b, float* y,
                   thread_pool& pool) {
  const shape out = broadcast_shape(sa, sb, op_name(op));
  std::array<std::int64_t, max_rank> dims{};
  for (std::size_t i = 0; i < out.rank(); ++i) dims[max_rank - 1 - i] = out.back(i);
  for (std::size_t i = out.rank(); i < max_rank; ++i) dims[max_rank - 1 - i] = 1;
  const auto stra = detail::broadcast_strides(sa, out), strb = detail::broadcast_strides(sb, out);
  const std::int64_t inner = dims[max_rank - 1], outer = out.numel() / std::max<std::int64_t>(inner, 1);
  if (out.numel() == 0) return;
  const std::int64_t ia = stra[max_rank - 1], ib = strb[max_rank - 1];
  pool.parallel_for(static_cast<std::size_t>(outer), [&](std::size_t r0, std::size_t r1) {
    for (auto r = static_cast<std::int64_t>(r0); r < static_cast<std::int64_t>(r1); ++r) {
      std::int64_t rest = r, oa = 0, ob = 0;
      for (std::size_t d = max_rank - 1; d-- > 0;) {
        const std::int64_t idx = rest % dims[d];
        rest /= dims[d];
        oa += idx * stra[d];
        ob += idx * strb[d];
      }
      const float* pa = a + oa;
      const float* pb = b + ob;
      float* py = y + r * inner;
      switch (op) {
        case binary_op::add:
          for (std::int64_t i = 0; i < inner; ++i) py[i] = pa[i * ia] + pb[i * ib];
          break;
        case binary_op::sub:
          for (std::int64_t i = 0; i < inner; ++i) py[i] = pa[i * ia] - pb[i * ib];
          break;
        case binary_op::mul:
          for (std::int64_t i = 0; i < inner; ++i) py[i] = pa[i * ia] * pb[i * ib];
          break;
      }
    }
  });
}

}  // namespace sphereocc::rt::kernels
