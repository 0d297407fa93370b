// Shapes: the one type for the extents of an n-dimensional array, used by
// npy arrays, safetensors tensors and runtime tensors. Extents are int64
// (numpy's and PyTorch's), the last axis is the fastest in memory (C order),
// and every message spells extents as extents_text does: "[2, 3]".
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>

namespace sphereocc {

// The largest rank a shape holds: numpy 1.x's NPY_MAXDIMS, the largest any
// format this library reads allows. An area may allow less (the runtime's
// kernels take rank ≤ rt::max_rank).
inline constexpr std::size_t max_shape_rank = 32;

// Returns: "[2, 3]", "[5]" or "[]": extents as every message spells them
// (also extents not yet validated into a shape, such as a file's uint64s).
template <class Extent>
std::string extents_text(std::span<const Extent> dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + "]";
}

// Invariant: rank ≤ max_shape_rank, every extent ≥ 0, numel() fits int64.
class shape {
 public:
  constexpr shape() = default;
  // Throws std::invalid_argument when the invariant would not hold.
  shape(std::initializer_list<std::int64_t> dims) : shape(std::span<const std::int64_t>(dims.begin(), dims.size())) {}
  explicit shape(std::span<const std::int64_t> dims) {
    if (dims.size() > max_shape_rank)
      throw std::invalid_argument("shape: rank " + std::to_string(dims.size()) + " exceeds " +
                                  std::to_string(max_shape_rank));
    std::int64_t n = 1;
    for (const auto d : dims) {
      if (d < 0) throw std::invalid_argument("shape: negative extent " + std::to_string(d));
      if (d != 0 && n > std::numeric_limits<std::int64_t>::max() / d)
        throw std::invalid_argument("shape: element count overflows int64");
      n *= d;
    }
    std::copy(dims.begin(), dims.end(), dims_.begin());
    rank_ = dims.size();
  }

  std::size_t rank() const noexcept { return rank_; }
  // Throws std::out_of_range for i ≥ rank().
  std::int64_t operator[](std::size_t i) const {
    if (i >= rank_) throw std::out_of_range("shape: axis " + std::to_string(i) + " of " + str());
    return dims_[i];
  }
  // The extent of axis i counted from the end: back(0) is the last axis.
  // Throws std::out_of_range for i ≥ rank().
  std::int64_t back(std::size_t i = 0) const {
    if (i >= rank_) throw std::out_of_range("shape: axis " + std::to_string(i) + " from the end of " + str());
    return dims_[rank_ - 1 - i];
  }
  // Returns: the number of elements, the product of the extents (1 for rank 0).
  std::int64_t numel() const noexcept { return std::accumulate(begin(), end(), std::int64_t{1}, std::multiplies<>()); }
  std::span<const std::int64_t> dims() const noexcept { return {dims_.data(), rank_}; }
  const std::int64_t* begin() const noexcept { return dims_.data(); }
  const std::int64_t* end() const noexcept { return dims_.data() + rank_; }
  bool operator==(const shape& o) const noexcept { return std::ranges::equal(dims(), o.dims()); }

  // Returns: extents_text of the extents.
  std::string str() const { return extents_text(dims()); }

 private:
  std::array<std::int64_t, max_shape_rank> dims_{};
  std::size_t rank_ = 0;
};

}  // namespace sphereocc
