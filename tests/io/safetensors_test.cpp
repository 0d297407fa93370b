#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/safetensors.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using sphereocc::test::file_bytes;
using sphereocc::test::require_io_error;
using sphereocc::test::to_bytes;

namespace {

std::string text_of(const sphereocc::test::oracle_array& a) {
  return {reinterpret_cast<const char*>(a.bytes.data()), a.bytes.size()};
}

std::vector<std::byte> bytes_of(const sphereocc::test::oracle_array& a) {
  const auto* p = reinterpret_cast<const std::byte*>(a.bytes.data());
  return {p, p + a.bytes.size()};
}

std::vector<std::byte> bytes_of(std::span<const std::byte> s) { return {s.begin(), s.end()}; }

// The tensors and metadata the oracle drew, by name.
struct expected_file {
  std::map<std::string, io::tensor_view> tensors;
  std::map<std::string, std::vector<std::byte>> data;
  std::map<std::string, std::string> metadata;
};

expected_file expected_from(const sphereocc::test::oracle_result& oracle) {
  expected_file e;
  const auto counts = oracle.at("counts").as<std::int64_t>();
  for (std::int64_t k = 0; k < counts[0]; ++k) {
    const auto key = std::to_string(k);
    const std::string name = text_of(oracle.at("name_" + key));
    const auto extents = oracle.at("shape_" + key).as<std::int64_t>();
    e.data[name] = bytes_of(oracle.at("data_" + key));
    e.tensors[name] = {name,
                       io::safetensors_dtypes.at(oracle.at("dtype_" + key).as<std::size_t>()[0]).first,
                       sphereocc::shape(extents),
                       e.data[name],
                       {}};
  }
  for (std::int64_t k = 0; k < counts[1]; ++k) {
    const auto key = std::to_string(k);
    e.metadata[text_of(oracle.at("meta_key_" + key))] = text_of(oracle.at("meta_value_" + key));
  }
  return e;
}

void check_same(const io::safetensors_file& file, const expected_file& e) {
  CHECK(file.tensors().size() == e.tensors.size());
  CHECK(file.metadata() == e.metadata);
  for (const auto& [name, t] : e.tensors) {
    INFO("tensor '" << name << "'");
    const auto* got = file.find(name);
    REQUIRE(got != nullptr);
    CHECK(got->dtype == t.dtype);
    CHECK(got->shape == t.shape);
    CHECK(bytes_of(got->data) == e.data.at(name));
    const std::size_t align = std::max<std::size_t>(1, sphereocc::dtype_size(got->dtype));
    if (!got->data.empty()) CHECK(reinterpret_cast<std::uintptr_t>(got->data.data()) % align == 0);
  }
  for (std::size_t k = 1; k < file.tensors().size(); ++k) {  // offset order: data back to back
    const auto& a = file.tensors()[k - 1].data;
    const auto& b = file.tensors()[k].data;
    if (file.copied_bytes() == 0 && !a.empty() && !b.empty()) CHECK(a.data() + a.size() == b.data());
  }
}

// The 8-byte little-endian header length n.
std::string le8(std::uint64_t n) {
  std::string s(8, '\0');
  std::memcpy(s.data(), &n, 8);
  return s;
}

std::vector<std::byte> literal(const char* text, std::size_t size) {
  const auto* p = reinterpret_cast<const std::byte*>(text);
  return {p, p + size};
}

}  // namespace

