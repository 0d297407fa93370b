#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "sampling/support.hpp"
#include "sphereocc/sampling/deformable_attention.hpp"

using namespace sphereocc;
using namespace sphereocc::test;

namespace {

constexpr int oracle_seed = 11;

template <class T>
struct msda_case {
  deformable_attention_shape shape;
  std::vector<attention_level> levels;
  std::vector<T> value, loc, attn;
};

template <class T>
msda_case<T> load_case(const oracle_result& r, const std::string& name) {
  msda_case<T> c;
  const auto& v = array_of(r, name + ".value").shape;
  const auto& loc = array_of(r, name + ".loc").shape;
  c.shape = {v[0], loc[1], v[2], v[3], loc[4], v[1]};
  const auto shapes = oracle_values<std::int64_t>(r, name + ".shapes");
  const auto start = oracle_values<std::int64_t>(r, name + ".start");
  for (std::size_t l = 0; l < start.size(); ++l) c.levels.push_back({shapes[2 * l], shapes[2 * l + 1], start[l]});
  c.value = oracle_values<T>(r, name + ".value");
  c.loc = oracle_values<T>(r, name + ".loc");
  c.attn = oracle_values<T>(r, name + ".attn");
  return c;
}

template <class T>
std::vector<T> run(const msda_case<T>& c, sampling_padding padding, thread_pool& pool = default_pool()) {
  const auto& s = c.shape;
  std::vector<T> out(static_cast<std::size_t>(s.batch * s.queries * s.heads * s.head_dim), T(-12345));
  multi_scale_deformable_attention<T>(c.value, c.levels, c.loc, c.attn, out, s, padding, pool);
  return out;
}

std::int64_t case_count(const oracle_result& r) { return oracle_values<std::int64_t>(r, "cases")[0]; }

}  // namespace

TEMPLATE_TEST_CASE("deformable attention matches mmcv's PyTorch algorithm and the tiled wrap reference", "[msda]",
                   float, double) {
  using T = TestType;
  INFO("oracle seed " << oracle_seed << ", dtype " << dtype_flag<T>());
  const auto& r = sampler_oracle<T>("sampling_msda.py", oracle_seed);
  double worst = 0, worst_wrap = 0;
  for (std::int64_t i = 0; i < case_count(r); ++i) {
    const std::string name = std::to_string(i);
    const auto c = load_case<T>(r, name);
    INFO("case " << name << ": heads " << c.shape.heads << ", dim " << c.shape.head_dim << ", points " << c.shape.points
                 << ", levels " << c.levels.size());
    {
      INFO("zeros padding vs mmcv");
      worst = std::max(worst, check_against(run(c, sampling_padding::zeros()), oracle_values<double>(r, name + ".out"),
                                            oracle_values<double>(r, name + ".mag")));
    }
    INFO("wrap_x vs the five times tiled maps");
    std::int64_t widest = 0;
    for (const auto& l : c.levels) widest = std::max(widest, l.width);
    const auto mag = with_tiling_shift<T>(oracle_values<double>(r, name + ".wrapmag"), c.value, widest);
    worst_wrap = std::max(
        worst_wrap, check_against(run(c, sampling_padding::wrap_x()), oracle_values<double>(r, name + ".wrap"), mag));
  }
  WARN("deformable attention vs mmcv algorithm, " << dtype_flag<T>() << ": max |err| / magnitude = " << worst);
  WARN("deformable attention wrap_x vs tiled reference, " << dtype_flag<T>() << ": max error = " << worst_wrap);
}

TEMPLATE_TEST_CASE("deformable attention is bit-identical at 1 and 2 threads", "[msda][threads]", float, double) {
  using T = TestType;
  const auto& r = sampler_oracle<T>("sampling_msda.py", oracle_seed);
  thread_pool one(1), two(2);
  for (const char* name : {"0", "3"}) {
    const auto c = load_case<T>(r, name);
    for (const auto padding : {sampling_padding::zeros(), sampling_padding::wrap_x()}) {
      const auto a = run(c, padding, one), b = run(c, padding, two);
      CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
    }
  }
}

