#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "sampling/support.hpp"
#include "sphereocc/sampling/deformable_conv.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

namespace {

constexpr int oracle_seed = 5;

// One oracle case moved to the channels-last layouts of deformable_conv2d.
template <class T>
struct dcn_case {
  feature_map_shape shape;
  deformable_conv_params params;
  std::int64_t out_h = 0, out_w = 0;
  std::vector<T> input, offset, mask, weight, bias;
};

template <class T>
dcn_case<T> load_case(const oracle_result& r, const std::string& name) {
  dcn_case<T> c;
  const auto& in = array_of(r, name + ".input").shape;
  const auto& w = array_of(r, name + ".weight").shape;
  const auto& off = array_of(r, name + ".offset").shape;
  const auto q = oracle_values<std::int64_t>(r, name + ".params");
  c.shape = {in[0], in[1], in[2], in[3]};
  c.params = {w[0], w[2], w[3], q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]};
  c.out_h = off[2];
  c.out_w = off[3];
  const std::int64_t pixels = c.out_h * c.out_w;
  c.input = to_channels_last(oracle_values<T>(r, name + ".input"), in[0], in[1], in[2] * in[3]);
  c.offset = to_channels_last(oracle_values<T>(r, name + ".offset"), in[0], off[1], pixels);
  c.mask = to_channels_last(oracle_values<T>(r, name + ".mask"), in[0], off[1] / 2, pixels);
  const auto oihw = oracle_values<T>(r, name + ".weight");
  c.weight.resize(oihw.size());
  weights_oihw_to_ohwi<T>(oihw, w[0], w[1], w[2], w[3], c.weight);
  if (q[8]) c.bias = oracle_values<T>(r, name + ".bias");
  return c;
}

// Runs deformable_conv2d and returns the output channels-first.
template <class T>
std::vector<T> run(const dcn_case<T>& c, thread_pool& pool = default_pool()) {
  const std::int64_t pixels = c.out_h * c.out_w;
  std::vector<T> out(static_cast<std::size_t>(c.shape.batch * pixels * c.params.out_channels), T(-12345));
  std::vector<T> workspace(static_cast<std::size_t>(deformable_conv_workspace_size<T>(c.shape, c.params, pool.size())));
  deformable_conv2d<T>(c.input, c.shape, c.offset, c.mask, c.weight, c.bias, out, c.params, workspace, pool);
  return to_channels_first(out, c.shape.batch, c.params.out_channels, pixels);
}

}  // namespace

TEMPLATE_TEST_CASE("deformable_conv2d matches torchvision and mmcv semantics", "[dcn]", float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_dcn.py", oracle_seed);
  double worst = 0;
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) {
    const std::string name = std::to_string(i);
    const auto c = load_case<T>(r, name);
    INFO("case " << name << ": C " << c.shape.channels << " at " << c.shape.height << " x " << c.shape.width
                 << ", groups " << c.params.groups << ", deform groups " << c.params.deform_groups);
    // torchvision's offset and mask layout is mmcv's: the oracle's float64
    // mmcv-semantics reference agrees with torchvision to rounding.
    CHECK(oracle_values<double>(r, name + ".mmcv_gap")[0] <= 1e-12);
    const auto ours = run(c);
    const auto ref = oracle_values<double>(r, name + ".out");
    worst = std::max(worst, check_against(ours, ref, oracle_values<double>(r, name + ".mag")));
  }
  WARN("deformable_conv2d vs torchvision, " << dtype_flag<T>() << ": max |err| / magnitude = " << worst);
}

// bf16 rounds each sampled column value and each weight (relative error ≤
// 2^-9 each), so every product is within (2^-8 + 2^-18) of its magnitude and
// each output within that share of Σ |column| · |weight| of the exact
// result, plus the float sums' rounding (sampler_rtol of the same). The
// oracle's float64 torchvision result on |input|, |weight|, |mask| (`mag`)
// bounds Σ |column| · |weight|: each column value is a bilinear blend of
// inputs times the mask.
TEST_CASE("deformable_conv2d in bf16 is the exact result within bf16's rounding", "[dcn][bf16]") {
  if (!detail::bf16_supported()) {
    WARN("no AVX-512 BF16 on this CPU: the bf16 product is not tested");
    return;
  }
  const auto& r = sampler_oracle<float>("sampling_dcn.py", oracle_seed);
  thread_pool one(1), two(2);
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) {
    const std::string name = std::to_string(i);
    auto c = load_case<float>(r, name);
    c.params.bf16 = true;
    const auto got = run(c, one);
    const auto want = oracle_values<double>(r, name + ".out"), mag = oracle_values<double>(r, name + ".mag");
    INFO("case " << i << ": C " << c.shape.channels << ", groups " << c.params.groups);
    REQUIRE(got.size() == want.size());
    std::size_t outside = 0;
    for (std::size_t k = 0; k < want.size(); ++k)
      outside += !(std::abs(got[k] - want[k]) <= (0x1p-8 + 0x1p-18 + sampler_rtol<float>)*mag[k]);
    CHECK(outside == 0);
    const auto again = run(c, two);
    CHECK(std::memcmp(got.data(), again.data(), got.size() * sizeof(float)) == 0);
  }
  auto c = load_case<double>(sampler_oracle<double>("sampling_dcn.py", oracle_seed), "0");
  c.params.bf16 = true;
  CHECK_THROWS_AS(run(c), std::invalid_argument);  // bf16 is float only
}

