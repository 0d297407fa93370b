// Elementwise kernels: unary activations and binary operations with numpy
// broadcasting (shapes aligned at the last axis; an extent of 1 stretches).
// Non-finite values follow PyTorch's CPU kernels: relu(NaN) = NaN,
// sigmoid(±Inf) = 1 / 0, silu(x) = x / (1 + exp(−x)) so silu(+Inf) = +Inf and
// silu(−Inf) = NaN, gelu (the exact erf form, torch.nn.GELU's default)
// x · 0.5 · (1 + erf(x / √2)) so gelu(+Inf) = +Inf and gelu(−Inf) = NaN;
// binary operations are IEEE arithmetic.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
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

// The broadcast as few axes as it needs, innermost last: extent-1 axes
// dropped, and an axis merged into the next inner one wherever both
// operands step through the pair as through one axis (both contiguous
// there, or both stretched), so [M, 8, 1, 2, 2] + [M, 1, 1, 1, 2] walks
// [M, 16, 2] and a same-shape operation one axis.
struct broadcast_walk {
  std::array<std::int64_t, max_rank> dims{}, sa{}, sb{};
  std::size_t rank = 0;
};

inline broadcast_walk coalesce(const shape& out, const std::array<std::int64_t, max_rank>& stra,
                               const std::array<std::int64_t, max_rank>& strb) {
  broadcast_walk w;
  for (std::size_t i = max_rank - out.rank(); i < max_rank; ++i) {
    const std::int64_t d = out.back(max_rank - 1 - i);
    if (d == 1) continue;
    const std::size_t k = w.rank;
    if (k > 0 && w.sa[k - 1] == stra[i] * d && w.sb[k - 1] == strb[i] * d) {
      w.dims[k - 1] *= d;
      w.sa[k - 1] = stra[i];
      w.sb[k - 1] = strb[i];
      continue;
    }
    w.dims[k] = d;
    w.sa[k] = stra[i];
    w.sb[k] = strb[i];
    ++w.rank;
  }
  if (w.rank == 0) w = {{1}, {0}, {0}, 1};
  return w;
}

// y[0, n) = a[i · ia] op b[i · ib]: contiguous and stretched operands as
// loops the compiler vectorises.
template <class Op>
void binary_run(Op op, const float* a, std::int64_t ia, const float* b, std::int64_t ib, float* y, std::int64_t n) {
  if (ia == 1 && ib == 1) {
    for (std::int64_t i = 0; i < n; ++i) y[i] = op(a[i], b[i]);
  } else if (ia == 1 && ib == 0) {
    const float v = *b;
    for (std::int64_t i = 0; i < n; ++i) y[i] = op(a[i], v);
  } else if (ia == 0 && ib == 1) {
    const float v = *a;
    for (std::int64_t i = 0; i < n; ++i) y[i] = op(v, b[i]);
  } else {
    for (std::int64_t i = 0; i < n; ++i) y[i] = op(a[i * ia], b[i * ib]);
  }
}

// y[e0, e1) of the walk: the multi-index of e0 once, then an odometer over
// runs of the innermost axis, or, when that axis is short (the attention's
// [M][heads][points][2] locations), over whole rows of the next axis.
template <class Op>
void binary_range(Op op, const broadcast_walk& w, const float* a, const float* b, float* y, std::int64_t e0,
                  std::int64_t e1) {
  constexpr std::int64_t short_row = 16;
  const std::size_t last = w.rank - 1;
  std::array<std::int64_t, max_rank> idx{};
  std::int64_t oa = 0, ob = 0;
  std::int64_t rest = e0;
  for (std::size_t k = w.rank; k-- > 0;) {
    idx[k] = rest % w.dims[k];
    rest /= w.dims[k];
    oa += idx[k] * w.sa[k];
    ob += idx[k] * w.sb[k];
  }
  // Steps idx[k] by `count` and carries into the outer axes.
  const auto advance = [&](std::size_t k, std::int64_t count) {
    idx[k] += count;
    oa += count * w.sa[k];
    ob += count * w.sb[k];
    for (; k > 0 && idx[k] == w.dims[k]; --k) {
      idx[k] = 0;
      oa += w.sa[k - 1] - w.dims[k] * w.sa[k];
      ob += w.sb[k - 1] - w.dims[k] * w.sb[k];
      ++idx[k - 1];
    }
  };
  const std::int64_t n0 = w.dims[last];
  for (std::int64_t e = e0; e < e1;) {
    if (last > 0 && n0 < short_row && idx[last] == 0) {
      const std::int64_t rows = std::min(w.dims[last - 1] - idx[last - 1], (e1 - e) / n0);
      if (rows > 0) {
        const std::int64_t ra = w.sa[last - 1], rb = w.sb[last - 1], ia = w.sa[last], ib = w.sb[last];
        for (std::int64_t r = 0; r < rows; ++r)
          for (std::int64_t i = 0; i < n0; ++i)
            y[e + r * n0 + i] = op(a[oa + r * ra + i * ia], b[ob + r * rb + i * ib]);
        e += rows * n0;
        advance(last - 1, rows);
        continue;
      }
    }
    const std::int64_t run = std::min(n0 - idx[last], e1 - e);
    binary_run(op, a + oa, w.sa[last], b + ob, w.sb[last], y + e, run);
    e += run;
    advance(last, run);
  }
}
}  // namespace detail

// y = a op b with broadcasting; y has the broadcast shape and may alias a
// when a already has it.
inline void binary(binary_op op, const shape& sa, const float* a, const shape& sb, const float* b, float* y,
                   thread_pool& pool) {
  const shape out = broadcast_shape(sa, sb, op_name(op));
  const std::int64_t n = out.numel();
  if (n == 0) return;
  const auto walk = detail::coalesce(out, detail::broadcast_strides(sa, out), detail::broadcast_strides(sb, out));
  // Blocks of 16 Ki elements: enough work per task to hide its dispatch.
  constexpr std::int64_t block = 1 << 14;
  pool.parallel_for(static_cast<std::size_t>((n + block - 1) / block), [&](std::size_t t0, std::size_t t1) {
    const auto e0 = static_cast<std::int64_t>(t0) * block;
    const auto e1 = std::min(n, static_cast<std::int64_t>(t1) * block);
    switch (op) {
      case binary_op::add: detail::binary_range(std::plus<>{}, walk, a, b, y, e0, e1); break;
      case binary_op::sub: detail::binary_range(std::minus<>{}, walk, a, b, y, e0, e1); break;
      case binary_op::mul: detail::binary_range(std::multiplies<>{}, walk, a, b, y, e0, e1); break;
    }
  });
}

}  // namespace sphereocc::rt::kernels
