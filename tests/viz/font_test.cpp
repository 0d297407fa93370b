// viz/font.hpp: text lands inside its measured box, glyph by glyph.
#include <catch2/catch.hpp>

#include <set>
#include <string>
#include <vector>

#include "sphereocc/viz/font.hpp"
#include "support.hpp"

namespace viz = sphereocc::viz;
using sphereocc::rgb8;
using sphereocc::test::box_of;
using sphereocc::test::require_invalid;

namespace {
constexpr rgb8 ground{0, 0, 0}, ink{255, 255, 255};

// The ink of one character drawn alone at scale 1, as 8 rows of 5 bits read
// back from the canvas (not from the font table).
std::vector<int> ink_of(char ch) {
  viz::canvas c(5, 8, ground);
  viz::draw_text(c, 0, 0, std::string(1, ch), ink);
  std::vector<int> rows(8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 5; ++x) rows[y] = rows[y] << 1 | (c.at(x, y) == ink);
  return rows;
}
}  // namespace

TEST_CASE("measure_text gives (6n - 1)s x 8s") {
  CHECK(viz::measure_text("") == viz::text_size{0, 8});
  CHECK(viz::measure_text("A") == viz::text_size{5, 8});
  CHECK(viz::measure_text("ground truth") == viz::text_size{71, 8});
  CHECK(viz::measure_text("ab", 3) == viz::text_size{33, 24});
  require_invalid([] { viz::measure_text("a", 0); }, "scale 0");
  require_invalid([] { viz::measure_text("a", 65); }, "scale 65");
}

TEST_CASE("text renders inside its box, and fills it where the glyphs reach the edges") {
  // Every string from fixed seeds: printable ASCII at scales 1..3, drawn at
  // an offset on a larger canvas; the ink must stay inside the measured box.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    std::string text(1 + rng() % 12, ' ');
    for (auto& ch : text) ch = static_cast<char>(33 + rng() % 94);
    const std::int64_t s = 1 + trial % 3, x = 3 + trial % 5, y = 2 + trial % 4;
    INFO("text \"" << text << "\" scale " << s);
    const auto size = viz::measure_text(text, s);
    viz::canvas c(size.width + 20, size.height + 20, ground);
    viz::draw_text(c, x, y, text, ink, s);
    const auto b = box_of(c, ground);
    CHECK(b.x0 >= x);
    CHECK(b.y0 >= y);
    CHECK(b.x1 <= x + size.width);
    CHECK(b.y1 <= y + size.height);
  }
  // "|" starts on the top row, "g" ends on the descender row and in the last
  // column: the box is tight.
  viz::canvas c(40, 30, ground);
  viz::draw_text(c, 4, 6, "M|g", ink, 2);
  const auto b = box_of(c, ground);
  CHECK(b.x0 == 4);
  CHECK(b.y0 == 6);
  CHECK(b.x1 == 4 + viz::measure_text("M|g", 2).width);
  CHECK(b.y1 == 6 + 16);
}

TEST_CASE("every printable glyph is drawn, distinct from the others; space is blank") {
  std::set<std::vector<int>> seen;
  for (char ch = 33; ch < 127; ++ch) {
    INFO("character '" << ch << "'");
    const auto rows = ink_of(ch);
    CHECK(rows != std::vector<int>(8, 0));
    CHECK(seen.insert(rows).second);
  }
  CHECK(ink_of(' ') == std::vector<int>(8, 0));
  // Spot checks against the glyphs as drawn by hand: 'T' is a bar and a stem.
  CHECK(ink_of('T') == std::vector<int>{0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0});
  CHECK(ink_of('L') == std::vector<int>{0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111, 0});
  // Descenders use the eighth row.
  CHECK(ink_of('p')[7] == 0b10000);
  CHECK(ink_of('y')[7] == 0b01110);
}

TEST_CASE("bytes outside printable ASCII are drawn as '?'") {
  const auto question = ink_of('?');
  for (const char ch : {'\n', '\t', '\x7f', '\xc3', '\0'}) CHECK(ink_of(ch) == question);
}

TEST_CASE("scale s draws each font pixel as an s x s block") {
  viz::canvas one(5, 8, ground), three(15, 24, ground);
  viz::draw_text(one, 0, 0, "R", ink, 1);
  viz::draw_text(three, 0, 0, "R", ink, 3);
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 15; ++x) CHECK(three.at(x, y) == one.at(x / 3, y / 3));
}

TEST_CASE("text_canvas and titled lay text out with the documented sizes") {
  const auto t = viz::text_canvas("abc", ink, 2, 3, ground);
  CHECK(t.width() == 34 + 6);
  CHECK(t.height() == 16 + 6);
  CHECK(box_of(t, ground).x0 == 3);
  CHECK(viz::text_canvas("").width() == 1);
  require_invalid([] { viz::text_canvas("a", sphereocc::viz::colours::text, 1, -1); }, "negative padding");

  const viz::canvas panel(100, 10, {9, 9, 9});
  const auto titled = viz::titled(panel, "prediction");
  CHECK(titled.width() == 100);
  CHECK(titled.height() == 8 + 4 + 10);
  CHECK(sphereocc::test::contains_at(titled, panel, 0, 12));
  CHECK(sphereocc::test::contains_at(titled, viz::text_canvas("prediction"), (100 - 59) / 2, 0));
}
