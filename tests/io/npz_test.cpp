#include <catch2/catch.hpp>

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "io_test_support.hpp"
#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/npz.hpp"
#include "support/python_oracle.hpp"

namespace io = sphereocc::io;
using io::detail::append_le;
using sphereocc::test::file_bytes;
using sphereocc::test::require_io_error;
using sphereocc::test::to_bytes;

namespace {

std::vector<std::byte> raw_deflate(const std::vector<std::byte>& in) {
  z_stream z{};
  REQUIRE(deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::vector<std::byte> out(deflateBound(&z, in.size()));
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

struct zip_entry {
  std::string name;
  std::vector<std::byte> contents;
  bool deflate = false;
};

// A plain zip archive (no zip64), written here independently of the reader so
// that single fields can be broken. Layout of a one-member archive named
// "a.npy" with c compressed bytes: local header at 0, data at 35, central
// directory entry at 35 + c, end record at 35 + c + 51.
std::vector<std::byte> build_zip(const std::vector<zip_entry>& entries) {
  std::vector<std::byte> out, directory;
  for (const auto& e : entries) {
    const auto stored = e.deflate ? raw_deflate(e.contents) : e.contents;
    const auto crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(e.contents.data()), static_cast<uInt>(e.contents.size())));
    const auto offset = static_cast<std::uint32_t>(out.size());
    const std::uint16_t method = e.deflate ? 8 : 0;
    const auto common = [&](std::vector<std::byte>& v) {
      append_le<std::uint16_t>(v, 0);  // flags
      append_le(v, method);
      append_le<std::uint32_t>(v, 0);  // time, date
      append_le(v, crc);
      append_le(v, static_cast<std::uint32_t>(stored.size()));
      append_le(v, static_cast<std::uint32_t>(e.contents.size()));
      append_le(v, static_cast<std::uint16_t>(e.name.size()));
      append_le<std::uint16_t>(v, 0);  // extra length
    };
    append_le<std::uint32_t>(out, 0x04034b50);
    append_le<std::uint16_t>(out, 20);
    common(out);
    io::detail::append_text(out, e.name);
    out.insert(out.end(), stored.begin(), stored.end());

    append_le<std::uint32_t>(directory, 0x02014b50);
    append_le<std::uint32_t>(directory, 0x00140014);  // versions made by, needed
    common(directory);
    append_le<std::uint16_t>(directory, 0);  // comment length
    append_le<std::uint16_t>(directory, 0);  // disk
    append_le<std::uint16_t>(directory, 0);  // internal attributes
    append_le<std::uint32_t>(directory, 0);  // external attributes
    append_le(directory, offset);
    io::detail::append_text(directory, e.name);
  }
  const auto directory_offset = static_cast<std::uint32_t>(out.size());
  out.insert(out.end(), directory.begin(), directory.end());
  append_le<std::uint32_t>(out, 0x06054b50);
  append_le<std::uint32_t>(out, 0);  // disks
  append_le(out, static_cast<std::uint16_t>(entries.size()));
  append_le(out, static_cast<std::uint16_t>(entries.size()));
  append_le(out, static_cast<std::uint32_t>(directory.size()));
  append_le(out, directory_offset);
  append_le<std::uint16_t>(out, 0);  // comment length
  return out;
}

template <class T>
void put(std::vector<std::byte>& bytes, std::size_t at, T value) {
  REQUIRE(at + sizeof value <= bytes.size());
  std::memcpy(bytes.data() + at, &value, sizeof value);
}

// The bytes of a small valid .npy: int32 (2, 3), 0..5.
std::vector<std::byte> small_npy() {
  const std::vector<std::int32_t> values{0, 1, 2, 3, 4, 5};
  const std::vector<std::int64_t> shape{2, 3};
  const auto a = io::make_npy_array<std::int32_t>(shape, values);
  auto bytes = io::detail::npy_header_bytes(a.type, a.shape);
  bytes.insert(bytes.end(), a.data.begin(), a.data.end());
  return bytes;
}

void check_equal(const io::npy_array& a, const sphereocc::test::oracle_array& expected,
                 const std::vector<std::int64_t>& shape) {
  CHECK(std::ranges::equal(a.shape, shape));
  const auto* p = reinterpret_cast<const std::byte*>(expected.bytes.data());
  CHECK(a.data == std::vector<std::byte>(p, p + expected.bytes.size()));
}

}  // namespace

