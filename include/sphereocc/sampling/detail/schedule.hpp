// Work distribution of the samplers: fixed units of work dealt to the pool's
// threads round-robin. A unit's result never depends on the thread that runs
// it, so outputs are bit-identical for any thread count; dealing units in
// turn (rather than in contiguous ranges) evens out inputs whose cost varies
// along the data, such as samples that fall outside the map in some regions.
#pragma once

#include <algorithm>
#include <cstdint>

#include "sphereocc/core/thread_pool.hpp"

namespace sphereocc::detail {

// Calls unit_fn(state, u) for every u in [0, units), unit u on lane u mod T
// of T = min(pool.size(), units) lanes, one lane per thread; state =
// setup_fn(lane), made once per lane before its units.
template <class Setup, class Unit>
void for_each_unit(thread_pool& pool, std::int64_t units, Setup&& setup_fn, Unit&& unit_fn) {
  if (units <= 0) return;
  const auto lanes = static_cast<std::int64_t>(std::min<std::size_t>(pool.size(), static_cast<std::size_t>(units)));
  pool.parallel_for(static_cast<std::size_t>(lanes), [&](std::size_t l0, std::size_t l1) {
    for (auto lane = static_cast<std::int64_t>(l0); lane < static_cast<std::int64_t>(l1); ++lane) {
      auto state = setup_fn(lane);
      for (std::int64_t u = lane; u < units; u += lanes) unit_fn(state, u);
    }
  });
}

}  // namespace sphereocc::detail
