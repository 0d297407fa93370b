#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "sampling/support.hpp"
#include "sphereocc/sampling/dcnv3.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

namespace {

constexpr int oracle_seed = 11;

template <class T>
struct dcnv3_case {
  feature_map_shape shape;
  dcnv3_params params;
  std::vector<T> input, offset, mask;
};

template <class T>
dcnv3_case<T> load_case(const oracle_result& r, const std::string& name) {
  dcnv3_case<T> c;
  const auto& in = array_of(r, name + ".input").shape;
  c.shape = {in[0], in[3], in[1], in[2]};
  if (r.count(name + ".params")) {
    const auto q = oracle_values<std::int64_t>(r, name + ".params");
    c.params = {q[0],     q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], oracle_values<double>(r, name + ".scale")[0],
                q[9] != 0};
  } else {
    c.params.groups = 4;  // the hostile case: stage 1
  }
  c.input = oracle_values<T>(r, name + ".input");
  c.offset = oracle_values<T>(r, name + ".offset");
  c.mask = oracle_values<T>(r, name + ".mask");
  return c;
}

template <class T>
std::vector<T> run(const dcnv3_case<T>& c, sampling_padding padding = sampling_padding::zeros(),
                   thread_pool& pool = default_pool()) {
  auto p = c.params;
  p.padding = padding;
  const auto g = dcnv3_output_shape(c.shape, p);
  std::vector<T> out(static_cast<std::size_t>(c.shape.batch * g.out_h * g.out_w * c.shape.channels), T(-12345));
  dcnv3_core<T>(c.input, c.shape, c.offset, c.mask, out, p, pool);
  return out;
}

}  // namespace

TEMPLATE_TEST_CASE("dcnv3_core matches dcnv3_core_pytorch and the tiled wrap reference", "[dcnv3]", float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_dcnv3.py", oracle_seed);
  double worst = 0, worst_wrap = 0;
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) {
    const std::string name = std::to_string(i);
    const auto c = load_case<T>(r, name);
    INFO("case " << name << ": C " << c.shape.channels << " in " << c.params.groups << " groups at " << c.shape.height
                 << " x " << c.shape.width << ", kernel " << c.params.kernel_h << " x " << c.params.kernel_w);
    worst = std::max(
        worst, check_against(run(c), oracle_values<double>(r, name + ".out"), oracle_values<double>(r, name + ".mag")));
    INFO("wrap_x vs the tiled map");
    const auto mag = with_tiling_shift<T>(oracle_values<double>(r, name + ".wrapmag"), c.input, c.shape.width,
                                          oracle_values<std::int64_t>(r, name + ".tiles")[0]);
    worst_wrap = std::max(
        worst_wrap, check_against(run(c, sampling_padding::wrap_x()), oracle_values<double>(r, name + ".wrap"), mag));
  }
  WARN("dcnv3_core vs dcnv3_core_pytorch, " << dtype_flag<T>() << ": max |err| / magnitude = " << worst);
  WARN("dcnv3_core wrap_x vs tiled reference, " << dtype_flag<T>() << ": max |err| / magnitude = " << worst_wrap);
}

TEMPLATE_TEST_CASE("dcnv3_core: entirely hostile offsets give the padding result", "[dcnv3][edge]", float, double) {
  using T = TestType;
  const auto& r = sampler_oracle<T>("sampling_dcnv3.py", oracle_seed);
  const auto c = load_case<T>(r, "hostile");
  // NaN, ±Inf, ±1e30 and ±2^31 pixels: every such sample reads nothing.
  check_against(run(c), oracle_values<double>(r, "hostile.out"), oracle_values<double>(r, "hostile.mag"));
  // Every offset hostile: nothing is read (the sanitizer build checks the
  // reads), zeros come out, wrapping or not (NaN and ±Inf only for the wrap:
  // a huge finite x wraps to a column of the map).
  for (const T bad : {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(),
                      -std::numeric_limits<T>::infinity(), T(1e30), T(-1e30), T(0x1p31)}) {
    INFO("offset " << bad);
    auto all = c;
    std::fill(all.offset.begin(), all.offset.end(), bad);
    for (const T v : run(all)) REQUIRE(v == T(0));
    if (std::isfinite(bad)) {
      for (const T v : run(all, sampling_padding::wrap_x())) REQUIRE(std::isfinite(v));
    } else {
      for (const T v : run(all, sampling_padding::wrap_x())) REQUIRE(v == T(0));
    }
  }
}

