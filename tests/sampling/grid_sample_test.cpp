#include <catch2/catch.hpp>

#include <sys/mman.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "sampling/support.hpp"
#include "sphereocc/sampling/grid_sample.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

namespace {

constexpr int oracle_seed = 7;

struct grid_case {
  feature_map_shape shape;
  std::int64_t out_h = 0, out_w = 0;
};

grid_case case_shape(const oracle_result& r, const std::string& name) {
  const auto& in = array_of(r, name + ".input").shape;
  const auto& grid = array_of(r, name + ".grid").shape;
  return {{in[0], in[1], in[2], in[3]}, grid[1], grid[2]};
}

// Runs grid_sample in the given layout and returns the output channels-first.
template <class T>
std::vector<T> run_grid_sample(const std::vector<T>& input_nchw, const grid_case& c, const std::vector<T>& grid,
                               grid_sample_options options, thread_pool& pool = default_pool()) {
  const auto& s = c.shape;
  const std::int64_t points = c.out_h * c.out_w;
  std::vector<T> out(static_cast<std::size_t>(s.batch * s.channels * points), T(-12345));
  if (options.layout == channel_layout::channels_first) {
    grid_sample<T>(input_nchw, s, grid, c.out_h, c.out_w, out, options, pool);
    return out;
  }
  const auto input = to_channels_last(input_nchw, s.batch, s.channels, s.height * s.width);
  grid_sample<T>(input, s, grid, c.out_h, c.out_w, out, options, pool);
  return to_channels_first(out, s.batch, s.channels, points);
}

const char* layout_name(channel_layout l) { return l == channel_layout::channels_first ? "NCHW" : "NHWC"; }

sampling_padding padding_named(const std::string& name) {
  if (name == "border") return sampling_padding::border();
  if (name == "reflection") return sampling_padding::reflection();
  return sampling_padding::zeros();
}

}  // namespace

TEMPLATE_TEST_CASE("grid_sample matches torch grid_sample", "[grid_sample]", float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_grid_sample.py", oracle_seed);
  std::vector<std::string> names;
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) names.push_back(std::to_string(i));
  names.push_back("nan");
  double worst = 0;
  for (const auto& name : names) {
    const auto c = case_shape(r, name);
    const auto input = oracle_values<T>(r, name + ".input");
    const auto grid = oracle_values<T>(r, name + ".grid");
    for (const std::string mode : {"bilinear", "nearest"})
      for (const std::string padding : {"zeros", "border", "reflection"})
        for (const int align : {0, 1})
          for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
            const std::string key = mode + "." + padding + "." + std::to_string(align);
            INFO("case " << name << " " << key << " " << layout_name(layout));
            const grid_sample_options options{mode == "nearest" ? interpolation::nearest : interpolation::bilinear,
                                              padding_named(padding), align == 1, layout};
            const auto ours = run_grid_sample(input, c, grid, options);
            const auto ref = oracle_values<double>(r, name + ".out." + key);
            // Nearest copies a value: it must be the very same value.
            const auto mag = mode == "nearest"
                                 ? std::vector<double>{}
                                 : oracle_values<double>(r, name + ".mag." + padding + "." + std::to_string(align));
            worst = std::max(worst, check_against(ours, ref, mag));
          }
  }
  WARN("grid_sample vs torch, " << dtype_flag<T>() << ": max |err| / magnitude = " << worst);
}

