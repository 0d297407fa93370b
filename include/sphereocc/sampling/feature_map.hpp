// The memory of the dense 2-D feature maps the samplers read: a batch of
// maps with a channel count, rows (height) and columns (width), stored
// contiguously in one of two layouts:
//   channels_first  [N, C, H, W] (PyTorch's default, NCHW)
//   channels_last   [N, H, W, C] (NHWC; mmcv's value layout; the fast path)
// Row 0 is the top row, column 0 the left column.
#pragma once

#include <cstdint>

#include "sphereocc/sampling/detail/checks.hpp"

namespace sphereocc {

enum class channel_layout { channels_first, channels_last };

struct feature_map_shape {
  std::int64_t batch = 1;
  std::int64_t channels = 1;
  std::int64_t height = 1;
  std::int64_t width = 1;

  // Returns: N · C · H · W.
  // Throws std::invalid_argument when an extent is negative or the count
  // overflows int64.
  std::int64_t elements(const char* function) const {
    return detail::checked_product({batch, channels, height, width}, function, "feature map");
  }
};

}  // namespace sphereocc
