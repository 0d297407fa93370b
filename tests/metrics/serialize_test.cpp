#include <catch2/catch.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "sphereocc/metrics/serialize.hpp"

using namespace sphereocc;

namespace {
// An accumulator over a few random frames, with every kind of partition.
occupancy_accumulator sample(const protocol_spec& p, unsigned seed) {
  const voxel_grid<> grid({16, 12, 8}, surroundocc_range);
  partition_options o;
  o.fovs = {{180, 136.7}, {360, 46.7}};
  occupancy_accumulator acc(p, grid, o);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> label(0, p.num_labels - 1), coin(0, 9);
  const auto n = static_cast<std::size_t>(grid.size());
  for (int f = 0; f < 4; ++f) {
    std::vector<std::uint8_t> gt(n), pred(n), mask(n);
    for (std::size_t v = 0; v < n; ++v) {
      gt[v] = coin(rng) < 6 ? p.free_label : static_cast<std::uint8_t>(label(rng));
      pred[v] = coin(rng) < 6 ? p.free_label : static_cast<std::uint8_t>(label(rng));
      mask[v] = coin(rng) < 7;
    }
    acc.add({gt, pred,
             p.kind == protocol::occ3d ? std::span<const std::uint8_t>(mask) : std::span<const std::uint8_t>{},
             f == 3 ? std::nullopt : std::optional<int>(1 + f * 4)});
  }
  return acc;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// good with the first count of the overall matrix replaced by `count`.
std::string with_first_count(const std::string& good, const std::string& count) {
  const auto at = good.find("\"confusion\": [\n    [") + 20;
  return good.substr(0, at) + count + good.substr(good.find(',', at));
}

void check_rejected(const std::string& text, const std::string& problem) {
  INFO("expecting: " << problem);
  CHECK_THROWS_WITH(occupancy_from_json(text, "shard.json"),
                    Catch::StartsWith("shard.json: ") && Catch::Contains(problem));
}
}  // namespace

TEST_CASE("reports read back into the same accumulator and text", "[serialize]") {
  for (const auto& p : {surroundocc_protocol(), occ3d_protocol()}) {
    const occupancy_accumulator acc = sample(p, 3);
    const std::string text = to_json(acc);
    const occupancy_accumulator back = occupancy_from_json(text, "report.json");
    CHECK(back.counts() == acc.counts());
    CHECK(to_json(back) == text);
    // The figures in the report are the accumulator's, in percent.
    const auto f = evaluate_iou(acc.counts().overall, p);
    const auto doc = detail::parse_json(text);
    CHECK(doc.at("miou").real() == 100 * f.miou);
    CHECK(doc.at("geo_iou").real() == 100 * f.geo_iou);
    CHECK(doc.at("iou").array().size() == static_cast<std::size_t>(p.num_classes()));
    CHECK(doc.at("frames").integer<int>() == 4);
    CHECK(doc.at("scene_categories").array().size() == 5);
  }
}

TEST_CASE("NaN figures are written as null", "[serialize]") {
  occupancy_accumulator acc(surroundocc_protocol(), voxel_grid<>({4, 4, 4}, surroundocc_range));
  const auto doc = detail::parse_json(to_json(acc));
  CHECK(doc.at("miou").is_null());
  CHECK(doc.at("iou").array()[0].is_null());
  CHECK(std::isnan(doc.at("geo_iou").real()));
}

TEST_CASE("hostile reports are rejected with the file and the problem", "[serialize]") {
  const std::string good = to_json(sample(surroundocc_protocol(), 5));
  REQUIRE_NOTHROW(occupancy_from_json(good, "shard.json"));
  SECTION("malformed JSON") {
    check_rejected(good.substr(0, good.size() / 2), "offset");
    check_rejected(good + "x", "trailing characters");
    check_rejected("", "offset 0");
    check_rejected(std::string(200, '[') + std::string(200, ']'), "recursion limit exceeded");
  }
  // Each row: a piece of the good report, its replacement, the problem named.
  const std::vector<std::array<std::string, 3>> edits = {
      // malformed values
      {"\"heading\"", "\"head\\q\"", "invalid escape"},
      {"\"heading\"", "\"head\x01\"", "control character"},
      {"\"frames\": 4", "\"frames\": " + std::string(70, '1'), "longer than 64"},
      {"\"frames\": 4", "\"frames\": 04", "offset"},
      {"\"frames\": 4", "\"frames\": -", "expected value"},
      // another format, version or protocol
      {"sphereocc-occupancy-metrics", "something-else", "format is not"},
      {"\"version\": 1", "\"version\": 2", "unsupported version"},
      {"\"protocol\": \"surroundocc\"", "\"protocol\": \"kitti\"", "unknown protocol"},
      {"\"num_labels\": 10", "\"num_labels\": 300", "in [1, 255]"},
      {"\"Person\"", "\"Human\"", "class_names differ"},
      {"\"format\"", "\"formats\"", "missing member \"format\""},
      // invalid configuration
      {"\"extents\": [16, 12, 8]", "\"extents\": [16, -12, 8]", "integer in [1,"},
      {"\"extents\": [16, 12, 8]", "\"extents\": [16, 12]", "3 integers"},
      {"\"min\": [-50, -50, -5]", "\"min\": [-50, null, -5]", "range on axis 1"},
      {"\"heading\"", "\"north\"", "unknown azimuth_origin"},
      {"[6, 7]", "[6, 9]", "not within [0, 7]"},
      {"\"horizontal_deg\": 180", "\"horizontal_deg\": 400", "outside (0, 360]"},
      // counts of the wrong shape or value
      {"\"confusion\": [\n    [", "\"confusion\": [\n    [1, ", "row 0 has 12 counts, expected 11"},
      {"\"confusion\": [\n    [", "\"confusion\": [\n    {\"a\": 1}, [", "has 12 rows, expected 11"},
      {"\"confusion\": [\n    [", "\"confusion\": [\n    \"a\", [", "has 12 rows, expected 11"},
      {"\"frames\": 4", "\"frames\": -4", "integer in [0,"},
      {"\"name\": \"0-45\"", "\"name\": \"0-46\"", "do not fit"},
      {"\"frames\": 4,\n      \"miou\"", "\"frames\": 5,\n      \"miou\"", "another number of frames"},
  };
  for (const auto& [from, to, problem] : edits) check_rejected(replaced(good, from, to), problem);
  SECTION("bad counts") {
    for (const char* count : {"-1", "0.5", "1e3", "18446744073709551616", "\"7\""})
      check_rejected(with_first_count(good, count), "expected an integer");
  }
  SECTION("partitions inconsistent with the overall counts") {
    // The first matrix is the overall one: a changed count breaks the sum of
    // the sectors.
    const auto at = good.find("\"confusion\": [\n    [") + 20;
    const std::string bumped =
        with_first_count(good, std::to_string(std::stoull(good.substr(at, good.find(',', at) - at)) + 1));
    check_rejected(bumped, "azimuth sectors do not add up");
  }
}

TEST_CASE("metrics files: size cap and missing files", "[serialize]") {
  const auto dir = std::filesystem::temp_directory_path();
  const auto missing = (dir / "sphereocc-no-such-report.json").string();
  CHECK_THROWS_WITH(load_occupancy_json(missing), Catch::Contains(missing) && Catch::Contains("cannot open"));
  const auto big = (dir / "sphereocc-big-report.json").string();
  {
    std::ofstream out(big, std::ios::binary);
    out.seekp(static_cast<std::streamoff>(max_metrics_file_bytes));
    out.put(' ');
  }
  CHECK_THROWS_WITH(load_occupancy_json(big), Catch::Contains("more than the limit"));
  std::filesystem::remove(big);
  const auto good = (dir / "sphereocc-good-report.json").string();
  const auto acc = sample(occ3d_protocol(), 9);
  std::ofstream(good, std::ios::binary) << to_json(acc);
  CHECK(load_occupancy_json(good).counts() == acc.counts());
  std::filesystem::remove(good);
}

TEST_CASE("report_format: the format member at the head of a report, else empty", "[serialize]") {
  const auto dir = std::filesystem::temp_directory_path();
  const auto file = (dir / "sphereocc-format-probe.json").string();
  const auto format_of = [&](const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
    return report_format(file);
  };
  CHECK(format_of(to_json(sample(surroundocc_protocol(), 3))) == occupancy_json_format);
  CHECK(format_of(R"({"version": 1, "nested": {"format": "inner"}, "format": "x-metrics"})") == "x-metrics");
  // Not a report, or not one within the head: empty, never an exception.
  CHECK(format_of("").empty());
  CHECK(format_of("[1, 2]").empty());
  CHECK(format_of("{\"format\": 3}").empty());
  CHECK(format_of("{\"format\": \"unterminated").empty());
  CHECK(format_of(std::string("\x00\xff{\"format\": \"x\"}", 17)).empty());
  CHECK(format_of("{\"pad\": \"" + std::string(report_format_head_bytes, 'a') + "\", \"format\": \"late\"}").empty());
  CHECK(format_of("{\"format\": \"first\", \"pad\": \"" + std::string(2 * report_format_head_bytes, 'a')) == "first");
  std::filesystem::remove(file);
  CHECK(report_format(file).empty());
  CHECK(report_format(dir.string()).empty());
}