TEMPLATE_TEST_CASE("wrap_x matches torch on the horizontally tiled map", "[grid_sample][wrap]", float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_grid_sample.py", oracle_seed);
  double worst = 0;
  for (std::int64_t i = 0; i < oracle_values<std::int64_t>(r, "cases")[0]; ++i) {
    const std::string name = std::to_string(i);
    const auto c = case_shape(r, name);
    const auto input = oracle_values<T>(r, name + ".input");
    const auto grid = oracle_values<T>(r, name + ".grid");
    for (const std::string mode : {"bilinear", "nearest"})
      for (const std::string vertical : {"zeros", "border"})
        for (const int align : {0, 1})
          for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
            const std::string key = mode + "." + vertical + "." + std::to_string(align);
            INFO("case " << name << " wrap." << key << " " << layout_name(layout));
            const auto rule = vertical == "border" ? edge_rule::border : edge_rule::zeros;
            const grid_sample_options options{mode == "nearest" ? interpolation::nearest : interpolation::bilinear,
                                              sampling_padding::wrap_x(rule), align == 1, layout};
            const auto ours = run_grid_sample(input, c, grid, options);
            const auto ref = oracle_values<double>(r, name + ".wrap." + key);
            const auto mag = mode == "nearest"
                                 ? std::vector<double>{}
                                 : with_tiling_shift<T>(oracle_values<double>(r, name + ".wrapmag." + vertical + "." +
                                                                                     std::to_string(align)),
                                                        input, c.shape.width);
            worst = std::max(worst, check_against(ours, ref, mag));
          }
  }
  WARN("grid_sample wrap_x vs tiled reference, " << dtype_flag<T>() << ": max error = " << worst);
}

namespace {

// What a sample at column coordinate g reads from the test map below, per
// padding: nothing (a = -1), column a, or the mean of columns a and b.
struct expected_sample {
  int a = -1, b = -1;
};

struct huge_case {
  double g;
  bool in_float, in_double;  // the T whose arithmetic the expectations follow
  expected_sample zeros, border, reflection, wrap;
};

// Map: W = 8 columns, so that x_pix = fma(g + 1, 4, −0.5); for |g| ≥ 2^24
// (float) the coordinate is a multiple of 16 = 2W and reflects and wraps to
// column 0 exactly. Hand-derived expectations (see docs/sampling.md):
//   float  2^31 → x_pix = 2^33          (the +3.5 is lost to rounding)
//   double 2^31 → x_pix = 2^33 + 3.5    → reflects / wraps to 3.5
//   float  3e38 → x_pix = +Inf (overflow); double → 1.2e39, a multiple of 16
const huge_case huge_cases[] = {
    {std::numeric_limits<double>::quiet_NaN(), true, true, {}, {}, {}, {}},
    {std::numeric_limits<double>::infinity(), true, true, {}, {7}, {}, {}},
    {-std::numeric_limits<double>::infinity(), true, true, {}, {0}, {}, {}},
    {3e38, true, false, {}, {7}, {}, {}},
    {3e38, false, true, {}, {7}, {0}, {0}},
    {-3e38, true, false, {}, {0}, {}, {}},
    {-3e38, false, true, {}, {0}, {0}, {0}},
    {1e30, true, true, {}, {7}, {0}, {0}},
    {-1e30, true, true, {}, {0}, {0}, {0}},
    {0x1p31, true, false, {}, {7}, {0}, {0}},
    {0x1p31, false, true, {}, {7}, {3, 4}, {3, 4}},
    {-0x1p31, true, false, {}, {0}, {0}, {0}},
    {-0x1p31, false, true, {}, {0}, {3, 4}, {3, 4}},
};

double map_value(std::int64_t c, std::int64_t row, std::int64_t col) { return 100.0 * c + 10.0 * row + col + 1; }

}  // namespace

