// The scan kernel of the occupancy accumulator: every compiled form of pass 1
// against the portable one and against a plain loop, and pass 2 against a
// plain histogram.
#include <catch2/catch.hpp>

#include <map>
#include <random>
#include <vector>

#include "sphereocc/metrics/detail/label_scan.hpp"

using namespace sphereocc::detail;

namespace {
struct frame {
  std::vector<std::uint8_t> gt, pred, mask_a, mask_b, cell;
};

// Mostly background with runs and sprinkles, masks with arbitrary nonzero
// bytes, a few invalid labels when asked.
frame random_frame(std::mt19937& rng, std::size_t n, std::uint8_t labels, std::uint8_t bg, bool invalid) {
  frame f;
  std::uniform_int_distribution<int> label(0, labels - 1), byte(0, 255), percent(0, 99), cell(0, 39);
  for (std::size_t v = 0; v < n; ++v) {
    const bool busy = (v / 97) % 3 == 0;
    auto pick = [&] {
      const int r = percent(rng);
      if (r < (busy ? 40 : 90)) return bg;
      if (r < 95) return static_cast<std::uint8_t>(label(rng));
      return static_cast<std::uint8_t>(r < 98 ? 255 : label(rng));
    };
    f.gt.push_back(pick());
    f.pred.push_back(pick());
    f.mask_a.push_back(percent(rng) < 70 ? static_cast<std::uint8_t>(1 + byte(rng) % 255) : 0);
    f.mask_b.push_back(percent(rng) < 50 ? 1 : 0);
    f.cell.push_back(static_cast<std::uint8_t>(cell(rng)));
  }
  if (invalid) f.pred[n / 2] = labels;  // the first label past the valid ones
  return f;
}

// The keys of pass 1, by definition.
std::vector<std::uint32_t> reference_keys(const label_scan& s, std::uint64_t& visible, bool& bad) {
  std::vector<std::uint32_t> keys;
  visible = 0;
  bad = false;
  const std::uint32_t side = s.num_labels + 1u;
  auto index = [&](std::uint8_t l) {
    if (l >= s.num_labels && l != 255) bad = true;
    return l == 255 ? s.num_labels : l;
  };
  for (std::size_t v = 0; v < s.size; ++v) {
    if ((s.mask_a && !s.mask_a[v]) || (s.mask_b && !s.mask_b[v])) continue;
    ++visible;
    if (s.gt[v] == s.background && s.pred[v] == s.background) continue;
    const std::uint32_t cell = s.cell ? s.cell[v] : 0;
    keys.push_back((cell * side + index(s.gt[v])) * side + index(s.pred[v]));
  }
  return keys;
}
}  // namespace

TEST_CASE("pass 1: every form packs the keys a plain loop computes", "[metrics][label_scan]") {
  const unsigned seed = 17;
  std::mt19937 rng(seed);
  for (const std::size_t n :
       {std::size_t{0}, std::size_t{63}, std::size_t{64}, std::size_t{1000}, std::size_t{64 * 700 + 37}}) {
    for (const auto& [labels, bg] : {std::pair<std::uint8_t, std::uint8_t>{10, 0}, {18, 17}}) {
      for (const bool invalid : {false, true}) {
        if (invalid && n < 2) continue;
        const frame f = random_frame(rng, n, labels, bg, invalid);
        for (int masks = 0; masks < 4; ++masks) {
          for (const bool cells : {false, true}) {
            INFO("seed " << seed << ", " << n << " voxels, " << int(labels) << " labels, masks " << masks
                         << (cells ? ", cells" : "") << (invalid ? ", an invalid label" : ""));
            label_scan s{f.gt.data(),
                         f.pred.data(),
                         masks & 1 ? f.mask_a.data() : nullptr,
                         masks & 2 ? f.mask_b.data() : nullptr,
                         cells ? f.cell.data() : nullptr,
                         nullptr,
                         nullptr,
                         n,
                         nullptr,
                         bg,
                         labels};
            std::uint64_t want_visible;
            bool want_bad;
            const auto want = reference_keys(s, want_visible, want_bad);
            std::vector<std::uint64_t> bits_portable(n / 64), bits_best(n / 64);
            std::vector<std::uint16_t> keys16(n + pack_slack), keys_best(n + pack_slack);
            std::vector<std::uint32_t> keys32(n + pack_slack);
            std::array<std::uint64_t, 64> lanes_portable{}, lanes_best{};

            s.lane_visible = lanes_portable.data();
            const packed_keys p = pack_keys_portable(s, keys16.data(), bits_portable.data());
            s.lane_visible = nullptr;
            const packed_keys p32 = pack_keys_portable(s, keys32.data(), bits_best.data());
            CHECK(p.count == want.size());
            CHECK(p.visible == want_visible);
            CHECK(p.invalid_label == want_bad);
            CHECK(p32.count == want.size());
            if (!want_bad) {
              CHECK(std::vector<std::uint32_t>(keys16.begin(), keys16.begin() + static_cast<std::ptrdiff_t>(p.count)) ==
                    want);
              CHECK(std::vector<std::uint32_t>(keys32.begin(), keys32.begin() + static_cast<std::ptrdiff_t>(p.count)) ==
                    want);
            }
            // Lane counts: visible voxels by position mod 64.
            std::array<std::uint64_t, 64> lanes{};
            for (std::size_t v = 0; v < n; ++v)
              lanes[v % 64] += (!s.mask_a || s.mask_a[v]) && (!s.mask_b || s.mask_b[v]);
            CHECK(lanes_portable == lanes);

            // The form this build dispatches to (AVX-512 where compiled).
            std::vector<std::uint8_t> g(n + pack_slack), pr(n + pack_slack), c(n + pack_slack);
            const auto scratch = [&] {
#if SPHEREOCC_LABEL_SCAN_AVX512
              return packed_bytes{g.data(), pr.data(), c.data()};
#else
              return 0;
#endif
            }();
            s.lane_visible = lanes_best.data();
            const packed_keys b = pack_keys(s, keys_best.data(), bits_best.data(), scratch);
            CHECK(b.count == p.count);
            CHECK(b.visible == p.visible);
            CHECK(b.invalid_label == p.invalid_label);
            CHECK(bits_best == bits_portable);
            CHECK(lanes_best == lanes);
            if (!want_bad)
              CHECK(std::equal(keys_best.begin(), keys_best.begin() + static_cast<std::ptrdiff_t>(b.count),
                               keys16.begin()));
          }
        }
      }
    }
  }
}