TEST_CASE("read_safetensors reads an independent writer's files; write_safetensors writes its bytes") {
  const int seed = 3;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_safetensors_oracle.py", seed, dir);
  const auto expected = expected_from(oracle);
  REQUIRE(expected.tensors.size() == 24);

  const auto reference = io::read_safetensors(dir / "reference.safetensors");
  check_same(reference, expected);
  CHECK(reference.copied_bytes() == 0);
  // Dropping the mapping's resident pages keeps every view's bytes.
  reference.release_resident();
  check_same(reference, expected);
  CHECK(reference.name() == (dir / "reference.safetensors").string());

  // Misaligned data is copied, aligned.
  const auto unaligned = io::read_safetensors(dir / "unaligned.safetensors");
  check_same(unaligned, expected);
  CHECK(unaligned.copied_bytes() > 0);
  unaligned.release_resident();
  check_same(unaligned, expected);
  // Entries in any order, whitespace, unknown fields.
  check_same(io::read_safetensors(dir / "unsorted.safetensors"), expected);

  // The writer reproduces the reference bytes, and round trips.
  const std::vector<io::tensor_view> tensors(reference.tensors().rbegin(), reference.tensors().rend());
  CHECK(io::serialize_safetensors(tensors, reference.metadata()) == file_bytes(dir / "reference.safetensors"));
  io::write_safetensors(dir / "ours.safetensors", tensors, reference.metadata());
  CHECK(file_bytes(dir / "ours.safetensors") == file_bytes(dir / "reference.safetensors"));
  check_same(io::read_safetensors(dir / "ours.safetensors"), expected);

  // Rewriting the mapped file keeps the views of the old one.
  const auto mapped = io::read_safetensors(dir / "unsorted.safetensors");
  const auto before = bytes_of(mapped.at("layer.0.weight").data);
  io::write_safetensors(dir / "unsorted.safetensors", mapped.tensors(), mapped.metadata());
  CHECK(bytes_of(mapped.at("layer.0.weight").data) == before);
  mapped.release_resident();  // the old file's pages come back from the old file
  CHECK(bytes_of(mapped.at("layer.0.weight").data) == before);
  check_same(io::read_safetensors(dir / "unsorted.safetensors"), expected);
}