TEMPLATE_TEST_CASE("deformable attention: non-finite locations and weights", "[msda][edge]", float, double) {
  using T = TestType;
  constexpr T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  // One 2 × 4 map, one head of width 3 (the runtime-width path) and of width
  // 8 (a register tile), value = 10 · row + column + 1 + 100 · channel.
  for (const std::int64_t dim : {3, 8}) {
    INFO("head_dim " << dim);
    const std::vector<attention_level> levels = {{2, 4, 0}};
    std::vector<T> value(static_cast<std::size_t>(8 * dim));
    for (std::int64_t y = 0; y < 2; ++y)
      for (std::int64_t x = 0; x < 4; ++x)
        for (std::int64_t c = 0; c < dim; ++c)
          value[static_cast<std::size_t>((y * 4 + x) * dim + c)] = T(10 * y + x + 1 + 100 * c);
    const deformable_attention_shape shape{1, 1, 1, dim, 2, 8};
    const auto attend = [&](std::vector<T> loc, std::vector<T> attn, sampling_padding padding) {
      std::vector<T> out(static_cast<std::size_t>(dim));
      multi_scale_deformable_attention<T>(value, levels, loc, attn, out, shape, padding);
      return out;
    };
    // The centre of pixel (row 1, column 2) is s = ((2 + 0.5) / 4, (1 + 0.5) / 2).
    const T cx = T(0.625), cy = T(0.75);
    for (const T bad : {nan, inf, -inf, T(3e38), T(-3e38), T(0x1p31)})
      for (const auto padding : {sampling_padding::zeros(), sampling_padding::wrap_x()}) {
        INFO("bad coordinate " << bad << ", wrap " << (padding.x == edge_rule::wrap));
        // Point 0 at a pixel centre with weight 1, point 1 at the bad
        // coordinate: it contributes nothing (wrap: huge finite x reduces
        // exactly, so only y is made bad there).
        const auto out = attend({cx, cy, cx, bad}, {T(1), T(0.5)}, padding);
        for (std::int64_t c = 0; c < dim; ++c) CHECK(out[static_cast<std::size_t>(c)] == T(13 + 100 * c));
        if (padding.x == edge_rule::zeros) {
          const auto out_x = attend({cx, cy, bad, cy}, {T(1), T(0.5)}, padding);
          for (std::int64_t c = 0; c < dim; ++c) CHECK(out_x[static_cast<std::size_t>(c)] == T(13 + 100 * c));
        }
      }
    // A NaN weight on a sample outside the map is never multiplied (the CUDA
    // kernel's rule); on a sample inside it makes the output NaN.
    const auto outside = attend({cx, cy, T(1.5), cy}, {T(1), nan}, sampling_padding::zeros());
    CHECK(outside[0] == T(13));
    const auto inside = attend({cx, cy, cx, cy}, {T(1), nan}, sampling_padding::zeros());
    CHECK(std::isnan(inside[0]));
    // Wrap: s_x = 1 + 0.625 is the same pixel centre one period to the right.
    const auto wrapped = attend({cx + 1, cy, cx - 1, cy}, {T(1), T(1)}, sampling_padding::wrap_x());
    CHECK(wrapped[0] == T(26));
    // Several periods away (beyond the fast path's one-period fold).
    const auto far = attend({cx + 3, cy, cx - 5, cy}, {T(1), T(1)}, sampling_padding::wrap_x());
    CHECK(far[0] == T(26));
    // s_x = 2^30: float rounds x_pix to 2^32, column 0; double keeps
    // x_pix = 2^32 − 0.5, half-way between column 3 and (wrapping) column 0.
    const auto huge = attend({T(0x1p30), cy, cx, T(2)}, {T(1), T(1)}, sampling_padding::wrap_x());
    for (std::int64_t c = 0; c < dim; ++c)
      CHECK(huge[static_cast<std::size_t>(c)] == (std::is_same_v<T, float> ? T(11 + 100 * c) : T(12.5 + 100 * c)));
  }
}

TEST_CASE("deformable attention rejects inconsistent shapes and levels", "[msda][errors]") {
  const deformable_attention_shape shape{1, 2, 1, 4, 1, 6};
  std::vector<float> value(24, 1.0f), loc(2 * 2, 0.5f), attn(2, 1.0f), out(8, -1.0f);
  const std::vector<attention_level> levels = {{2, 3, 0}};
  CHECK_NOTHROW(multi_scale_deformable_attention<float>(value, levels, loc, attn, out, shape));
  std::fill(out.begin(), out.end(), -1.0f);
  using levels_t = std::vector<attention_level>;
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels_t{{2, 3, 1}}, loc, attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels_t{{2, 3, -1}}, loc, attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels_t{{-2, -3, 0}}, loc, attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(
                      value, levels_t{{2, 3, std::numeric_limits<std::int64_t>::max()}}, loc, attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(std::span(value).first(23), levels, loc, attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels, std::span(loc).first(3), attn, out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels, loc, std::span(attn).first(1), out, shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(multi_scale_deformable_attention<float>(value, levels, loc, attn, std::span(out).first(7), shape),
                  std::invalid_argument);
  CHECK_THROWS_AS(
      multi_scale_deformable_attention<float>(value, levels, loc, attn, out, shape, {edge_rule::wrap, edge_rule::wrap}),
      std::invalid_argument);
  CHECK(out == std::vector<float>(8, -1.0f));
  // No levels, or an empty level: the queries attend to nothing.
  std::vector<float> none;
  multi_scale_deformable_attention<float>(value, levels_t{}, none, none, out, shape);
  CHECK(out == std::vector<float>(8, 0.0f));
  std::fill(out.begin(), out.end(), -1.0f);
  multi_scale_deformable_attention<float>(value, levels_t{{0, 3, 6}}, loc, attn, out, shape);
  CHECK(out == std::vector<float>(8, 0.0f));
}

TEMPLATE_TEST_CASE("deformable attention: every location hostile reads nothing", "[msda][hostile]", float, double) {
  using T = TestType;
  const std::vector<attention_level> levels = {{8, 12, 0}, {4, 6, 96}};
  const deformable_attention_shape shape{1, 300, 2, 8, 4, 96 + 24};
  const auto samples = static_cast<std::size_t>(300 * 2 * 2 * 4);
  const std::vector<T> value(static_cast<std::size_t>(shape.value_rows * 2 * 8), T(1));
  const std::vector<T> weights(samples, T(1));
  for (const T bad :
       {std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity(), -std::numeric_limits<T>::infinity(),
        std::numeric_limits<T>::max(), std::numeric_limits<T>::lowest(), T(-1.5), T(2.5)}) {
    INFO("every coordinate " << bad);
    const std::vector<T> locations(2 * samples, bad);
    std::vector<T> out(static_cast<std::size_t>(300 * 2 * 8), T(-1));
    multi_scale_deformable_attention<T>(value, levels, locations, weights, out, shape);
    CHECK(out == std::vector<T>(out.size(), T(0)));
  }
}