TEST_CASE("pass 1: the AVX-512 form's block shortcut for cells", "[metrics][label_scan]") {
  // Blocks whose cell bytes are block_cell + lane_cell give the same keys
  // with the shortcut as with the cell bytes.
  const unsigned seed = 23;
  std::mt19937 rng(seed);
  const std::size_t n = 64 * 50 + 10;
  frame f = random_frame(rng, n, 10, 0, false);
  std::vector<std::uint8_t> block_cell(n / 64);
  std::array<std::uint8_t, 64> lane_cell;
  for (std::size_t l = 0; l < 64; ++l) lane_cell[l] = static_cast<std::uint8_t>(l % 16 / 4);
  for (std::size_t b = 0; b < n / 64; ++b) {
    block_cell[b] = b % 7 == 3 ? mixed_block : static_cast<std::uint8_t>(4 * (b % 8));
    for (std::size_t l = 0; l < 64; ++l)
      if (block_cell[b] != mixed_block) f.cell[64 * b + l] = static_cast<std::uint8_t>(block_cell[b] + lane_cell[l]);
  }
  label_scan s{f.gt.data(),
               f.pred.data(),
               f.mask_a.data(),
               nullptr,
               f.cell.data(),
               block_cell.data(),
               lane_cell.data(),
               n,
               nullptr,
               0,
               10};
  std::uint64_t visible;
  bool bad;
  const auto want = reference_keys(s, visible, bad);
  std::vector<std::uint16_t> keys(n + pack_slack);
  std::vector<std::uint64_t> bits(n / 64);
  std::vector<std::uint8_t> g(n + pack_slack), pr(n + pack_slack), c(n + pack_slack);
#if SPHEREOCC_LABEL_SCAN_AVX512
  const packed_keys r = pack_keys(s, keys.data(), bits.data(), packed_bytes{g.data(), pr.data(), c.data()});
#else
  const packed_keys r = pack_keys(s, keys.data(), bits.data(), 0);
#endif
  INFO("seed " << seed);
  REQUIRE(r.count == want.size());
  CHECK(std::equal(want.begin(), want.end(), keys.begin()));
}

TEST_CASE("pass 2: the histogram of the keys", "[metrics][label_scan]") {
  const unsigned seed = 29;
  std::mt19937 rng(seed);
  for (const std::size_t n : {0u, 1u, 3u, 4u, 5u, 1001u}) {
    std::uniform_int_distribution<int> key(0, 99);
    std::vector<std::uint16_t> keys(n);
    std::vector<std::uint32_t> want(100, 0);
    for (auto& k : keys) {
      // Runs of one key, the case the copies are for.
      k = static_cast<std::uint16_t>(key(rng) < 50 ? 7 : key(rng));
      ++want[k];
    }
    std::vector<std::uint32_t> counts(table_copies * 100, 0);
    count_keys(keys.data(), n, 100, counts.data());
    std::vector<std::uint32_t> folded(100, 0);
    for (std::size_t c = 0; c < table_copies; ++c)
      for (std::size_t i = 0; i < 100; ++i) folded[i] += counts[c * 100 + i];
    INFO("seed " << seed << ", " << n << " keys");
    CHECK(folded == want);
  }
}

TEST_CASE("nonzero_bytes sets one bit per nonzero byte", "[metrics][label_scan]") {
  for (int b = 0; b < 8; ++b)
    for (const std::uint64_t value : {1u, 0x7fu, 0x80u, 0xffu}) CHECK(nonzero_bytes(value << (8 * b)) == 1u << b);
  CHECK(nonzero_bytes(0) == 0);
  CHECK(nonzero_bytes(~std::uint64_t{0}) == 0xff);
  CHECK(nonzero_bytes(0x0100ff0000800001ULL) == 0b10100101);  // bytes 0, 2, 5, 7
}
