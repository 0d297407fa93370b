// viz/palette.hpp: class colours, legend, colour map and colour bar.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "sphereocc/taxonomy/semantic_hierarchy.hpp"
#include "sphereocc/viz/palette.hpp"
#include "support.hpp"

namespace viz = sphereocc::viz;
using sphereocc::rgb8;
using sphereocc::test::require_invalid;

TEST_CASE("label colours are the paper's; 0 and 255 have their own") {
  for (const auto& c : sphereocc::unified_classes) CHECK(viz::label_colour(c.id) == c.colour);
  CHECK(viz::label_colour(2) == rgb8{255, 167, 38});  // Vehicle, \definecolor{nvehicle}
  CHECK(viz::label_colour(0) == viz::colours::empty);
  CHECK(viz::label_colour(255) == viz::colours::ignore);
  CHECK(viz::label_name(6) == "Pole & Barrier");
  CHECK(viz::label_name(0) == "empty");
  for (const int bad : {10, 100, 254, -1, 256}) {
    require_invalid([bad] { viz::label_colour(bad); }, "label " + std::to_string(bad) + " is not");
    CHECK_FALSE(viz::is_known_label(bad));
  }
}

TEST_CASE("the class legend lists exactly the labels asked, in order, swatch and name per row") {
  const std::vector<std::vector<int>> cases{{1}, {7, 2, 9}, {0, 4, 255}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
  for (const auto& labels : cases) {
    for (const std::int64_t s : {1, 2}) {
      const auto l = viz::class_legend(labels, s);
      const auto n = static_cast<std::int64_t>(labels.size());
      INFO(n << " labels, scale " << s);
      REQUIRE(l.height() == (11 * n - 3) * s);
      std::int64_t longest = 0;
      for (const int id : labels) longest = std::max(longest, viz::measure_text(viz::label_name(id), s).width);
      CHECK(l.width() == 11 * s + longest);
      for (std::int64_t r = 0; r < n; ++r) {
        const int id = labels[static_cast<std::size_t>(r)];
        const std::int64_t top = r * 11 * s;
        // The swatch: a 7s square of the label's colour, background around it.
        for (std::int64_t y = top; y < top + 7 * s; ++y)
          for (std::int64_t x = 0; x < 7 * s; ++x) CHECK(l.at(x, y) == viz::label_colour(id));
        CHECK(l.at(7 * s, top) == viz::colours::background);
        // The name, exactly as text_canvas draws it.
        const auto name = viz::text_canvas(viz::label_name(id), viz::colours::text, s);
        CHECK(sphereocc::test::contains_at(l, name, 11 * s, top));
        // Between rows only background.
        if (r + 1 < n)
          for (std::int64_t x = 0; x < l.width(); ++x) CHECK(l.at(x, top + 9 * s) == viz::colours::background);
      }
      // Exactly the swatch colours asked appear in the swatch column.
      std::vector<int> found;
      for (std::int64_t y = 0; y < l.height(); y += 11 * s) {
        for (const int id : labels)
          if (l.at(0, y) == viz::label_colour(id)) {
            found.push_back(id);
            break;
          }
      }
      CHECK(found == labels);
    }
  }
  require_invalid([] { viz::class_legend({}); }, "no labels");
  require_invalid([] { viz::legend({}); }, "no entries");
  const std::vector<int> bad{3, 12};
  require_invalid([&] { viz::class_legend(bad); }, "label 12");
  // Entries of any colour and name.
  const std::vector<viz::legend_entry> entries{{{1, 2, 3}, "one"}, {{4, 5, 6}, "two"}};
  const auto l = viz::legend(entries, 1);
  CHECK(l.at(0, 0) == rgb8{1, 2, 3});
  CHECK(l.at(6, 17) == rgb8{4, 5, 6});
  CHECK(sphereocc::test::contains_at(l, viz::text_canvas("two"), 11, 11));
}

TEST_CASE("scale_colour darkens by a clamped factor") {
  CHECK(viz::scale_colour({200, 101, 3}, 0.5) == rgb8{100, 51, 2});  // rounded half away from zero
  CHECK(viz::scale_colour({200, 101, 3}, 2.0) == rgb8{200, 101, 3});
  CHECK(viz::scale_colour({200, 101, 3}, -1.0) == rgb8{0, 0, 0});
  CHECK(viz::scale_colour({200, 101, 3}, std::nan("")) == rgb8{0, 0, 0});
}

TEST_CASE("the colour map runs through its anchors, clamps, and marks NaN") {
  CHECK(viz::colour_map(0.0) == rgb8{68, 1, 84});
  CHECK(viz::colour_map(1.0) == rgb8{253, 231, 37});
  CHECK(viz::colour_map(0.5) == rgb8{38, 130, 142});
  CHECK(viz::colour_map(1.0 / 16) == rgb8{70, 21, 102});  // halfway between the first two anchors, rounded
  CHECK(viz::colour_map(-3.0) == viz::colour_map(0.0));
  CHECK(viz::colour_map(2.0) == viz::colour_map(1.0));
  CHECK(viz::colour_map(std::numeric_limits<double>::infinity()) == viz::colour_map(1.0));
  CHECK(viz::colour_map(-std::numeric_limits<double>::infinity()) == viz::colour_map(0.0));
  CHECK(viz::colour_map(std::nan("")) == viz::colours::no_data);
  // Monotone in brightness (sum of channels) along the ramp.
  int previous = -1;
  for (int i = 0; i <= 64; ++i) {
    const rgb8 c = viz::colour_map(i / 64.0);
    const int sum = c.r + c.g + c.b;
    CHECK(sum >= previous);
    previous = sum;
  }
}

TEST_CASE("the colour bar has max on top, min at the bottom, and labels beside") {
  const auto bar = viz::colour_bar(50, 0.25, 1.5);
  CHECK(bar.height() == 50);
  CHECK(bar.width() == 12 + 4 + viz::measure_text("0.25").width);
  CHECK(bar.at(0, 0) == viz::colour_map(1 - 0.5 / 50));
  CHECK(bar.at(11, 49) == viz::colour_map(0.5 / 50));
  CHECK(sphereocc::test::contains_at(bar, viz::text_canvas("1.5"), 16, 0));
  CHECK(sphereocc::test::contains_at(bar, viz::text_canvas("0.25"), 16, 42));
  CHECK(viz::format_value(std::nan("")) == "nan");
  CHECK(viz::format_value(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(viz::format_value(123456.0) == "1.23e+05");
  require_invalid([] { viz::colour_bar(7, 0, 1); }, "below one text line");
}
