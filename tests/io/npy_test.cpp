#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/npy.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using sphereocc::test::file_bytes;
using sphereocc::test::require_io_error;
using sphereocc::test::to_bytes;

namespace {

// A .npy file of the given version from a header dict text, padded as numpy
// pads it, followed by `data`.
std::vector<std::byte> npy_file(const std::string& dict, const std::string& data = "", int major = 1) {
  std::string header = dict;
  const std::size_t prefix = major == 1 ? 10 : 12;
  header.append(63 - (prefix + header.size()) % 64, ' ');
  header += '\n';
  std::string file = "\x93NUMPY";
  file += static_cast<char>(major);
  file += '\0';
  const auto length = static_cast<std::uint32_t>(header.size());
  file.append(reinterpret_cast<const char*>(&length), major == 1 ? 2 : 4);
  return to_bytes(file + header + data);
}

std::string dict_of(const std::string& descr, const std::string& shape) {
  return "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
}

std::vector<std::byte> data_bytes(const sphereocc::test::oracle_array& a) {
  const auto* p = reinterpret_cast<const std::byte*>(a.bytes.data());
  return {p, p + a.bytes.size()};
}

}  // namespace

TEST_CASE("read_npy reads what numpy writes, write_npy writes what numpy writes") {
  const int seed = 7;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_npy_oracle.py", seed, dir);
  const auto count = oracle.at("count").as<std::int64_t>()[0];
  REQUIRE(count > 40);
  for (std::int64_t k = 0; k < count; ++k) {
    const auto meta = oracle.at("meta_" + std::to_string(k)).as<std::int64_t>();
    const auto& expected = oracle.at("values_" + std::to_string(k));
    const auto path = dir / ("case_" + std::to_string(k) + ".npy");
    INFO("case " << k << ": dtype " << meta[0] << ", big-endian " << meta[1] << ", version " << meta[2]
                 << ", Fortran order " << meta[3]);

    const io::npy_array a = io::read_npy(path);
    CHECK(a.type == io::npy_dtypes.at(static_cast<std::size_t>(meta[0])).first);
    CHECK(std::ranges::equal(a.shape, std::vector<std::int64_t>(meta.begin() + 5, meta.end())));
    CHECK(a.size() == expected.size());
    CHECK(a.source == path.string());
    // Bitwise: NaN payloads and -0.0 must survive too.
    CHECK(a.data == data_bytes(expected));
    if (a.type == sphereocc::dtype::boolean) {
      const auto flags = a.values<bool>();
      CHECK(std::equal(flags.begin(), flags.end(), expected.bytes.begin(),
                       [](bool f, unsigned char e) { return f == (e != 0); }));
    }

    // Writing it again gives numpy.save's bytes (numpy writes version 1.0,
    // little-endian; ours is always C order).
    if (meta[1] == 0 && meta[2] == 1 && meta[3] == 0) {
      const auto ours = dir / ("ours_" + std::to_string(k) + ".npy");
      io::write_npy(ours, a);
      CHECK(file_bytes(ours) == file_bytes(path));
    }
  }
}

TEMPLATE_TEST_CASE("typed write_npy round trips bit-exactly", "", float, double) {
  sphereocc::test::scratch_dir dir;
  std::mt19937 random(11);
  std::normal_distribution<TestType> normal;
  std::vector<TestType> values(2 * 3 * 5);
  for (auto& v : values) v = normal(random);
  values[0] = std::numeric_limits<TestType>::quiet_NaN();
  values[1] = -std::numeric_limits<TestType>::infinity();
  const std::vector<std::int64_t> shape{2, 3, 5};
  io::write_npy<TestType>(dir / "a.npy", shape, values);
  const auto a = io::read_npy(dir / "a.npy");
  CHECK(std::ranges::equal(a.shape, shape));
  const auto read = a.values<TestType>();
  REQUIRE(read.size() == values.size());
  CHECK(std::memcmp(read.data(), values.data(), values.size() * sizeof(TestType)) == 0);
  require_io_error([&] { (void)a.values<std::int64_t>(); }, (dir / "a.npy").string(), "not i64");
}

TEST_CASE("make_npy_array rejects a shape that does not match the values") {
  const std::vector<std::int32_t> values(6);
  const std::vector<std::int64_t> good{2, 3}, bad{4, 2}, negative{-2, -3};
  CHECK(io::make_npy_array<std::int32_t>(good, values).size() == 6);
  CHECK_THROWS_AS(io::make_npy_array<std::int32_t>(bad, values), std::invalid_argument);
  CHECK_THROWS_AS(io::make_npy_array<std::int32_t>(negative, values), std::invalid_argument);
}