TEMPLATE_TEST_CASE("non-finite and huge coordinates give the padding result", "[grid_sample][edge]", float, double) {
  using T = TestType;
  const feature_map_shape shape{1, 3, 4, 8};
  std::vector<T> map(3 * 4 * 8);
  for (std::int64_t c = 0; c < 3; ++c)
    for (std::int64_t i = 0; i < 4; ++i)
      for (std::int64_t j = 0; j < 8; ++j) map[static_cast<std::size_t>((c * 4 + i) * 8 + j)] = T(map_value(c, i, j));
  const T row1 = T(-0.25);  // y_pix = fma(0.75, 2, −0.5) = 1, the centre of row 1
  for (const auto& h : huge_cases) {
    if (!(std::is_same_v<T, float> ? h.in_float : h.in_double)) continue;
    const std::vector<T> grid = {T(h.g), row1};
    const std::pair<sampling_padding, expected_sample> rules[] = {
        {sampling_padding::zeros(), h.zeros},
        {sampling_padding::border(), h.border},
        {sampling_padding::reflection(), h.reflection},
        {sampling_padding::wrap_x(), h.wrap},
        {sampling_padding::wrap_x(edge_rule::border), h.wrap}};
    for (const auto& [padding, e] : rules)
      for (const auto mode : {interpolation::bilinear, interpolation::nearest})
        for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
          INFO("g = " << h.g << ", padding x " << to_string(padding.x) << " y " << to_string(padding.y)
                      << (mode == interpolation::nearest ? ", nearest " : ", bilinear ") << layout_name(layout));
          const std::vector<T> input = layout == channel_layout::channels_first ? map : to_channels_last(map, 1, 3, 32);
          std::vector<T> out(3, T(-1));
          grid_sample<T>(input, shape, grid, 1, 1, out, {mode, padding, false, layout});
          for (std::int64_t c = 0; c < 3; ++c) {
            double expected = 0;
            if (e.a >= 0 && e.b < 0) expected = map_value(c, 1, e.a);
            // Half-way between a and b: bilinear takes the mean, nearest
            // rounds half to even (3.5 → 4).
            if (e.b >= 0)
              expected = mode == interpolation::nearest ? map_value(c, 1, e.b)
                                                        : 0.5 * (map_value(c, 1, e.a) + map_value(c, 1, e.b));
            CHECK(static_cast<double>(out[static_cast<std::size_t>(c)]) == expected);
          }
        }
  }
  // Non-finite rows: NaN reads nothing; ±Inf reads nothing under zeros and the
  // edge row under border, also below a wrapped x.
  const T col2 = T(-0.375);  // x_pix = fma(0.625, 4, −0.5) = 2
  for (const auto mode : {interpolation::bilinear, interpolation::nearest}) {
    std::vector<T> out(3);
    for (const auto padding : {sampling_padding::zeros(), sampling_padding::border(), sampling_padding::reflection(),
                               sampling_padding::wrap_x()}) {
      grid_sample<T>(map, shape, std::vector<T>{col2, std::numeric_limits<T>::quiet_NaN()}, 1, 1, out, {mode, padding});
      CHECK(out == std::vector<T>(3, T(0)));
    }
    grid_sample<T>(map, shape, std::vector<T>{col2, std::numeric_limits<T>::infinity()}, 1, 1, out,
                   {mode, sampling_padding::wrap_x(edge_rule::border)});
    CHECK(static_cast<double>(out[1]) == map_value(1, 3, 2));
    grid_sample<T>(map, shape, std::vector<T>{col2, -std::numeric_limits<T>::infinity()}, 1, 1, out,
                   {mode, sampling_padding::border()});
    CHECK(static_cast<double>(out[2]) == map_value(2, 0, 2));
    grid_sample<T>(map, shape, std::vector<T>{col2, std::numeric_limits<T>::infinity()}, 1, 1, out,
                   {mode, sampling_padding::wrap_x()});
    CHECK(out == std::vector<T>(3, T(0)));
  }
}

TEST_CASE("grid_sample indexes maps beyond 2^31 elements with 64-bit offsets", "[grid_sample][large]") {
  // A 2 × 2^31 single-channel float map (16 GiB of address space, only the
  // touched pages are ever backed).
  const std::int64_t width = std::int64_t{1} << 31, height = 2;
  const auto bytes = static_cast<std::size_t>(width * height) * sizeof(float);
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  REQUIRE(memory != MAP_FAILED);
  auto* data = static_cast<float*>(memory);
  // x_pix = fma(2 − 2^−22, 2^30, −0.5) rounds to 2^31 − 256; row 1.
  const std::int64_t target = 1 * width + (width - 256);
  data[target] = 42.0f;
  data[target - width] = 7.0f;  // the same column in row 0, not to be read
  const std::vector<float> grid = {1.0f - 0x1p-22f, 0.5f};
  const std::span<const float> input(data, static_cast<std::size_t>(width * height));
  for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last})
    for (const auto mode : {interpolation::bilinear, interpolation::nearest}) {
      std::vector<float> out(1, -1.0f);
      grid_sample<float>(input, {1, 1, height, width}, grid, 1, 1, out,
                         {mode, sampling_padding::zeros(), false, layout});
      CHECK(out[0] == 42.0f);
    }
  munmap(memory, bytes);
}