TEMPLATE_TEST_CASE("deformable_conv2d is bit-identical at 1 and 2 threads", "[dcn][threads]", float, double) {
  using T = TestType;
  const auto& r = sampler_oracle<T>("sampling_dcn.py", oracle_seed);
  thread_pool one(1), two(2);
  for (const char* name : {"0", "2"}) {
    const auto c = load_case<T>(r, name);
    const auto a = run(c, one), b = run(c, two);
    CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
  }
}

TEMPLATE_TEST_CASE("deformable_conv2d: non-finite offsets and masks", "[dcn][edge]", float, double) {
  using T = TestType;
  // 1 × 1 kernel, one channel, weight 1: out = mask · bilinear(input, shifted).
  const feature_map_shape shape{1, 1, 2, 3};
  const std::vector<T> input = {1, 2, 3, 4, 5, 6}, weight = {1}, none;
  const deformable_conv_params params{1, 1, 1, 1, 1, 0, 0, 1, 1, 1, 1};
  std::vector<T> workspace(
      static_cast<std::size_t>(deformable_conv_workspace_size<T>(shape, params, default_pool().size())));
  const auto conv = [&](std::vector<T> offset, std::vector<T> mask) {
    std::vector<T> out(6);
    deformable_conv2d<T>(input, shape, offset, mask, weight, none, out, params, workspace);
    return out;
  };
  constexpr T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  // Pixel 0 moves by (Δy, Δx) = (1, 0.5): between 4 and 5; the others by 0.
  std::vector<T> offset(12, T(0)), mask(6, T(1));
  offset[0] = 1;
  offset[1] = 0.5;
  CHECK(conv(offset, mask) == std::vector<T>{T(4.5), 2, 3, 4, 5, 6});
  for (const T bad : {nan, inf, -inf, T(3e38), T(-3e38), T(0x1p31)}) {
    INFO("offset " << bad);
    offset[0] = 0;
    offset[1] = bad;
    CHECK(conv(offset, mask) == std::vector<T>{0, 2, 3, 4, 5, 6});
    offset[0] = bad;
    offset[1] = 0;
    CHECK(conv(offset, mask) == std::vector<T>{0, 2, 3, 4, 5, 6});
  }
  // A NaN mask makes its column NaN even where the sample is outside.
  offset[0] = 5;
  mask[0] = nan;
  CHECK(std::isnan(conv(offset, mask)[0]));
  mask[0] = 0.5;
  CHECK(conv(offset, mask)[0] == 0);
}

TEST_CASE("deformable_conv2d rejects bad parameters and sizes", "[dcn][errors]") {
  const feature_map_shape shape{1, 4, 5, 6};
  const deformable_conv_params params{4};
  std::vector<float> input(120, 1.0f), offset(30 * 18, 0.0f), mask(30 * 9, 1.0f), weight(4 * 9 * 4, 0.1f), bias,
      out(30 * 4, -1.0f);
  std::vector<float> workspace(static_cast<std::size_t>(deformable_conv_workspace_size<float>(shape, params, 2)));
  thread_pool two(2);
  CHECK_NOTHROW(deformable_conv2d<float>(input, shape, offset, mask, weight, bias, out, params, workspace, two));
  std::fill(out.begin(), out.end(), -1.0f);
  const auto fails = [&](const feature_map_shape& s, const deformable_conv_params& p) {
    CHECK_THROWS_AS(deformable_conv2d<float>(input, s, offset, mask, weight, bias, out, p, workspace, two),
                    std::invalid_argument);
  };
  fails(shape, {4, 0});                             // kernel
  fails(shape, {4, 3, 3, 0});                       // stride
  fails(shape, {4, 3, 3, 1, 1, -1});                // padding
  fails(shape, {4, 3, 3, 1, 1, 1, 1, 1, 1, 3});     // groups do not divide 4
  fails(shape, {4, 3, 3, 1, 1, 1, 1, 1, 1, 1, 3});  // deform groups do not divide 4
  fails(shape, {4, 9, 9, 1, 1, 0, 0});              // kernel larger than the input
  fails({1, 4, 0, 6}, params);                      // empty map
  fails({1, 4, 5, 6}, {5});                         // weight size
  fails({1, 3, 5, 6}, {4});                         // input size
  CHECK_THROWS_AS(deformable_conv2d<float>(input, shape, offset, mask, weight, bias, out, params,
                                           std::span(workspace).first(workspace.size() - 1), two),
                  std::invalid_argument);
  CHECK_THROWS_AS(deformable_conv2d<float>(input, shape, std::span(offset).first(10), mask, weight, bias, out, params,
                                           workspace, two),
                  std::invalid_argument);
  CHECK_THROWS_AS(
      deformable_conv2d<float>(input, shape, offset, mask, weight, std::vector<float>(3), out, params, workspace, two),
      std::invalid_argument);
  CHECK(out == std::vector<float>(120, -1.0f));
}
