// viz/canvas.hpp: pixels, clipping, blending, stacking, PNG round trip.
#include <catch2/catch.hpp>

#include <array>
#include <filesystem>
#include <random>
#include <vector>

#include "io/io_test_support.hpp"
#include "sphereocc/io/png.hpp"
#include "sphereocc/viz/canvas.hpp"
#include "support.hpp"

namespace viz = sphereocc::viz;
using sphereocc::rgb8;
using sphereocc::test::require_invalid;

namespace {
constexpr rgb8 red{255, 0, 0}, blue{0, 0, 255}, black{0, 0, 0};

viz::canvas random_canvas(std::int64_t w, std::int64_t h, unsigned seed) {
  std::mt19937 rng(seed);
  viz::canvas c(w, h);
  for (std::int64_t y = 0; y < h; ++y)
    for (std::int64_t x = 0; x < w; ++x)
      c.set(x, y,
            {static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng()), static_cast<std::uint8_t>(rng())});
  return c;
}
}  // namespace

TEST_CASE("a canvas is filled, row-major RGB, and its image is io's") {
  viz::canvas c(3, 2, {1, 2, 3});
  c.set(2, 1, red);
  const auto& im = c.image();
  CHECK(im.width == 3);
  CHECK(im.height == 2);
  CHECK(im.channels == 3);
  REQUIRE(im.pixels.size() == 18);
  CHECK(im.pixels[0] == 1);
  CHECK(im.pixels[2] == 3);
  CHECK(im.pixels[(1 * 3 + 2) * 3] == 255);  // (x 2, y 1)
  CHECK(c.at(2, 1) == red);
  CHECK(c.at(0, 1) == rgb8{1, 2, 3});
}

TEST_CASE("drawing outside the canvas is clipped; reading outside throws") {
  viz::canvas c(4, 4, black);
  c.set(-1, 0, red);
  c.set(4, 0, red);
  c.set(0, 4, red);
  c.fill_rect(-10, -10, 12, 11, red);  // covers x ∈ [0, 2), y ∈ [0, 1)
  c.fill_rect(3, 3, 100, 100, blue);
  c.fill_rect(0, 0, -3, 5, blue);  // negative size: nothing
  int reds = 0;
  for (std::int64_t y = 0; y < 4; ++y)
    for (std::int64_t x = 0; x < 4; ++x) reds += c.at(x, y) == red;
  CHECK(reds == 2);
  CHECK(c.at(0, 0) == red);
  CHECK(c.at(1, 0) == red);
  CHECK(c.at(3, 3) == blue);
  CHECK_THROWS_AS(c.at(4, 0), std::out_of_range);
  CHECK_THROWS_AS(c.at(0, -1), std::out_of_range);
}

TEST_CASE("draw copies a canvas, clipped on every side") {
  const auto src = random_canvas(5, 4, 9);
  for (const auto& [x, y] : {std::pair{-2, -1}, std::pair{3, 2}, std::pair{-6, 0}, std::pair{0, 7}, std::pair{1, 1}}) {
    viz::canvas c(6, 6, black);
    c.draw(src, x, y);
    INFO("offset (" << x << ", " << y << ")");
    for (std::int64_t py = 0; py < 6; ++py)
      for (std::int64_t px = 0; px < 6; ++px) {
        const bool inside = px - x >= 0 && px - x < 5 && py - y >= 0 && py - y < 4;
        CHECK(c.at(px, py) == (inside ? src.at(px - x, py - y) : black));
      }
  }
}

TEST_CASE("blend mixes linearly with alpha clamped; NaN alpha leaves the pixel") {
  viz::canvas c(1, 1, {100, 0, 200});
  c.blend(0, 0, {200, 255, 0}, 0.25);
  CHECK(c.at(0, 0) == rgb8{125, 64, 150});  // 0.75·old + 0.25·new, rounded
  c.blend(0, 0, red, std::numeric_limits<double>::quiet_NaN());
  CHECK(c.at(0, 0) == rgb8{125, 64, 150});
  c.blend(0, 0, red, 7.0);
  CHECK(c.at(0, 0) == red);
  c.blend(0, 0, blue, -1.0);
  CHECK(c.at(0, 0) == red);
}

