// Conversions from PyTorch's layouts to the runtime's, done once when
// weights are loaded (and by tests, for activations).
//
//   activation  PyTorch [N][C][S..]              → runtime [N][S..][C]
//   conv weight [C_out][C_in/g][K..]              → [K..][C_in/g][C_out]
//   ConvTranspose3d weight [C_in][C_out][2][2][2] → [C_in][2][2][2][C_out]
//   Linear weight [N][K]                          → [K][N]
// and the folding of a frozen BatchNorm into the convolution before it.
#pragma once

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "sphereocc/core/thread_pool.hpp"
#include "sphereocc/runtime/kernels/layout.hpp"
#include "sphereocc/runtime/tensor.hpp"

namespace sphereocc::rt {

namespace detail {
inline tensor permuted(const tensor& t, std::vector<std::size_t> perm, const char* what) {
  if (perm.size() != t.shape().rank())
    throw std::invalid_argument(std::string(what) + ": tensor '" + t.name() + "' has shape " + t.shape().str());
  std::vector<std::int64_t> dims;
  dims.reserve(perm.size());
  for (auto p : perm) dims.push_back(t.shape()[p]);
  tensor out = tensor::empty(t.type(), shape(dims), t.name());
  thread_pool serial(1);
  kernels::permute(t.shape(), perm, dtype_size(t.type()), t.raw(), out.raw(), serial);
  return out;
}
}  // namespace detail

// [N][C][S..] → [N][S..][C]. Throws std::invalid_argument below rank 2.
inline tensor channels_last(const tensor& t) {
  const std::size_t r = t.shape().rank();
  if (r < 2) throw std::invalid_argument("channels_last: tensor '" + t.name() + "' has rank " + std::to_string(r));
  std::vector<std::size_t> perm{0};
  for (std::size_t d = 2; d < r; ++d) perm.push_back(d);
  perm.push_back(1);
  return detail::permuted(t, perm, "channels_last");
}

// [N][S..][C] → [N][C][S..], the inverse of channels_last.
inline tensor channels_first(const tensor& t) {
  const std::size_t r = t.shape().rank();
  if (r < 2) throw std::invalid_argument("channels_first: tensor '" + t.name() + "' has rank " + std::to_string(r));
  std::vector<std::size_t> perm{0, r - 1};
  for (std::size_t d = 1; d + 1 < r; ++d) perm.push_back(d);
  return detail::permuted(t, perm, "channels_first");
}

// [C_out][C_in/g][K..] → [K..][C_in/g][C_out].
inline tensor conv_weight_from_torch(const tensor& w) {
  const std::size_t r = w.shape().rank();
  if (r < 3)
    throw std::invalid_argument("conv_weight_from_torch: tensor '" + w.name() + "' has shape " + w.shape().str());
  std::vector<std::size_t> perm;
  for (std::size_t d = 2; d < r; ++d) perm.push_back(d);
  perm.push_back(1);
  perm.push_back(0);
  return detail::permuted(w, perm, "conv_weight_from_torch");
}

// [C_in][C_out][2][2][2] → [C_in][2][2][2][C_out].
inline tensor conv_transpose_weight_from_torch(const tensor& w) {
  return detail::permuted(w, {0, 2, 3, 4, 1}, "conv_transpose_weight_from_torch");
}

// [N][K] → [K][N].
inline tensor linear_weight_from_torch(const tensor& w) {
  return detail::permuted(w, {1, 0}, "linear_weight_from_torch");
}

// Folds y = γ·(conv(x) + b − μ)/sqrt(σ² + eps) + β into the convolution:
// w ← w·s, b ← (b − μ)·s + β with s = γ / sqrt(σ² + eps), per output channel.
// w is in the runtime layout (C_out last); bias may be empty (0).
// Throws std::invalid_argument for mismatched sizes or a negative variance.
inline void fold_batch_norm(tensor& w, std::vector<float>& bias, std::span<const float> gamma,
                            std::span<const float> beta, std::span<const float> mean, std::span<const float> var,
                            float eps) {
  const auto c = static_cast<std::size_t>(w.shape().back());
  if (gamma.size() != c || beta.size() != c || mean.size() != c || var.size() != c ||
      (!bias.empty() && bias.size() != c))
    throw std::invalid_argument("fold_batch_norm: '" + w.name() + "' has " + std::to_string(c) +
                                " output channels; the batch-norm parameters do not");
  if (bias.empty()) bias.assign(c, 0.0f);
  std::vector<double> s(c);
  for (std::size_t o = 0; o < c; ++o) {
    if (!(var[o] >= 0))
      throw std::invalid_argument("fold_batch_norm: '" + w.name() + "' has a negative or NaN variance");
    s[o] = gamma[o] / std::sqrt(static_cast<double>(var[o]) + eps);
    bias[o] = static_cast<float>((bias[o] - mean[o]) * s[o] + beta[o]);
  }
  auto v = w.values<float>();
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(v[i] * s[i % c]);
}

}  // namespace sphereocc::rt