// The byte strings of upstream's own tests (safetensors/src/tensor.rs), with
// the result upstream asserts for each.
TEST_CASE("upstream's test vectors") {
  const std::string zeros16(16, '\0');
  const std::string info = R"({"test":{"dtype":"I32","shape":[2,2],"data_offsets":[0,16]}})";
  SECTION("test_serialization: exact bytes") {
    const std::vector<float> values{0, 1, 2, 3, 4, 5};
    const std::vector<io::tensor_view> tensors{
        {"attn.0", sphereocc::dtype::f32, {1, 2, 3}, std::as_bytes(std::span(values)), {}}};
    const std::vector<unsigned char> upstream{
        64,  0,  0,   0,  0,   0,  0,   0,   123, 34,  97,  116, 116, 110, 46,  48, 34, 58, 123, 34, 100, 116, 121, 112,
        101, 34, 58,  34, 70,  51, 50,  34,  44,  34,  115, 104, 97,  112, 101, 34, 58, 91, 49,  44, 50,  44,  51,  93,
        44,  34, 100, 97, 116, 97, 95,  111, 102, 102, 115, 101, 116, 115, 34,  58, 91, 48, 44,  50, 52,  93,  125, 125,
        0,   0,  0,   0,  0,   0,  128, 63,  0,   0,   0,   64,  0,   0,   64,  64, 0,  0,  128, 64, 0,   0,   160, 64};
    CHECK(io::serialize_safetensors(tensors) == bytes_of(std::as_bytes(std::span(upstream))));
  }
  SECTION("test_serialization_forced_alignement: padded header") {
    const std::vector<float> values{0, 1, 2, 3, 4, 5};
    const std::vector<io::tensor_view> tensors{
        {"attn0", sphereocc::dtype::f32, {1, 1, 2, 3}, std::as_bytes(std::span(values)), {}}};
    const auto out = io::serialize_safetensors(tensors);
    CHECK(out[0] == std::byte{72});
    CHECK(std::string(reinterpret_cast<const char*>(out.data()) + 8 + 65, 7) == "       ");
  }
  SECTION("test_serialization_fp4") {
    const std::vector<std::byte> data{std::byte{0}};
    const std::vector<io::tensor_view> tensors{{"attn.0", sphereocc::dtype::f4_e2m1, {1, 2}, data, {}}};
    const auto out = io::serialize_safetensors(tensors);
    CHECK(out ==
          literal("@\0\0\0\0\0\0\0{\"attn.0\":{\"dtype\":\"F4\",\"shape\":[1,2],\"data_offsets\":[0,1]}}    \0", 73));
    CHECK(io::parse_safetensors(out, "fp4").at("attn.0").data.size() == 1);
  }
  SECTION("test_empty, with and without metadata") {
    CHECK(io::serialize_safetensors({}) == literal("\x08\0\0\0\0\0\0\0{}      ", 16));
    const auto with = io::serialize_safetensors({}, {{"framework", "pt"}});
    CHECK(with == literal("(\0\0\0\0\0\0\0{\"__metadata__\":{\"framework\":\"pt\"}}     ", 48));
    CHECK(io::parse_safetensors(with, "m").metadata().at("framework") == "pt");
  }
  SECTION("test_deserialization, test_empty_shapes_allowed, test_zero_sized_tensor, whitespace padding") {
    const auto t = io::parse_safetensors(to_bytes(le8(60) + info + zeros16), "d");
    CHECK(t.at("test").shape == sphereocc::shape{2, 2});
    CHECK(t.at("test").values<std::int32_t>().size() == 4);
    const auto scalar = io::parse_safetensors(
        literal("8\0\0\0\0\0\0\0{\"test\":{\"dtype\":\"I32\",\"shape\":[],\"data_offsets\":[0,4]}}\0\0\0\0",
                8 + 56 + 4),
        "s");
    CHECK(scalar.at("test").shape.rank() == 0);
    CHECK(scalar.at("test").size() == 1);
    const auto empty = io::parse_safetensors(
        literal("<\0\0\0\0\0\0\0{\"test\":{\"dtype\":\"I32\",\"shape\":[2,0],\"data_offsets\":[0, 0]}}", 8 + 60), "z");
    CHECK(empty.at("test").data.empty());
    CHECK(io::parse_safetensors(literal("\x06\0\0\0\0\0\0\0{}\x0d\x20\x09\x0a", 14), "w").tensors().empty());
    CHECK(io::parse_safetensors(literal("\x06\0\0\0\0\0\0\0\x09\x0a{}\x0d\x20", 14), "w").tensors().empty());
  }
  SECTION("each upstream error test") {
    const auto bad = [](std::vector<std::byte> bytes, const char* fragment) {
      require_io_error([&] { (void)io::parse_safetensors(bytes, "u"); }, "u", fragment);
    };
    bad(to_bytes(le8(60) + info + zeros16 + "extra_bogus_data_for_polyglot_file"),
        "incomplete metadata, file not fully covered");
    bad(to_bytes(le8(60) + info + zeros16.substr(2)), "incomplete metadata, file not fully covered");
    bad(to_bytes(le8(0xffffff000000003cULL) + info + zeros16), "header too large");
    bad({}, "header too small");
    bad(literal("<\0\0\0\0\0\0\0", 8), "invalid header length");
    bad(literal("\x01\0\0\0\0\0\0\0\xff", 9), "invalid UTF-8 in header");
    bad(literal("\x01\0\0\0\0\0\0\0{", 9), "invalid JSON in header");
    bad(literal("<\0\0\0\0\0\0\0{\"test\":{\"dtype\":\"I32\",\"shape\":[2,2],\"data_offsets\":[0, 4]}}", 68),
        "invalid shape, data type, or offset for tensor `test`");
    bad(to_bytes(le8(79) + R"({"test":{"dtype":"I32","shape":[2,18446744073709551614],"data_offsets":[0,16]}})" +
                 zeros16),
        "overflow computing buffer size");
    bad(to_bytes(le8(78) + R"({"test":{"dtype":"I32","shape":[2,9223372036854775807],"data_offsets":[0,16]}})" +
                 zeros16),
        "overflow computing buffer size");
  }
  SECTION("valid upstream, beyond what a shape holds") {
    const auto bad = [](const std::string& header, const char* fragment) {
      require_io_error([&] { (void)io::parse_safetensors(to_bytes(le8(header.size()) + header), "u"); }, "u", fragment);
    };
    std::string rank33 = "[";
    for (int k = 0; k < 33; ++k) rank33 += k ? ",1" : "1";
    bad(R"({"t":{"dtype":"U8","shape":)" + rank33 + R"(],"data_offsets":[0,1]}})",
        "has rank 33, over the library's 32");
    bad(R"({"t":{"dtype":"U8","shape":[0,18446744073709551615],"data_offsets":[0,0]}})",
        "has extent 18446744073709551615, over int64");
  }
}