TEST_CASE("degenerate canvases are rejected with a clear message") {
  require_invalid([] { viz::canvas(0, 5); }, "size 0 x 5");
  require_invalid([] { viz::canvas(5, -1); }, "size 5 x -1");
  require_invalid([] { viz::canvas(viz::max_canvas_dimension + 1, 1); }, "is not in [1, 32768]");
  require_invalid([] { viz::canvas(sphereocc::io::image{}); }, "cannot hold");
  require_invalid([] { viz::canvas(sphereocc::io::image{2, 2, 3, std::vector<std::uint8_t>(11)}); }, "cannot hold");
  require_invalid([] { viz::canvas(sphereocc::io::image{1, 1, 5, std::vector<std::uint8_t>(5)}); }, "cannot hold");
}

TEST_CASE("a canvas from an io::image: grey replicated, alpha dropped") {
  const viz::canvas grey(sphereocc::io::image{2, 1, 2, {10, 99, 20, 99}});
  CHECK(grey.at(0, 0) == rgb8{10, 10, 10});
  CHECK(grey.at(1, 0) == rgb8{20, 20, 20});
  const viz::canvas rgba(sphereocc::io::image{1, 1, 4, {1, 2, 3, 4}});
  CHECK(rgba.at(0, 0) == rgb8{1, 2, 3});
  const viz::canvas rgb(sphereocc::io::image{2, 1, 3, {1, 2, 3, 4, 5, 6}});
  CHECK(rgb.at(1, 0) == rgb8{4, 5, 6});
  CHECK(rgb.image().pixels == std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6});
}

TEST_CASE("stack places parts with the gap between them, centred or at the start across") {
  const auto a = random_canvas(5, 3, 1), b = random_canvas(2, 8, 2), c = random_canvas(4, 4, 3);
  const std::array parts{a, b, c};
  const auto h = viz::stack(parts, viz::axis::horizontal, 3, viz::alignment::centre, black);
  CHECK(h.width() == 5 + 2 + 4 + 2 * 3);
  CHECK(h.height() == 8);
  CHECK(sphereocc::test::contains_at(h, a, 0, (8 - 3) / 2));
  CHECK(sphereocc::test::contains_at(h, b, 8, 0));
  CHECK(sphereocc::test::contains_at(h, c, 13, 2));
  CHECK(h.at(5, 0) == black);  // the gap
  CHECK(h.at(7, 0) == black);

  const auto v = viz::stack(parts, viz::axis::vertical, 0, viz::alignment::centre, black);
  CHECK(v.width() == 5);
  CHECK(v.height() == 3 + 8 + 4);
  CHECK(sphereocc::test::contains_at(v, a, 0, 0));
  CHECK(sphereocc::test::contains_at(v, b, 1, 3));
  CHECK(sphereocc::test::contains_at(v, c, 0, 11));

  // Aligned at the start: top edges (horizontal), left edges (vertical).
  const auto ht = viz::hstack(parts, 3, viz::alignment::start);
  CHECK(sphereocc::test::contains_at(ht, a, 0, 0));
  CHECK(sphereocc::test::contains_at(ht, c, 13, 0));
  CHECK(ht.at(0, 7) == viz::colours::background);
  const auto vt = viz::vstack(parts, 1, viz::alignment::start);
  CHECK(sphereocc::test::contains_at(vt, b, 0, 4));
  CHECK(vt.at(4, 4) == viz::colours::background);

  const auto p = viz::pad(a, 2, blue);
  CHECK(p.width() == 9);
  CHECK(p.height() == 7);
  CHECK(sphereocc::test::contains_at(p, a, 2, 2));
  CHECK(p.at(0, 0) == blue);
  CHECK(p.at(8, 6) == blue);

  require_invalid([] { viz::hstack({}); }, "no canvases");
  require_invalid([&] { viz::vstack(parts, -1); }, "negative gap");
  require_invalid([&] { viz::pad(a, -1); }, "negative margin");
  const std::vector<viz::canvas> wide(3, viz::canvas(viz::max_canvas_dimension / 2, 1));
  require_invalid([&] { viz::hstack(wide); }, "exceeds");
}

TEST_CASE("write_png goes through io's writer and reads back identically") {
  sphereocc::test::scratch_dir dir;
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{37, 5}, std::pair{64, 48}}) {
    const auto c = random_canvas(w, h, static_cast<unsigned>(w * 100 + h));
    const auto path = dir / (std::to_string(w) + "x" + std::to_string(h) + ".png");
    viz::write_png(path, c);
    const auto back = sphereocc::io::read_png(path);
    CHECK(back.width == static_cast<std::size_t>(w));
    CHECK(back.height == static_cast<std::size_t>(h));
    CHECK(back.channels == 3);
    CHECK(back.pixels == c.image().pixels);
    CHECK(sphereocc::io::encode_png(c.image()) == sphereocc::test::file_bytes(path));
  }
}