TEST_CASE("parse_npy accepts the edge cases numpy accepts") {
  SECTION("rank 0 holds one element") {
    const auto a = io::parse_npy(
        npy_file("{'descr': '<i8', 'fortran_order': False, 'shape': (), }", std::string("\x2a\0\0\0\0\0\0\0", 8)),
        "rank0");
    CHECK(a.shape.rank() == 0);
    CHECK(a.values<std::int64_t>()[0] == 42);
  }
  SECTION("double quotes, no trailing comma, extra spaces, versions 2 and 3") {
    for (const int major : {1, 2, 3}) {
      const auto a = io::parse_npy(
          npy_file("{ \"shape\" : ( 2 , 1 ) , \"fortran_order\":False,\"descr\":\"|u1\"}", "ab", major), "v");
      CHECK(a.shape == sphereocc::shape{2, 1});
      CHECK(a.values<std::uint8_t>()[1] == 'b');
    }
  }
  SECTION("big-endian elements are byteswapped") {
    const auto a = io::parse_npy(npy_file(dict_of(">i4", "(2,)"), std::string("\0\0\1\2\xff\xff\xff\xfe", 8)), "be");
    CHECK(a.values<std::int32_t>()[0] == 258);
    CHECK(a.values<std::int32_t>()[1] == -2);
  }
}

TEST_CASE("parse_npy rejects hostile files with a clear error") {
  const std::string f4_12 = std::string(12 * 4, '\0');
  std::vector<std::byte> too_long_header = npy_file(dict_of("<f4", "(3, 4)"), f4_12, 2);
  const std::uint32_t huge_length = 70000;
  std::memcpy(too_long_header.data() + 8, &huge_length, 4);
  std::vector<std::byte> past_end = npy_file(dict_of("<f4", "(3, 4)"), "", 1);
  const std::uint16_t past_length = 200;
  std::memcpy(past_end.data() + 8, &past_length, 2);
  std::string dims33 = "(";
  for (int i = 0; i < 33; ++i) dims33 += "1,";
  dims33 += ")";

  const std::vector<sphereocc::test::bad_input<>> cases{
      {"empty file", "", "bad magic"},
      {"bad magic", to_bytes("\x93NUMPX\1\0\0\0"), "bad magic"},
      {"a .png", to_bytes("\x89PNG\r\n\x1a\n"), "bad magic"},
      {"truncated version", to_bytes("\x93NUMPY\1"), "truncated before the .npy version"},
      {"version 4.0", to_bytes(std::string("\x93NUMPY\4\0\0\0", 10)), "unsupported .npy version 4.0"},
      {"version 1.1", to_bytes(std::string("\x93NUMPY\1\1\0\0", 10)), "unsupported .npy version 1.1"},
      {"truncated length", to_bytes(std::string("\x93NUMPY\2\0\0", 9)), "truncated before the .npy header length"},
      {"header over 64 KiB", too_long_header, "exceeds the limit of 65536"},
      {"header length past the end", past_end, "runs past the end of the file"},
      {"missing key", npy_file("{'descr': '<f4', 'shape': (3, 4), }", f4_12), "missing key 'fortran_order'"},
      {"extra key", npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), 'x': 1, }", f4_12),
       "unexpected key 'x'"},
      {"duplicate key", npy_file("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }", f4_12),
       "duplicate key 'descr'"},
      {"bad descr", npy_file(dict_of("<f2", "(3, 4)"), f4_12), "unsupported descr '<f2'"},
      {"descr without byte order", npy_file(dict_of("f4", "(3, 4)"), f4_12), "unsupported descr 'f4'"},
      {"native-order descr", npy_file(dict_of("=f4", "(3, 4)"), f4_12), "unsupported descr '=f4'"},
      {"object descr", npy_file(dict_of("|O", "(3, 4)"), f4_12), "unsupported descr '|O'"},
      {"structured descr", npy_file("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (3,), }", f4_12),
       "structured dtypes are not supported"},
      {"Fortran order not a bool", npy_file("{'descr': '<f4', 'fortran_order': 1, 'shape': (3, 4), }", f4_12),
       "'fortran_order' is neither True nor False"},
      {"33 dimensions", npy_file(dict_of("<f4", dims33), "\0\0\0\0"), "more than 32 dimensions"},
      {"negative dimension", npy_file(dict_of("<f4", "(-3, 4)"), f4_12), "negative dimension -3"},
      {"dimension over int64", npy_file(dict_of("<f4", "(9223372036854775808,)"), f4_12), "exceeds int64"},
      {"huge dimension", npy_file(dict_of("<f4", "(123456789012345678901234567890,)"), f4_12), "exceeds int64"},
      {"shape product overflow", npy_file(dict_of("<f4", "(4294967296, 4294967296)"), f4_12), "overflows 64-bit sizes"},
      {"byte size overflow", npy_file(dict_of("<f8", "(2305843009213693952,)"), f4_12), "overflows 64-bit sizes"},
      {"leading zeros", npy_file(dict_of("<f4", "(03, 4)"), f4_12), "leading zeros"},
      {"shape not a tuple", npy_file(dict_of("<f4", "(12)"), f4_12), "is not a tuple"},
      {"shape a list", npy_file(dict_of("<f4", "[12]"), f4_12), "expected '('"},
      {"data too short", npy_file(dict_of("<f4", "(3, 4)"), f4_12.substr(1)), "shorter than the 48 bytes"},
      {"data too long", npy_file(dict_of("<f4", "(3, 4)"), f4_12 + "x"), "longer than the 48 bytes"},
      {"zero-size array with data", npy_file(dict_of("<f4", "(0, 4)"), "x"), "longer than the 0 bytes"},
      {"bool byte 2", npy_file(dict_of("|b1", "(3,)"), std::string("\1\0\2", 3)), "bool element 2 is byte 2"},
      {"unterminated string", npy_file("{'descr': '<f4", f4_12), "unterminated string"},
      {"escape in string", npy_file("{'descr': '<f\\4', 'fortran_order': False, 'shape': (3, 4), }", f4_12),
       "escape sequences"},
      {"trailing characters", npy_file(dict_of("<f4", "(3, 4)") + " x", f4_12), "unexpected characters after"},
      {"header is not a dict", npy_file("[1, 2]", f4_12), "expected '{'"},
      {"header cut inside the dict", npy_file("{'descr': '<f4'", f4_12), "header ends inside the dict"},
      {"non-ASCII key", npy_file("{'d\xc3\xa9scr': '<f4', 'fortran_order': False, 'shape': (3, 4), }", f4_12, 3),
       "unexpected key"},
  };
  sphereocc::test::require_rejected(cases, "bad.npy", [](const auto& c) { return io::parse_npy(c.bytes, "bad.npy"); });
}