TEMPLATE_TEST_CASE("grid_sample is bit-identical at 1 and 2 threads", "[grid_sample][threads]", float, double) {
  using T = TestType;
  const auto& r = sampler_oracle<T>("sampling_grid_sample.py", oracle_seed);
  const auto c = case_shape(r, "4");
  const auto input = oracle_values<T>(r, "4.input");
  const auto grid = oracle_values<T>(r, "4.grid");
  thread_pool one(1), two(2);
  for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last})
    for (const auto padding : {sampling_padding::zeros(), sampling_padding::wrap_x()}) {
      const grid_sample_options options{interpolation::bilinear, padding, false, layout};
      const auto a = run_grid_sample(input, c, grid, options, one);
      const auto b = run_grid_sample(input, c, grid, options, two);
      CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
    }
}

TEST_CASE("grid_sample rejects inconsistent shapes and paddings", "[grid_sample][errors]") {
  const feature_map_shape shape{1, 2, 3, 4};
  std::vector<float> input(24, 1.0f), grid(5 * 2, 0.0f), out(2 * 5, -1.0f);
  CHECK_NOTHROW(grid_sample<float>(input, shape, grid, 1, 5, out));
  std::fill(out.begin(), out.end(), -1.0f);
  CHECK_THROWS_AS(grid_sample<float>(std::span(input).first(23), shape, grid, 1, 5, out), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, shape, std::span(grid).first(9), 1, 5, out), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, shape, grid, 1, 5, std::span(out).first(9)), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, shape, grid, -1, -5, out), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, {1, 2, 3, -4}, grid, 1, 5, out), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, {std::int64_t{1} << 62, 4, 3, 4}, grid, 1, 5, out), std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, shape, grid, 1, 5, out,
                                     {interpolation::bilinear, {edge_rule::wrap, edge_rule::reflection}}),
                  std::invalid_argument);
  CHECK_THROWS_AS(grid_sample<float>(input, shape, grid, 1, 5, out,
                                     {interpolation::bilinear, {edge_rule::border, edge_rule::zeros}}),
                  std::invalid_argument);
  CHECK(out == std::vector<float>(10, -1.0f));  // untouched by the failed calls
  // Empty maps sample as zeros; empty grids and batches write nothing.
  std::vector<float> none;
  grid_sample<float>(none, {1, 2, 0, 4}, grid, 1, 5, out);
  CHECK(out == std::vector<float>(10, 0.0f));
  CHECK_NOTHROW(grid_sample<float>(input, shape, none, 0, 5, none));
  CHECK_NOTHROW(grid_sample<float>(none, {0, 2, 3, 4}, none, 1, 5, none));
}

TEMPLATE_TEST_CASE("grid_sample: a grid entirely hostile reads nothing under zeros padding", "[grid_sample][hostile]",
                   float, double) {
  using T = TestType;
  const feature_map_shape shape{2, 5, 6, 10};
  const std::vector<T> map(static_cast<std::size_t>(shape.elements("test")), T(1));
  for (const T bad :
       {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(), -std::numeric_limits<T>::infinity(),
        std::numeric_limits<T>::max(), std::numeric_limits<T>::lowest(), T(-1.5), T(1.5)})
    for (const auto mode : {interpolation::bilinear, interpolation::nearest})
      for (const auto layout : {channel_layout::channels_first, channel_layout::channels_last}) {
        INFO("every grid value " << bad << (mode == interpolation::nearest ? ", nearest " : ", bilinear ")
                                 << layout_name(layout));
        const std::vector<T> grid(static_cast<std::size_t>(2 * 33 * 17 * 2), bad);
        std::vector<T> out(static_cast<std::size_t>(2 * 5 * 33 * 17), T(-1));
        grid_sample<T>(map, shape, grid, 33, 17, out, {mode, sampling_padding::zeros(), false, layout});
        CHECK(out == std::vector<T>(out.size(), T(0)));
      }
}