TEST_CASE("read_npz reads numpy's stored, deflated and zip64 archives") {
  const int seed = 7;
  INFO("oracle seed " << seed);
  sphereocc::test::scratch_dir dir;
  const auto oracle = sphereocc::test::run_oracle_into("io_npz_oracle.py", seed, dir);
  for (const char* file : {"stored.npz", "deflated.npz", "zip64.npz"}) {
    INFO("archive " << file);
    const auto arrays = io::read_npz(dir / file);
    CHECK(arrays.size() == 8);
    for (const auto& [key, a] : arrays) {
      INFO("member " << key);
      check_equal(a, oracle.at(key), oracle.at("shape_" + key).as<std::int64_t>());
      CHECK(a.source == (dir / file).string() + ":" + key);
    }
    CHECK(arrays.at("a_b1").type == sphereocc::dtype::boolean);
    CHECK(arrays.at("a_f8").shape.rank() == 0);
    CHECK(arrays.at("a_fortran").shape.rank() == 2);  // read from Fortran order
  }
}

TEST_CASE("parse_npz reads an empty archive and archives built here") {
  CHECK(io::parse_npz(build_zip({}), "empty.npz").empty());
  const auto arrays =
      io::parse_npz(build_zip({{"x.npy", small_npy(), false}, {"d/y.npy", small_npy(), true}}), "two.npz");
  REQUIRE(arrays.size() == 2);
  CHECK(arrays.at("d/y").values<std::int32_t>()[5] == 5);
  CHECK(arrays.at("x").shape == sphereocc::shape{2, 3});
}