TEST_CASE("read_npy names the file it cannot read") {
  sphereocc::test::scratch_dir dir;
  require_io_error([&] { (void)io::read_npy(dir / "missing.npy"); }, (dir / "missing.npy").string(), "cannot open");
  require_io_error([&] { (void)io::read_npy(dir.path()); }, dir.path().string(), "not a regular file");
  sphereocc::test::write_bytes(dir / "short.npy", to_bytes("\x93NUM"));
  require_io_error([&] { (void)io::read_npy(dir / "short.npy"); }, (dir / "short.npy").string(), "bad magic");
}

TEST_CASE("write_npy refuses an inconsistent array and leaves no file") {
  sphereocc::test::scratch_dir dir;
  const auto path = dir / "x.npy";
  io::npy_array a{sphereocc::dtype::f32, {2, 2}, std::vector<std::byte>(12), {}};
  require_io_error([&] { io::write_npy(path, a); }, path.string(), "needs 16");
  a = {sphereocc::dtype::i16, {2}, std::vector<std::byte>(4), {}};
  require_io_error([&] { io::write_npy(path, a); }, path.string(), "npy files cannot hold i16 elements");
  a = {sphereocc::dtype::boolean, {1}, {std::byte(7)}, {}};
  require_io_error([&] { io::write_npy(path, a); }, path.string(), "other than 0 or 1");
  require_io_error([&] { io::write_npy(dir / "no-such-dir" / "x.npy", a); }, (dir / "no-such-dir" / "x.npy").string(),
                   "other than 0 or 1");
  a.data = {std::byte(1)};
  require_io_error([&] { io::write_npy(dir / "no-such-dir" / "x.npy", a); }, (dir / "no-such-dir" / "x.npy").string(),
                   "cannot create");
  CHECK(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()) == 0);
}
