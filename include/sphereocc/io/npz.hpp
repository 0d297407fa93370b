// NumPy .npz archives (numpy.savez and numpy.savez_compressed): reading.
//
// Format: a zip archive whose members are .npy files, stored (savez) or
// deflated (savez_compressed); numpy writes zip64 extra fields into every
// local header. Zip64 end records and extra fields are understood.
//
// Conventions of this library:
// - Members are returned by name without their ".npy" suffix, in a std::map.
//   A member not named *.npy, two members of the same name, an encrypted
//   member, a compression method other than stored (0) and deflate (8), and
//   multi-disk archives are rejected.
// - The archive is hostile until checked: every offset and size of the end
//   record, the central directory and the local headers is checked against
//   the file before it is used; member data must not overlap other members
//   or the central directory (overlapping members are how non-recursive zip
//   bombs multiply their output); each member's declared uncompressed size is
//   checked against npz_limits before anything is allocated, inflation never
//   writes past that size and fails if the stream would go on, and each
//   member's CRC-32 is checked.
// - Errors name the archive; those inside a member name the member too:
//   "<file>: member 'semantics.npy': <problem>". A member's npy_array has
//   source "<file>:<member name without .npy>".
// - Needs zlib: link ZLIB::ZLIB.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/detail/zlib.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"
#include "sphereocc/io/npy.hpp"