TEST_CASE("the seed corpus: good files load, each bad file fails with its error") {
  const std::map<std::string, std::string> errors{
      {"header_too_small_empty", "header too small: 0 bytes"},
      {"huge_dimension_empty", "tensor `z` has extent 18446744073709551615, over int64"},
      {"header_too_small", "header too small: 3 bytes"},
      {"header_too_large", "header too large: 100000001 bytes"},
      {"header_length_max", "header too large: 18446744073709551615 bytes"},
      {"header_length_past_end", "invalid header length: 60 bytes run past the end"},
      {"non_utf8", "invalid UTF-8 in header at byte 0"},
      {"utf8_overlong", "invalid UTF-8 in header at byte 2"},
      {"utf8_surrogate", "invalid UTF-8 in header at byte 2"},
      {"utf8_truncated", "invalid UTF-8 in header at byte 54"},
      {"not_json", "invalid JSON in header: EOF while parsing a value at line 1 column 2"},
      {"empty_header", "invalid JSON in header: EOF while parsing a value"},
      {"not_an_object", "invalid JSON in header: invalid type: expected a map"},
      {"trailing_characters", "invalid JSON in header: trailing characters at line 1 column 55"},
      {"trailing_nul", "invalid JSON in header: trailing characters"},
      {"trailing_comma", "invalid JSON in header: key must be a string"},
      {"shape_float", "invalid type: floating point, expected usize"},
      {"shape_exponent", "invalid type: floating point, expected usize"},
      {"shape_negative", "invalid value: negative integer, expected usize"},
      {"shape_minus_zero", "invalid value: negative integer, expected usize"},
      {"shape_leading_zero", "invalid number"},
      {"shape_string", "invalid type: expected usize"},
      {"offset_over_u64", "invalid type: floating point, expected usize"},
      {"deep_nesting", "recursion limit exceeded"},
      {"control_character", "control character (\\u0000-\\u001F) found while parsing a string"},
      {"lone_surrogate", "lone leading surrogate in hex escape"},
      {"bad_escape", "invalid escape"},
      {"unknown_dtype", "unknown variant `F31` for dtype"},
      {"lowercase_dtype", "unknown variant `f32` for dtype"},
      {"missing_shape", "missing field `shape` of tensor `t`"},
      {"duplicate_field", "duplicate field `dtype`"},
      {"offsets_three", "invalid length, expected a tuple of size 2"},
      {"offsets_one", "invalid length 1, expected a tuple of size 2"},
      {"duplicate_key", "duplicate key `t`"},
      {"duplicate_metadata_key", "duplicate key `a` in __metadata__"},
      {"duplicate_metadata", "duplicate field `__metadata__`"},
      {"metadata_not_string", "invalid type: expected a string"},
      {"tensor_named_metadata", "invalid type: expected a string"},
      {"entry_as_array", "invalid type: expected a map"},
      {"dtype_as_map", "invalid type: expected a string"},
      {"offsets_gap", "invalid offset for tensor `b`: [8, 12], the previous tensor ends at 4"},
      {"offsets_overlap", "invalid offset for tensor `b`: [4, 8], the previous tensor ends at 8"},
      {"offsets_reversed", "invalid offset for tensor `t`: [4, 0]"},
      {"offsets_not_from_zero", "invalid offset for tensor `t`: [4, 8], the previous tensor ends at 0"},
      {"shape_mismatch",
       "invalid shape, data type, or offset for tensor `t`: I32 [2, 2] needs 16 bytes, the offsets give 4"},
      {"shape_overflow", "overflow computing buffer size from shape and/or element type for tensor `t`"},
      {"bits_overflow", "overflow computing buffer size from shape and/or element type for tensor `t`"},
      {"misaligned_slice", "misaligned slice: 12 bits are not whole bytes for tensor `t`"},
      {"trailing_bytes", "incomplete metadata, file not fully covered: the tensors cover 4 bytes of the 38-byte"},
      {"missing_data", "incomplete metadata, file not fully covered: the tensors cover 4 bytes of the 2-byte"},
      {"json_attack", "invalid offset for tensor `weight_1`: [0, 16], the previous tensor ends at 16"},
  };
  sphereocc::test::scratch_dir dir;
  (void)sphereocc::test::run_python_oracle("tools/io_safetensors_oracle.py", "--corpus " + dir.path().string());
  const std::filesystem::path committed = std::filesystem::path(SPHEREOCC_SOURCE_DIR) / "fuzz/corpus/safetensors";
  std::set<std::string> bad_seen;
  std::size_t good = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    const std::string file = entry.path().filename().string();
    INFO("corpus file " << file);
    // The committed corpus holds every generated file, unchanged (it may hold more: fuzzer finds).
    REQUIRE(std::filesystem::exists(committed / file));
    CHECK(file_bytes(committed / file) == file_bytes(entry.path()));
    const std::string stem = entry.path().stem().string();
    if (stem.starts_with("good_")) {
      const auto parsed = io::read_safetensors(entry.path());
      // Write-then-read round trips bit-exactly.
      const auto again = io::parse_safetensors(io::serialize_safetensors(parsed.tensors(), parsed.metadata()), "again");
      REQUIRE(again.tensors().size() == parsed.tensors().size());
      for (const auto& t : parsed.tensors()) {
        CHECK(bytes_of(again.at(t.name).data) == bytes_of(t.data));
        CHECK(again.at(t.name).shape == t.shape);
      }
      CHECK(again.metadata() == parsed.metadata());
      ++good;
    } else {
      const std::string name = stem.substr(4);
      REQUIRE(errors.contains(name));
      bad_seen.insert(name);
      require_io_error([&] { (void)io::read_safetensors(entry.path()); }, entry.path().string(), errors.at(name));
    }
  }
  CHECK(good >= 10);
  CHECK(bad_seen.size() == errors.size());
}