TEST_CASE("parse_npz rejects hostile archives with a clear error") {
  const auto npy = small_npy();
  const std::size_t c = npy.size();  // stored: compressed size = npy size
  const std::size_t directory = 35 + c, end = directory + 51;
  const auto stored = build_zip({{"a.npy", npy, false}});
  std::vector<sphereocc::test::bad_input<io::npz_limits>> cases;
  const auto mutated = [&](const char* what, const char* fragment, auto&& change) {
    auto bytes = stored;
    change(bytes);
    cases.push_back({what, std::move(bytes), fragment});
  };

  cases.push_back({"empty file", "", "too short for an end of central directory"});
  cases.push_back({"not a zip", std::vector<std::byte>(100, std::byte{'x'}), "no end of central directory record"});
  cases.push_back({"a bare .npy", npy, "no end of central directory record"});
  cases.push_back({"truncated archive", {stored.begin(), stored.end() - 10}, "no end of central directory record"});
  mutated("comment length past the end", "no end of central directory record",
          [&](auto& b) { put<std::uint16_t>(b, end + 20, 5); });
  mutated("multi-disk", "multi-disk archives", [&](auto& b) { put<std::uint16_t>(b, end + 4, 1); });
  mutated("central directory past the end", "central directory runs past",
          [&](auto& b) { put<std::uint32_t>(b, end + 16, 0x7fffffff); });
  mutated("central directory offset overflow", "central directory runs past",
          [&](auto& b) { put<std::uint32_t>(b, end + 12, 0xfffffff0); });
  mutated("too many entries", "cannot hold the 65534 entries",
          [&](auto& b) { put<std::uint16_t>(b, end + 8, 0xfffe), put<std::uint16_t>(b, end + 10, 0xfffe); });
  mutated("saturated entries without zip64", "zip64 end of central directory locator missing",
          [&](auto& b) { put<std::uint16_t>(b, end + 8, 0xffff), put<std::uint16_t>(b, end + 10, 0xffff); });
  mutated("bad directory signature", "bad central directory entry signature",
          [&](auto& b) { put<std::uint32_t>(b, directory, 0x12345678); });
  mutated("bytes after the last entry", "1 bytes after its last entry", [&](auto& b) {
    b.insert(b.begin() + static_cast<std::ptrdiff_t>(end), std::byte{0});
    put<std::uint32_t>(b, end + 1 + 12, 52);
  });
  mutated("local header offset past the directory", "local header of member 'a.npy' runs past",
          [&](auto& b) { put<std::uint32_t>(b, directory + 42, static_cast<std::uint32_t>(directory)); });
  mutated("bad local signature", "bad local header signature", [&](auto& b) { put<std::uint32_t>(b, 0, 0); });
  mutated("local name differs", "local header names another member", [&](auto& b) { b[30] = std::byte{'b'}; });
  mutated("local method differs", "disagrees on the compression method", [&](auto& b) { put<std::uint16_t>(b, 8, 8); });
  mutated("data past the directory", "data of member 'a.npy' runs past", [&](auto& b) {
    put<std::uint32_t>(b, directory + 20, static_cast<std::uint32_t>(c + 1));
    put<std::uint32_t>(b, directory + 24, static_cast<std::uint32_t>(c + 1));
  });
  mutated("stored sizes differ", "stored member with different sizes",
          [&](auto& b) { put<std::uint32_t>(b, directory + 24, static_cast<std::uint32_t>(c - 1)); });
  mutated("encrypted", "encrypted members are not supported",
          [&](auto& b) { put<std::uint16_t>(b, directory + 8, 1); });
  mutated("bzip2", "compression method 12 is not supported",
          [&](auto& b) { put<std::uint16_t>(b, 8, 12), put<std::uint16_t>(b, directory + 10, 12); });
  mutated("CRC mismatch", "member 'a.npy': CRC-32 mismatch", [&](auto& b) { b[35 + c - 1] ^= std::byte{1}; });
  mutated("declared size over the member cap", "over the limit of 1073741824", [&](auto& b) {
    put<std::uint16_t>(b, 8, 8), put<std::uint16_t>(b, directory + 10, 8);
    put<std::uint32_t>(b, directory + 24, 0x80000000u);
  });
  {
    auto bad_npy = npy;
    bad_npy[22] = std::byte{'x'};  // the descr becomes '<x4'
    cases.push_back({"bad member contents", build_zip({{"a.npy", bad_npy, false}}),
                     "member 'a.npy': npy header: unsupported descr '<x4'"});
  }

  // Zip bomb: 16 MiB of zeros deflate to a few KiB; the member claims 1000 bytes.
  {
    const std::vector<std::byte> zeros(16 << 20);
    auto bomb = build_zip({{"a.npy", zeros, true}});
    const std::size_t bomb_directory = 35 + raw_deflate(zeros).size();
    put<std::uint32_t>(bomb, 22, 1000);
    put<std::uint32_t>(bomb, bomb_directory + 24, 1000);
    cases.push_back({"zip bomb", bomb, "inflates to more than 1000 bytes"});
    cases.push_back({"total over the cap",
                     build_zip({{"a.npy", npy, false}, {"b.npy", npy, true}}),
                     "over the limit of 300 (npz_limits::max_total_bytes)",
                     {1 << 20, 300}});
  }
  {  // Deflate streams: cut short, and followed by garbage.
    auto deflated = build_zip({{"a.npy", npy, true}});
    const std::size_t size = raw_deflate(npy).size(), d = 35 + size;
    auto cut = deflated;
    cut.erase(cut.begin() + static_cast<std::ptrdiff_t>(35 + size - 4),
              cut.begin() + static_cast<std::ptrdiff_t>(35 + size));
    put<std::uint32_t>(cut, 18, static_cast<std::uint32_t>(size - 4));
    put<std::uint32_t>(cut, d - 4 + 20, static_cast<std::uint32_t>(size - 4));
    put<std::uint32_t>(cut, d - 4 + 51 + 16, static_cast<std::uint32_t>(d - 4));
    cases.push_back({"deflate stream cut short", cut, "deflate stream ends early"});
    auto garbage = deflated;
    garbage.insert(garbage.begin() + static_cast<std::ptrdiff_t>(d), std::byte{0x55});
    put<std::uint32_t>(garbage, 18, static_cast<std::uint32_t>(size + 1));
    put<std::uint32_t>(garbage, d + 1 + 20, static_cast<std::uint32_t>(size + 1));
    put<std::uint32_t>(garbage, d + 1 + 51 + 16, static_cast<std::uint32_t>(d + 1));
    cases.push_back({"garbage after the deflate stream", garbage, "1 bytes follow the end of the deflate stream"});
    auto corrupt = deflated;
    corrupt[35] = std::byte{0xff};  // block type 3 does not exist
    cases.push_back({"corrupt deflate stream", corrupt, "malformed deflate stream"});
  }
  {  // Two directory entries of one local header: overlapping members.
    auto twice = build_zip({{"a.npy", npy, false}, {"a.npy", npy, false}});
    const std::size_t second_entry = 2 * (35 + c) + 51;
    put<std::uint32_t>(twice, second_entry + 42, 0);
    cases.push_back({"overlapping members", twice, "members 'a.npy' and 'a.npy' overlap"});
  }
  cases.push_back({"duplicate members", build_zip({{"a.npy", npy, false}, {"a.npy", npy, true}}), "appears twice"});
  cases.push_back({"not a .npy member", build_zip({{"readme.txt", to_bytes("hello"), false}}), "not a .npy member"});
  cases.push_back({"truncated .npy member", build_zip({{"a.npy", {npy.begin(), npy.end() - 1}, true}}),
                   "member 'a.npy': data is 23 bytes, shorter"});

  sphereocc::test::require_rejected(cases, "bad.npz",
                                    [](const auto& c) { return io::parse_npz(c.bytes, "bad.npz", c.limits); });
}

TEST_CASE("read_npz names the file it cannot read") {
  sphereocc::test::scratch_dir dir;
  require_io_error([&] { (void)io::read_npz(dir / "missing.npz"); }, (dir / "missing.npz").string(), "cannot open");
  sphereocc::test::write_bytes(dir / "x.npz", to_bytes("PK\5\6"));
  require_io_error([&] { (void)io::read_npz(dir / "x.npz"); }, (dir / "x.npz").string(), "too short");
}