namespace sphereocc::io {

// Caps on what an archive may make the reader allocate, in uncompressed bytes.
struct npz_limits {
  std::uint64_t max_member_bytes = std::uint64_t{1} << 30;  // 1 GiB for one member
  std::uint64_t max_total_bytes = std::uint64_t{1} << 32;   // 4 GiB for all members together
};

namespace detail {

// One member as the central directory describes it.
struct zip_member {
  std::string name;
  std::uint16_t flags = 0;
  std::uint16_t method = 0;
  std::uint32_t crc = 0;
  std::uint64_t compressed = 0;
  std::uint64_t uncompressed = 0;
  std::uint64_t local_offset = 0;
  std::uint64_t data_offset = 0;  // from the local header
};

// The parser of one zip archive; every failure throws io_error naming it.
class zip_parser {
 public:
  zip_parser(std::span<const std::byte> bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  // Returns: the members, validated as the header comment of npz.hpp says.
  std::vector<zip_member> members(const npz_limits& limits) {
    const auto directory = find_directory();
    std::vector<zip_member> members = read_directory(directory);
    std::uint64_t total = 0;
    for (auto& m : members) {
      check_member(m, limits, total);
      read_local_header(m, directory.offset);
    }
    check_no_overlap(members);
    return members;
  }

  // Returns: the uncompressed bytes of `m` (a view for stored members,
  // `storage` holding them for deflated ones), CRC-checked.
  std::span<const std::byte> contents(const zip_member& m, std::vector<std::byte>& storage) const {
    const auto raw = bytes_.subspan(m.data_offset, m.compressed);
    std::span<const std::byte> contents = raw;
    if (m.method == 8) {
      storage.resize(m.uncompressed);
      const std::string problem = inflate_exact(raw, storage, deflate_format::raw);
      if (!problem.empty()) fail_member(m, problem);
      contents = storage;
    }
    if (crc32_of(contents) != m.crc) fail_member(m, "CRC-32 mismatch");
    return contents;
  }

  [[noreturn]] void fail_member(const zip_member& m, const std::string& problem) const {
    throw io_error(name_, "member '" + m.name + "': " + problem);
  }

 private:
  struct directory_location {
    std::uint64_t offset = 0, size = 0, entries = 0;
  };

  [[noreturn]] void fail(const std::string& problem) const { throw io_error(name_, problem); }

  std::uint16_t u16(std::uint64_t at) const { return load_le<std::uint16_t>(bytes_.data() + at); }
  std::uint32_t u32(std::uint64_t at) const { return load_le<std::uint32_t>(bytes_.data() + at); }
  std::uint64_t u64(std::uint64_t at) const { return load_le<std::uint64_t>(bytes_.data() + at); }

  // Fails unless [offset, offset + length) lies within [0, limit).
  void require_within(std::uint64_t offset, std::uint64_t length, std::uint64_t limit, const std::string& what) const {
    const auto end = checked_add(offset, length);
    if (!end || *end > limit) fail(what + " runs past its bounds (offset " + std::to_string(offset) + ")");
  }

  directory_location find_directory() const {
    constexpr std::size_t record = 22, max_comment = 65535;
    if (bytes_.size() < record) fail("not a zip archive: too short for an end of central directory record");
    const std::size_t lowest = bytes_.size() > record + max_comment ? bytes_.size() - record - max_comment : 0;
    std::optional<std::size_t> end_record;
    for (std::size_t at = bytes_.size() - record;; --at) {
      if (u32(at) == 0x06054b50 && u16(at + 20) == bytes_.size() - at - record) {
        end_record = at;
        break;
      }
      if (at == lowest) break;
    }
    if (!end_record) fail("not a zip archive: no end of central directory record");
    const std::size_t at = *end_record;
    if (u16(at + 4) != 0 || u16(at + 6) != 0 || u16(at + 8) != u16(at + 10))
      fail("multi-disk archives are not supported");
    directory_location d{u32(at + 16), u32(at + 12), u16(at + 10)};
    std::uint64_t limit = at;  // the directory ends before the end records
    // As Python's zipfile, prefer the zip64 end record whenever its locator is there.
    const bool zip64 = at >= 20 && u32(at - 20) == 0x07064b50;
    if (!zip64 && (d.entries == 0xffff || d.size == 0xffffffff || d.offset == 0xffffffff)) {
      fail("zip64 end of central directory locator missing");
    }
    if (zip64) {
      if (u32(at - 20 + 4) != 0 || u32(at - 20 + 16) > 1) fail("multi-disk archives are not supported");
      const std::uint64_t record64 = u64(at - 20 + 8);
      require_within(record64, 56, at - 20, "zip64 end of central directory record");
      if (u32(record64) != 0x06064b50) fail("bad zip64 end of central directory signature");
      if (u32(record64 + 16) != 0 || u32(record64 + 20) != 0 || u64(record64 + 24) != u64(record64 + 32)) {
        fail("multi-disk archives are not supported");
      }
      d = {u64(record64 + 48), u64(record64 + 40), u64(record64 + 32)};
      limit = record64;
    }
    require_within(d.offset, d.size, limit, "central directory");
    constexpr std::uint64_t entry_bytes = 46;
    if (d.entries > d.size / entry_bytes) {
      fail("central directory of " + std::to_string(d.size) + " bytes cannot hold the " + std::to_string(d.entries) +
           " entries it declares");
    }
    return d;
  }

  std::vector<zip_member> read_directory(const directory_location& d) const {
    std::vector<zip_member> members;
    members.reserve(d.entries);
    std::uint64_t at = d.offset;
    const std::uint64_t end = d.offset + d.size;
    for (std::uint64_t k = 0; k < d.entries; ++k) {
      require_within(at, 46, end, "central directory entry " + std::to_string(k));
      if (u32(at) != 0x02014b50) fail("bad central directory entry signature (entry " + std::to_string(k) + ")");
      const std::uint64_t name_length = u16(at + 28), extra_length = u16(at + 30), comment_length = u16(at + 32);
      require_within(at + 46, name_length + extra_length + comment_length, end,
                     "central directory entry " + std::to_string(k));
      zip_member m;
      m.flags = u16(at + 8);
      m.method = u16(at + 10);
      m.crc = u32(at + 16);
      m.compressed = u32(at + 20);
      m.uncompressed = u32(at + 24);
      m.local_offset = u32(at + 42);
      m.name = std::string(as_chars(bytes_.subspan(at + 46, name_length)));
      if (u16(at + 34) != 0) fail("multi-disk archives are not supported");
      read_zip64_extra(m, bytes_.subspan(at + 46 + name_length, extra_length));
      members.push_back(std::move(m));
      at += 46 + name_length + extra_length + comment_length;
    }
    if (at != end) fail("central directory has " + std::to_string(end - at) + " bytes after its last entry");
    return members;
  }

  // Replaces the 32-bit fields saturated at 0xffffffff by their zip64 values.
  void read_zip64_extra(zip_member& m, std::span<const std::byte> extra) const {
    std::uint64_t* const fields[] = {&m.uncompressed, &m.compressed, &m.local_offset};
    const bool needed = std::any_of(std::begin(fields), std::end(fields), [](auto* f) { return *f == 0xffffffff; });
    if (!needed) return;
    for (std::size_t at = 0; at + 4 <= extra.size();) {
      const auto id = load_le<std::uint16_t>(extra.data() + at);
      const std::size_t size = load_le<std::uint16_t>(extra.data() + at + 2);
      if (at + 4 + size > extra.size()) break;
      if (id == 0x0001) {
        std::size_t field_at = at + 4;
        for (auto* f : fields) {
          if (*f != 0xffffffff) continue;
          if (field_at + 8 > at + 4 + size) fail_member(m, "zip64 extra field too short");
          *f = load_le<std::uint64_t>(extra.data() + field_at);
          field_at += 8;
        }
        return;
      }
      at += 4 + size;
    }
    fail_member(m, "zip64 extra field missing");
  }

  void check_member(const zip_member& m, const npz_limits& limits, std::uint64_t& total) const {
    if (m.flags & 0x41) fail_member(m, "encrypted members are not supported");
    if (m.method != 0 && m.method != 8) {
      fail_member(m, "compression method " + std::to_string(m.method) + " is not supported (only stored and deflate)");
    }
    if (m.method == 0 && m.compressed != m.uncompressed) fail_member(m, "stored member with different sizes");
    if (m.uncompressed > limits.max_member_bytes) {
      fail_member(m, "declares " + std::to_string(m.uncompressed) + " uncompressed bytes, over the limit of " +
                         std::to_string(limits.max_member_bytes) + " (npz_limits::max_member_bytes)");
    }
    const auto sum = checked_add(total, m.uncompressed);
    total = sum.value_or(std::numeric_limits<std::uint64_t>::max());
    if (total > limits.max_total_bytes || !sum) {
      fail_member(m, "brings the archive to " + std::to_string(total) + " uncompressed bytes, over the limit of " +
                         std::to_string(limits.max_total_bytes) + " (npz_limits::max_total_bytes)");
    }
  }

  void read_local_header(zip_member& m, std::uint64_t directory_offset) const {
    require_within(m.local_offset, 30, directory_offset, "local header of member '" + m.name + "'");
    const std::uint64_t at = m.local_offset;
    if (u32(at) != 0x04034b50) fail_member(m, "bad local header signature");
    const std::uint64_t name_length = u16(at + 26), extra_length = u16(at + 28);
    require_within(at + 30, name_length + extra_length, directory_offset, "local header of member '" + m.name + "'");
    if (as_chars(bytes_.subspan(at + 30, name_length)) != m.name) fail_member(m, "local header names another member");
    if (u16(at + 8) != m.method) fail_member(m, "local header disagrees on the compression method");
    m.data_offset = at + 30 + name_length + extra_length;
    require_within(m.data_offset, m.compressed, directory_offset, "data of member '" + m.name + "'");
  }

  void check_no_overlap(std::vector<zip_member> members) const {
    std::sort(members.begin(), members.end(),
              [](const auto& a, const auto& b) { return a.local_offset < b.local_offset; });
    for (std::size_t k = 1; k < members.size(); ++k) {
      if (members[k].local_offset < members[k - 1].data_offset + members[k - 1].compressed) {
        fail("members '" + members[k - 1].name + "' and '" + members[k].name + "' overlap");
      }
    }
  }

  std::span<const std::byte> bytes_;
  const std::string& name_;
};

}  // namespace detail

// Parses a whole .npz archive held in memory; `name` names it in errors.
// Returns: every member, by name without ".npy".
// Throws: io_error as the header comment says: "<name>: <problem>" for the
// archive, "<name>: member '<m>': <problem>" for a member, including every
// error of parse_npy inside a member.
inline std::map<std::string, npy_array> parse_npz(std::span<const std::byte> bytes, const std::string& name,
                                                  const npz_limits& limits = {}) {
  detail::zip_parser zip(bytes, name);
  const auto members = zip.members(limits);
  std::map<std::string, npy_array> arrays;
  for (const auto& m : members) {
    constexpr std::string_view suffix = ".npy";
    if (!std::string_view(m.name).ends_with(suffix)) zip.fail_member(m, "not a .npy member");
    const std::string key = m.name.substr(0, m.name.size() - suffix.size());
    if (arrays.contains(key)) zip.fail_member(m, "appears twice");
    std::vector<std::byte> storage;
    const auto contents = zip.contents(m, storage);
    try {
      auto array = parse_npy(contents, name);
      array.source = name + ":" + key;
      arrays.emplace(key, std::move(array));
    } catch (const io_error& e) {
      zip.fail_member(m, e.problem());
    }
  }
  return arrays;
}

// Reads a .npz archive (memory-mapped while it is parsed).
// Returns, Throws: as parse_npz, with the path as the name; also io_error
// when the file cannot be opened or is not a regular file.
inline std::map<std::string, npy_array> read_npz(const std::filesystem::path& path, const npz_limits& limits = {}) {
  const mapped_file file(path);
  return parse_npz(file.bytes(), path.string(), limits);
}

}  // namespace sphereocc::io