TEMPLATE_TEST_CASE("dcnv3_core: masks, wrap and the points' order on a small map", "[dcnv3][edge]", float, double) {
  using T = TestType;
  // One group of one channel, a 2 x 6 map (padded 4 x 8: every normalisation
  // is exact), 3 x 3 kernel: out = Σ_p mask_p · sample_p. Row 0 is checked.
  const feature_map_shape shape{1, 1, 2, 6};
  const std::vector<T> input = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  dcnv3_params p;
  p.groups = 1;
  const auto core = [&](const std::vector<T>& offset, const std::vector<T>& mask, sampling_padding padding) {
    p.padding = padding;
    std::vector<T> out(12);
    dcnv3_core<T>(input, shape, offset, mask, out, p);
    return std::vector<T>(out.begin(), out.begin() + 6);
  };
  // Only point 1 (column j = 0, row i = 1: the left neighbour) weighted.
  std::vector<T> offset(12 * 18, T(0)), mask(12 * 9, T(0));
  for (int q = 0; q < 12; ++q) mask[q * 9 + 1] = 1;
  CHECK(core(offset, mask, sampling_padding::zeros()) == std::vector<T>{0, 1, 2, 3, 4, 5});
  CHECK(core(offset, mask, sampling_padding::wrap_x()) == std::vector<T>{6, 1, 2, 3, 4, 5});
  // Point 5 (j = 1, i = 2) is the pixel below; point 7 (j = 2, i = 1) the right neighbour.
  std::fill(mask.begin(), mask.end(), T(0));
  for (int q = 0; q < 12; ++q) mask[q * 9 + 5] = 1;
  CHECK(core(offset, mask, sampling_padding::zeros()) == std::vector<T>{7, 8, 9, 10, 11, 12});
  std::fill(mask.begin(), mask.end(), T(0));
  for (int q = 0; q < 12; ++q) mask[q * 9 + 7] = 1;
  CHECK(core(offset, mask, sampling_padding::wrap_x()) == std::vector<T>{2, 3, 4, 5, 6, 1});
  // Offsets are (Δx, Δy): pixel 0, point 7 moves from x = 1 to 1.5, then to row 0.5.
  offset[7 * 2] = T(0.5);
  CHECK(core(offset, mask, sampling_padding::zeros())[0] == T(2.5));
  offset[7 * 2 + 1] = T(0.5);
  CHECK(core(offset, mask, sampling_padding::zeros())[0] == T(5.5));
  // offset_scale scales the offsets and the kernel's spread: x = 2 · 1 + 2 · 0.5.
  p.offset_scale = 2;
  offset[7 * 2 + 1] = T(0);
  CHECK(core(offset, mask, sampling_padding::zeros())[0] == T(4));
  p.offset_scale = 1;
  // Off the map: nothing read; a NaN mask there is never multiplied.
  offset[7 * 2 + 1] = T(5);
  CHECK(core(offset, mask, sampling_padding::zeros())[0] == T(0));
  mask[7] = std::numeric_limits<T>::quiet_NaN();
  CHECK(core(offset, mask, sampling_padding::zeros())[0] == T(0));
  // On the map, a NaN mask makes the output NaN.
  offset[7 * 2 + 1] = T(0);
  CHECK(std::isnan(core(offset, mask, sampling_padding::zeros())[0]));
}

TEMPLATE_TEST_CASE("dcnv3_core is bit-identical at 1 and 2 threads", "[dcnv3][threads]", float, double) {
  using T = TestType;
  const auto& r = sampler_oracle<T>("sampling_dcnv3.py", oracle_seed);
  thread_pool one(1), two(2);
  for (const char* name : {"0", "4", "5"}) {
    const auto c = load_case<T>(r, name);
    for (const auto padding : {sampling_padding::zeros(), sampling_padding::wrap_x()}) {
      const auto a = run(c, padding, one), b = run(c, padding, two);
      CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
    }
  }
}

TEST_CASE("dcnv3_core rejects bad parameters and sizes", "[dcnv3][errors]") {
  const feature_map_shape shape{1, 8, 5, 6};
  const dcnv3_params params{2};
  std::vector<float> input(240, 1.0f), offset(30 * 36, 0.0f), mask(30 * 18, 1.0f), out(240, -1.0f);
  CHECK_NOTHROW(dcnv3_core<float>(input, shape, offset, mask, out, params));
  std::fill(out.begin(), out.end(), -1.0f);
  const auto fails = [&](const feature_map_shape& s, dcnv3_params p) {
    CHECK_THROWS_AS(dcnv3_core<float>(input, s, offset, mask, out, p), std::invalid_argument);
  };
  fails(shape, {0});                                     // groups
  fails(shape, {3});                                     // 3 groups do not divide 8 channels
  fails(shape, {2, 0});                                  // kernel
  fails(shape, {2, 3, 3, 0});                            // stride
  fails(shape, {2, 3, 3, 1, 1, -1});                     // padding
  fails(shape, {2, 3, 3, 1, 1, 1, 1, 0});                // dilation
  fails(shape, {2, 9, 3, 1, 1, 0, 0});                   // kernel larger than the input
  fails(shape, {2, 3, 5, 1, 1, 1, 1, 1, 1, 1.0, true});  // remove_center, non-square
  fails({1, 8, 0, 6}, params);                           // empty map
  fails({1, 8, 5, 7}, params);                           // sizes no longer match
  dcnv3_params border = params;
  border.padding = sampling_padding::border();
  fails(shape, border);
  border.padding = sampling_padding::wrap_x(edge_rule::border);
  fails(shape, border);
  CHECK(std::all_of(out.begin(), out.end(), [](float v) { return v == -1.0f; }));
  // An empty batch writes nothing.
  std::vector<float> none;
  CHECK_NOTHROW(dcnv3_core<float>(none, {0, 8, 5, 6}, none, none, none, params));
}