TEST_CASE("tensor views check the type they are read as") {
  const std::vector<std::byte> bools{std::byte{0}, std::byte{1}, std::byte{2}};
  const std::vector<std::int16_t> shorts{1, -2};
  const std::vector<io::tensor_view> tensors{{"b", sphereocc::dtype::boolean, {3}, bools, {}},
                                             {"s", sphereocc::dtype::i16, {2}, std::as_bytes(std::span(shorts)), {}}};
  const auto file = io::parse_safetensors(io::serialize_safetensors(tensors), "v.safetensors");
  CHECK(file.at("s").values<std::int16_t>()[1] == -2);
  require_io_error([&] { (void)file.at("b").values<std::uint8_t>(); }, "v.safetensors", "tensor 'b' is BOOL, not U8");
  require_io_error([&] { (void)file.at("s").values<float>(); }, "v.safetensors", "tensor 's' is I16, not F32");
  require_io_error([&] { (void)file.at("b").values<bool>(); }, "v.safetensors", "BOOL byte other than 0 or 1");
  require_io_error([&] { (void)file.at("missing"); }, "v.safetensors", "tensor `missing` not found");
  CHECK(file.find("missing") == nullptr);
}

TEST_CASE("write_safetensors refuses what it could not read back") {
  sphereocc::test::scratch_dir dir;
  const auto path = dir / "w.safetensors";
  const std::vector<float> four(4);
  const auto data = std::as_bytes(std::span(four));
  const auto refuse = [&](std::vector<io::tensor_view> tensors, const std::map<std::string, std::string>& metadata,
                          const char* fragment) {
    require_io_error([&] { io::write_safetensors(path, tensors, metadata); }, path.string(), fragment);
    CHECK_FALSE(std::filesystem::exists(path));
  };
  using sphereocc::dtype;
  refuse({{"a", dtype::f32, {3}, data, {}}}, {}, "tensor `a` of type F32 and shape [3] can't be created from 16 bytes");
  refuse({{"a", dtype::f32, {4}, data, {}}, {"a", dtype::f32, {2, 2}, data, {}}}, {}, "tensor name `a` appears twice");
  refuse({{"__metadata__", dtype::f32, {4}, data, {}}}, {}, "cannot be called __metadata__");
  refuse({{"bad\xff", dtype::f32, {4}, data, {}}}, {}, "a tensor name is not valid UTF-8");
  refuse({}, {{"k", "\xc0\xaf"}}, "a metadata value is not valid UTF-8");
  refuse({{"f4", dtype::f4_e2m1, {3}, data.first(2), {}}}, {}, "misaligned slice");
  // 2^62 elements fit a shape; their 2^68 bits do not fit 64.
  refuse({{"big", dtype::f64, {1ll << 30, 1ll << 30, 4}, data, {}}}, {}, "overflow computing buffer size");
  refuse({}, {{"huge", std::string(100'000'000, 'a')}}, "header too large");
}
