#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sampling/support.hpp"
#include "sphereocc/sampling/region_gate.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

namespace {

constexpr int oracle_seed = 3;

volume_extent extent_of(const oracle_result& r, const std::string& name) {
  const auto v = oracle_values<std::int64_t>(r, name);
  return {v[0], v[1], v[2]};
}

// Relative error for positive quantities (weights, gate): magnitude |ref|.
std::vector<double> magnitudes(const std::vector<double>& ref) {
  std::vector<double> m(ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) m[i] = std::abs(ref[i]);
  return m;
}

}  // namespace

TEMPLATE_TEST_CASE("region gate and gated residual match PyTorch", "[region_gate]", float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_region_gate.py", oracle_seed);
  double worst = 0;
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) {
    const std::string name = std::to_string(i);
    INFO("case " << name);
    const auto volume = extent_of(r, name + ".volume"), region = extent_of(r, name + ".region");
    const auto scores = oracle_values<T>(r, name + ".scores");
    const auto voxels = static_cast<std::size_t>(volume.x * volume.y * volume.z);
    const std::size_t regions = voxels / static_cast<std::size_t>(region.x * region.y * region.z);

    std::vector<T> pooled(regions), weights(regions), gate(voxels);
    region_average_pool<T>(scores, volume, region, pooled);
    worst = std::max(worst, check_against(pooled, oracle_values<double>(r, name + ".pooled"),
                                          oracle_values<double>(r, name + ".pooled_mag")));

    region_softmax_gate<T>(scores, volume, region, weights, gate);
    const auto weights_ref = oracle_values<double>(r, name + ".weights");
    const auto gate_ref = oracle_values<double>(r, name + ".gate");
    worst = std::max(worst, check_against(weights, weights_ref, magnitudes(weights_ref)));
    worst = std::max(worst, check_against(gate, gate_ref, magnitudes(gate_ref)));

    const auto features = oracle_values<T>(r, name + ".features");
    const auto residual = oracle_values<T>(r, name + ".residual");
    const auto gated_ref = oracle_values<double>(r, name + ".gated");
    const auto channels = static_cast<std::int64_t>(residual.size());
    std::vector<double> gated_mag(gated_ref.size());
    for (std::size_t k = 0; k < gated_mag.size(); ++k)
      gated_mag[k] = std::abs(static_cast<double>(features[k])) +
                     std::abs(gate_ref[k % voxels] * static_cast<double>(residual[k / voxels]));
    for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
      INFO((layout == channel_layout::channels_first ? "channels first" : "channels last"));
      const auto in = layout == channel_layout::channels_first
                          ? features
                          : to_channels_last(features, 1, channels, static_cast<std::int64_t>(voxels));
      std::vector<T> out(in.size());
      gated_channel_residual<T>(in, gate, residual, layout, out);
      if (layout == channel_layout::channels_last)
        out = to_channels_first(out, 1, channels, static_cast<std::int64_t>(voxels));
      worst = std::max(worst, check_against(out, gated_ref, gated_mag));
    }
  }
  WARN("region gate vs torch, " << dtype_flag<T>() << ": max relative error = " << worst);
}

TEMPLATE_TEST_CASE("region gate: non-finite scores and degenerate regions", "[region_gate][edge]", float, double) {
  using T = TestType;
  constexpr T inf = std::numeric_limits<T>::infinity();
  const volume_extent volume{2, 2, 1}, region{1, 1, 1};
  std::vector<T> weights(4), gate(4);
  // −Inf regions get weight 0, the others share the mass.
  region_softmax_gate<T>(std::vector<T>{-inf, T(0), T(0), -inf}, volume, region, weights, gate);
  CHECK(weights == std::vector<T>{T(0), T(0.5), T(0.5), T(0)});
  CHECK(gate == std::vector<T>{T(0), T(2), T(2), T(0)});
  // Every score −Inf, a +Inf score, or a NaN score: every weight NaN.
  for (const auto& scores : {std::vector<T>{-inf, -inf, -inf, -inf}, std::vector<T>{T(1), inf, T(0), T(0)},
                             std::vector<T>{T(1), T(2), std::numeric_limits<T>::quiet_NaN(), T(0)}}) {
    region_softmax_gate<T>(scores, volume, region, weights, gate);
    for (std::size_t k = 0; k < 4; ++k) {
      CHECK(std::isnan(weights[k]));
      CHECK(std::isnan(gate[k]));
    }
  }
  // One region: weight 1, gate 1 everywhere.
  std::vector<T> one(1), gate_all(4);
  region_softmax_gate<T>(std::vector<T>{T(5), T(-3), T(1e6), T(0)}, volume, {2, 2, 1}, one, gate_all);
  CHECK(one[0] == T(1));
  CHECK(gate_all == std::vector<T>(4, T(1)));
  // Empty volume: nothing to do.
  std::vector<T> none;
  CHECK_NOTHROW(region_softmax_gate<T>(none, {0, 4, 2}, {5, 2, 2}, none, none));
}

TEST_CASE("region gate rejects regions that do not divide the volume", "[region_gate][errors]") {
  std::vector<float> scores(6 * 4 * 2, 1.0f), weights(2, -1.0f), gate(48, -1.0f);
  CHECK_THROWS_AS(region_softmax_gate<float>(scores, {6, 4, 2}, {4, 4, 2}, weights, gate), std::invalid_argument);
  CHECK_THROWS_AS(region_softmax_gate<float>(scores, {6, 4, 2}, {3, 0, 2}, weights, gate), std::invalid_argument);
  CHECK_THROWS_AS(region_softmax_gate<float>(scores, {6, 4, 2}, {3, -4, 2}, weights, gate), std::invalid_argument);
  CHECK_THROWS_AS(region_softmax_gate<float>(scores, {6, -4, 2}, {3, 4, 2}, weights, gate), std::invalid_argument);
  CHECK_THROWS_AS(region_softmax_gate<float>(scores, {6, 4, 2}, {3, 4, 1}, weights, gate), std::invalid_argument);
  CHECK_THROWS_AS(region_softmax_gate<float>(std::span(scores).first(47), {6, 4, 2}, {3, 4, 2}, weights, gate),
                  std::invalid_argument);
  CHECK(weights == std::vector<float>(2, -1.0f));
  CHECK(gate == std::vector<float>(48, -1.0f));
  CHECK_THROWS_AS(region_average_pool<float>(scores, {6, 4, 2}, {3, 4, 2}, std::span(weights).first(1)),
                  std::invalid_argument);
  std::vector<float> features(3 * 4, 1.0f), g(4, 2.0f), b(3, 0.5f), out(12);
  CHECK_THROWS_AS(
      gated_channel_residual<float>(std::span(features).first(11), g, b, channel_layout::channels_last, out),
      std::invalid_argument);
  CHECK_THROWS_AS(
      gated_channel_residual<float>(features, g, b, channel_layout::channels_last, std::span(out).first(11)),
      std::invalid_argument);
  // In place: F̄ = 1 + 2 · 0.5.
  gated_channel_residual<float>(features, g, b, channel_layout::channels_first, features);
  CHECK(features == std::vector<float>(12, 2.0f));
}
