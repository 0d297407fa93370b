// safetensors weight files (huggingface/safetensors): a memory-mapped reader
// and a writer.
//
// Format: N, a little-endian uint64; N bytes of UTF-8 JSON, an object
//   {"<tensor>": {"dtype": "F32", "shape": [2, 3], "data_offsets": [begin, end]},
//    ..., "__metadata__": {"<key>": "<string>", ...}}
// then the data section; offsets are relative to its start, elements are
// little-endian in C order. The tensors must tile the data section exactly,
// without gaps, overlaps or trailing bytes.
//
// The reader validates as upstream's Rust crate does (safetensors/src/tensor.rs:
// SafeTensors::read_metadata, then Metadata::validate), in the same order; the
// problem in each io_error message is upstream's error text, with details.
// docs/io.md maps each check to the upstream rule it mirrors. Where serde's
// data model makes upstream laxer than the format's own README, this reader
// is stricter (docs/io.md lists it): duplicate keys at any level are
// rejected (the README disallows them; serde keeps the last), a tensor entry
// must be a JSON object, and a dtype a JSON string. Unknown fields inside a
// tensor entry are ignored, as upstream ignores them; "__metadata__": null
// means no metadata, as upstream.
//
// Zero-copy: read_safetensors maps the file; a tensor whose data address is a
// multiple of its element size (1, 2, 4 or 8 bytes) is a view into the
// mapping; any other is copied once into storage the safetensors_file owns,
// aligned, and its view points there (copied_bytes() says how much). Files
// from the reference writer and from write_safetensors are always aligned:
// the header is padded to a multiple of 8 and tensors are ordered by
// decreasing element size.
//
// Values are not checked (NaN and Inf load as stored) except BOOL, whose
// bytes must be 0 or 1 when read as C++ bool.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "sphereocc/core/dtype.hpp"
#include "sphereocc/core/shape.hpp"
#include "sphereocc/detail/json_reader.hpp"
#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"

namespace sphereocc::io {
namespace detail {
using sphereocc::detail::append_json_string;
using sphereocc::detail::find_invalid_utf8;
using sphereocc::detail::json_error;
using sphereocc::detail::json_reader;
}  // namespace detail

// The element types of safetensors files with their header names, in
// upstream's order of its Dtype enum (the writer sorts tensors by it,
// latest first: upstream orders by alignment that way).
inline constexpr std::array<std::pair<dtype, std::string_view>, 22> safetensors_dtypes{{
    {dtype::boolean, "BOOL"},
    {dtype::f4_e2m1, "F4"},
    {dtype::f6_e2m3, "F6_E2M3"},
    {dtype::f6_e3m2, "F6_E3M2"},
    {dtype::u8, "U8"},
    {dtype::i8, "I8"},
    {dtype::f8_e5m2, "F8_E5M2"},
    {dtype::f8_e4m3, "F8_E4M3"},
    {dtype::f8_e8m0, "F8_E8M0"},
    {dtype::f8_e4m3fnuz, "F8_E4M3FNUZ"},
    {dtype::f8_e5m2fnuz, "F8_E5M2FNUZ"},
    {dtype::i16, "I16"},
    {dtype::u16, "U16"},
    {dtype::f16, "F16"},
    {dtype::bf16, "BF16"},
    {dtype::i32, "I32"},
    {dtype::u32, "U32"},
    {dtype::f32, "F32"},
    {dtype::c64, "C64"},
    {dtype::f64, "F64"},
    {dtype::i64, "I64"},
    {dtype::u64, "U64"},
}};

namespace detail {
// Returns: the position of `type` in safetensors_dtypes (every dtype has one).
constexpr std::size_t safetensors_rank(dtype type) noexcept {
  std::size_t k = 0;
  while (k + 1 < safetensors_dtypes.size() && safetensors_dtypes[k].first != type) ++k;
  return k;
}
}  // namespace detail

// Returns: the header name of `type`: "BOOL", "F32", "BF16", ...
constexpr std::string_view safetensors_name(dtype type) noexcept {
  return safetensors_dtypes[detail::safetensors_rank(type)].second;
}

// Returns: the dtype called `name` in a header, if there is one (case matters).
constexpr std::optional<dtype> safetensors_dtype_from_name(std::string_view name) noexcept {
  for (const auto& [type, n] : safetensors_dtypes)
    if (n == name) return type;
  return std::nullopt;
}

// The C++ types that view tensor data directly: every dtype_element.
template <class T>
concept safetensors_element = dtype_element<T>;

// The largest header the reader accepts and the writer writes (upstream's MAX_HEADER_SIZE).
inline constexpr std::uint64_t max_safetensors_header_bytes = 100'000'000;

// One tensor: what a header entry says plus its bytes. The reader's views
// point into the mapping or into the file object's aligned copies; the
// writer takes views of the caller's memory.
struct tensor_view {
  std::string name;
  sphereocc::dtype dtype = sphereocc::dtype::f32;
  sphereocc::shape shape;  // [] for a scalar; a 0 makes the tensor empty
  std::span<const std::byte> data;
  std::string file;  // the file it was read from, for messages (empty for the writer's input)

  // Returns: the number of elements (1 for rank 0).
  std::uint64_t size() const noexcept { return static_cast<std::uint64_t>(shape.numel()); }

  // Returns: the elements as T.
  // Throws: io_error naming the file and tensor when T is not the tensor's
  // dtype, or when T is bool and a byte is neither 0 nor 1.
  template <safetensors_element T>
  std::span<const T> values() const {
    const auto fail = [&](const std::string& problem) { throw io_error(file, "tensor '" + name + "' " + problem); };
    if (dtype_of<T> != dtype) {
      fail("is " + std::string(safetensors_name(dtype)) + ", not " + std::string(safetensors_name(dtype_of<T>)));
    }
    if constexpr (std::same_as<T, bool>) {
      if (std::any_of(data.begin(), data.end(), [](std::byte b) { return b > std::byte{1}; })) {
        fail("holds a BOOL byte other than 0 or 1");
      }
    }
    return {reinterpret_cast<const T*>(data.data()), data.size() / sizeof(T)};
  }
};

namespace detail {

// Returns: the byte size of a tensor of `type` and `shape`, or upstream's
// error text: ValidationOverflow when elements · bits overflow 64 bits,
// MisalignedSlice when the bits are not whole bytes.
template <class Extent>
std::pair<std::uint64_t, std::string> tensor_bytes(dtype type, std::span<const Extent> shape) {
  std::optional<std::uint64_t> elements = 1;
  for (const auto d : shape) {
    if (elements) elements = checked_mul(*elements, static_cast<std::uint64_t>(d));
  }
  const auto bits = elements ? checked_mul(*elements, dtype_bits(type)) : std::nullopt;
  if (!bits) return {0, "overflow computing buffer size from shape and/or element type"};
  if (*bits % 8 != 0) return {0, "misaligned slice: " + std::to_string(*bits) + " bits are not whole bytes"};
  return {*bits / 8, {}};
}

// A header entry before validation.
// Extents stay uint64 (upstream's usize) until validated.
struct safetensors_entry {
  std::string name;
  sphereocc::dtype dtype = sphereocc::dtype::f32;
  std::vector<std::uint64_t> shape;
  std::uint64_t begin = 0, end = 0;
};

struct safetensors_header {
  std::vector<safetensors_entry> entries;
  std::map<std::string, std::string> metadata;
};

// Interprets the header JSON as upstream's HashMetadata (see the top comment).
// Throws: json_error.
inline safetensors_header parse_safetensors_json(std::string_view text) {
  json_reader json(text);
  safetensors_header header;
  std::map<std::string, std::size_t, std::less<>> seen;
  bool seen_metadata = false;
  json.read_object(0, [&](const std::string& key) {
    if (key == "__metadata__") {
      if (seen_metadata) json.fail("duplicate field `__metadata__`");
      seen_metadata = true;
      if (json.read_null()) return;
      json.read_object(1, [&](const std::string& meta_key) {
        if (header.metadata.contains(meta_key)) json.fail("duplicate key `" + meta_key + "` in __metadata__");
        header.metadata.emplace(meta_key, json.read_string());
      });
      return;
    }
    if (!seen.emplace(key, header.entries.size()).second) json.fail("duplicate key `" + key + "`");
    safetensors_entry entry{key, {}, {}, 0, 0};
    bool has_dtype = false, has_shape = false, has_offsets = false;
    const auto once = [&](bool& has, const char* field) {
      if (has) json.fail(std::string("duplicate field `") + field + "`");
      has = true;
    };
    json.read_object(1, [&](const std::string& field) {
      if (field == "dtype") {
        once(has_dtype, "dtype");
        const std::string name = json.read_string();
        const auto type = safetensors_dtype_from_name(name);
        if (!type) json.fail("unknown variant `" + name + "` for dtype");
        entry.dtype = *type;
      } else if (field == "shape") {
        once(has_shape, "shape");
        json.read_array(2, [&] { entry.shape.push_back(json.read_u64()); });
      } else if (field == "data_offsets") {
        once(has_offsets, "data_offsets");
        std::size_t count = 0;
        json.read_array(2, [&] {
          if (count == 2) json.fail("invalid length, expected a tuple of size 2");
          (count++ == 0 ? entry.begin : entry.end) = json.read_u64();
        });
        if (count != 2) json.fail("invalid length " + std::to_string(count) + ", expected a tuple of size 2");
      } else {
        json.skip_value(2);
      }
    });
    for (const auto& [has, field] : std::array<std::pair<bool, const char*>, 3>{
             {{has_dtype, "dtype"}, {has_shape, "shape"}, {has_offsets, "data_offsets"}}}) {
      if (!has) json.fail(std::string("missing field `") + field + "` of tensor `" + key + "`");
    }
    header.entries.push_back(std::move(entry));
  });
  json.expect_end();
  return header;
}

// Returns: line and column (from 1) of byte `offset` of `text`, as serde_json reports positions.
inline std::string json_position(std::string_view text, std::size_t offset) {
  const auto before = text.substr(0, offset);
  const auto line = 1 + std::count(before.begin(), before.end(), '\n');
  const auto last_newline = before.rfind('\n');
  const auto column = last_newline == std::string_view::npos ? offset + 1 : offset - last_newline;
  return "line " + std::to_string(line) + " column " + std::to_string(column);
}

}  // namespace detail

// A parsed safetensors file: its tensors (ordered by data offset), metadata,
// and whatever keeps their bytes alive (the mapping, aligned copies).
// Moving it keeps every view valid.
class safetensors_file {
 public:
  const std::string& name() const noexcept { return name_; }
  // Returns: the tensors in the order of their data offsets.
  const std::vector<tensor_view>& tensors() const noexcept { return tensors_; }
  const std::map<std::string, std::string>& metadata() const noexcept { return metadata_; }
  // Returns: the bytes copied because their tensor was misaligned (0: all zero-copy).
  std::size_t copied_bytes() const noexcept { return copied_bytes_; }
  // mapped_file::release_resident for a file read by read_safetensors; no
  // effect on one parsed from memory. Every view stays valid.
  void release_resident() const noexcept {
    if (file_) file_->release_resident();
  }

  // Returns: the tensor called `tensor`, or nullptr.
  const tensor_view* find(std::string_view tensor) const {
    const auto it = index_.find(tensor);
    return it == index_.end() ? nullptr : &tensors_[it->second];
  }
  // Returns: the tensor called `tensor`.
  // Throws: io_error naming the file when there is none (TensorNotFound).
  const tensor_view& at(std::string_view tensor) const {
    if (const auto* t = find(tensor)) return *t;
    throw io_error(name_, "tensor `" + std::string(tensor) + "` not found");
  }

 private:
  friend safetensors_file parse_safetensors(std::span<const std::byte>, const std::string&);
  friend safetensors_file parse_safetensors(std::vector<std::byte>&&, const std::string&);
  friend safetensors_file read_safetensors(const std::filesystem::path&);

  std::string name_;
  std::optional<mapped_file> file_;
  std::vector<std::byte> owned_;  // the buffer given to parse_safetensors by value
  std::vector<std::vector<std::byte>> copies_;
  std::size_t copied_bytes_ = 0;
  std::vector<tensor_view> tensors_;
  std::map<std::string, std::size_t, std::less<>> index_;
  std::map<std::string, std::string> metadata_;
};

// Parses a whole safetensors file held in memory; `name` names it in errors.
// Returns: views into `bytes` (which must outlive the result; the overload
// below takes a vector over instead), except for misaligned tensors, which
// are copied.
// Throws: io_error "<name>: <problem>", checks in upstream's order: fewer
// than 8 bytes (header too small); N over max_safetensors_header_bytes
// (header too large); 8 + N past the end (invalid header length); a header
// that is not UTF-8 (invalid UTF-8 in header); JSON that is malformed or not
// of the header's shape, unknown dtypes and duplicate keys included (invalid
// JSON in header); offsets that do not start where the previous tensor ends,
// or end before they begin, in offset order (invalid offset for tensor);
// shape · dtype overflowing (overflow computing buffer size) or not whole
// bytes (misaligned slice); a byte range not matching shape · dtype (invalid
// shape, data type, or offset for tensor); data not ending exactly at the end
// of the file (incomplete metadata, file not fully covered).
inline safetensors_file parse_safetensors(std::span<const std::byte> bytes, const std::string& name) {
  const auto fail = [&](const std::string& problem) { throw io_error(name, problem); };
  if (bytes.size() < 8) fail("header too small: " + std::to_string(bytes.size()) + " bytes, the header length needs 8");
  const auto n = detail::load_le<std::uint64_t>(bytes.data());
  if (n > max_safetensors_header_bytes) {
    fail("header too large: " + std::to_string(n) + " bytes, over the limit of " +
         std::to_string(max_safetensors_header_bytes));
  }
  if (n > bytes.size() - 8) {
    fail("invalid header length: " + std::to_string(n) + " bytes run past the end of the file (" +
         std::to_string(bytes.size()) + " bytes)");
  }
  const std::string_view text = detail::as_chars(bytes.subspan(8, n));
  if (const auto bad = detail::find_invalid_utf8(text)) fail("invalid UTF-8 in header at byte " + std::to_string(*bad));
  detail::safetensors_header header;
  try {
    header = detail::parse_safetensors_json(text);
  } catch (const detail::json_error& e) {
    fail("invalid JSON in header: " + e.problem() + " at " + detail::json_position(text, e.offset().value_or(0)));
  }

  // Offset order; among equal offsets (empty tensors) by name, so that errors are reproducible.
  auto& entries = header.entries;
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    return std::tie(a.begin, a.end, a.name) < std::tie(b.begin, b.end, b.name);
  });
  std::uint64_t start = 0;
  for (const auto& e : entries) {
    if (e.begin != start || e.end < e.begin) {
      fail("invalid offset for tensor `" + e.name + "`: [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
           "], the previous tensor ends at " + std::to_string(start));
    }
    start = e.end;
    const auto [size, problem] = detail::tensor_bytes(e.dtype, std::span<const std::uint64_t>(e.shape));
    if (!problem.empty()) fail(problem + " for tensor `" + e.name + "`");
    if (e.end - e.begin != size) {
      fail("invalid shape, data type, or offset for tensor `" + e.name + "`: " +
           std::string(safetensors_name(e.dtype)) + " " + extents_text(std::span<const std::uint64_t>(e.shape)) +
           " needs " + std::to_string(size) + " bytes, the offsets give " + std::to_string(e.end - e.begin));
    }
    // What upstream accepts but a shape cannot hold: a rank over
    // max_shape_rank, or an extent over int64 in a tensor that another
    // extent of 0 makes empty (a non-empty one has fewer than 2^63 elements).
    if (e.shape.size() > max_shape_rank)
      fail("tensor `" + e.name + "` has rank " + std::to_string(e.shape.size()) + ", over the library's " +
           std::to_string(max_shape_rank));
    for (const auto d : e.shape)
      if (d > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail("tensor `" + e.name + "` has extent " + std::to_string(d) + ", over int64");
  }
  const std::uint64_t data_bytes = bytes.size() - 8 - n;
  if (start != data_bytes) {
    fail("incomplete metadata, file not fully covered: the tensors cover " + std::to_string(start) + " bytes of the " +
         std::to_string(data_bytes) + "-byte data section");
  }

  safetensors_file file;
  file.name_ = name;
  file.metadata_ = std::move(header.metadata);
  file.tensors_.reserve(entries.size());
  const auto data = bytes.subspan(8 + n);
  for (auto& e : entries) {
    std::span<const std::byte> view = data.subspan(e.begin, e.end - e.begin);
    const std::size_t align = std::max<std::size_t>(1, dtype_size(e.dtype));
    if (!view.empty() && reinterpret_cast<std::uintptr_t>(view.data()) % align != 0) {
      // operator new aligns to at least 16 bytes, more than any element needs.
      view = file.copies_.emplace_back(view.begin(), view.end());
      file.copied_bytes_ += view.size();
    }
    file.index_.emplace(e.name, file.tensors_.size());
    const std::vector<std::int64_t> extents(e.shape.begin(), e.shape.end());
    file.tensors_.push_back({std::move(e.name), e.dtype, shape(extents), view, name});
  }
  return file;
}

// Parses a safetensors file held in a buffer the result takes over, so that
// a temporary buffer cannot leave the views dangling.
// Returns, Throws: as parse_safetensors above.
inline safetensors_file parse_safetensors(std::vector<std::byte>&& bytes, const std::string& name) {
  std::vector<std::byte> owned = std::move(bytes);
  safetensors_file file = parse_safetensors(std::span<const std::byte>(owned), name);
  file.owned_ = std::move(owned);  // the views stay valid: a move keeps the vector's buffer
  return file;
}

// Maps a safetensors file and parses it.
// Returns: the file, its views into the mapping (zero-copy when aligned).
// Throws: io_error as parse_safetensors, with the path as the name; also when
// the file cannot be opened, is not a regular file or cannot be mapped.
inline safetensors_file read_safetensors(const std::filesystem::path& path) {
  mapped_file mapping(path);
  const auto bytes = mapping.bytes();
  safetensors_file file = parse_safetensors(bytes, path.string());
  file.file_ = std::move(mapping);  // the views stay valid: a move keeps the mapping's address
  return file;
}

namespace detail {

// The header (length and padded JSON) of a file of `tensors` and `metadata`,
// and the order in which their data follow it.
struct safetensors_layout {
  std::vector<std::byte> header;
  std::vector<std::size_t> order;
};

// Lays out a file as upstream's serialize does: tensors sorted by dtype,
// largest first, then by name; offsets back to back; "__metadata__" first
// (its keys in std::map order; upstream's HashMap order is arbitrary); the
// JSON as serde_json prints it, padded with spaces to a multiple of 8.
// Throws: io_error naming `name` when a tensor's data size does not match
// its dtype and shape (or they overflow or are not whole bytes), a name
// repeats or is "__metadata__", a name or metadata string is not UTF-8, or
// the header would exceed max_safetensors_header_bytes.
inline safetensors_layout layout_safetensors(std::span<const tensor_view> tensors,
                                             const std::map<std::string, std::string>& metadata,
                                             const std::string& name) {
  const auto fail = [&](const std::string& problem) { throw io_error(name, problem); };
  const auto require_utf8 = [&](const std::string& s, const char* what) {
    if (find_invalid_utf8(s)) fail(std::string(what) + " is not valid UTF-8");
  };
  safetensors_layout layout;
  layout.order.resize(tensors.size());
  std::iota(layout.order.begin(), layout.order.end(), std::size_t{0});
  std::sort(layout.order.begin(), layout.order.end(), [&](std::size_t a, std::size_t b) {
    const auto& x = tensors[a];
    const auto& y = tensors[b];
    const auto rx = safetensors_rank(x.dtype), ry = safetensors_rank(y.dtype);
    return rx != ry ? rx > ry : x.name < y.name;
  });

  std::string json = "{";
  if (!metadata.empty()) {
    json += "\"__metadata__\":{";
    for (const auto& [key, value] : metadata) {
      // Escaping only lengthens a string: fail before escaping one that cannot fit.
      if (json.size() + key.size() + value.size() > max_safetensors_header_bytes) fail("header too large");
      require_utf8(key, "a metadata key");
      require_utf8(value, "a metadata value");
      if (json.back() != '{') json += ',';
      append_json_string(json, key);
      json += ':';
      append_json_string(json, value);
    }
    json += '}';
  }
  std::uint64_t offset = 0;
  std::vector<const std::string*> names;
  for (const auto k : layout.order) {
    const auto& t = tensors[k];
    require_utf8(t.name, "a tensor name");
    if (t.name == "__metadata__") fail("a tensor cannot be called __metadata__");
    const auto [size, problem] = tensor_bytes(t.dtype, t.shape.dims());
    if (!problem.empty()) fail(problem + " for tensor `" + t.name + "`");
    if (size != t.data.size()) {
      fail("tensor `" + t.name + "` of type " + std::string(safetensors_name(t.dtype)) + " and shape " + t.shape.str() +
           " can't be created from " + std::to_string(t.data.size()) + " bytes");
    }
    names.push_back(&t.name);
    if (json.size() > 1) json += ',';
    append_json_string(json, t.name);
    // Appended piece by piece: `"literal" + std::string` trips GCC 12's -Wrestrict (PR 105329).
    json += ":{\"dtype\":\"";
    json += safetensors_name(t.dtype);
    json += "\",\"shape\":[";
    for (std::size_t d = 0; d < t.shape.rank(); ++d) {
      if (d) json += ',';
      json += std::to_string(t.shape[d]);
    }
    json += "],\"data_offsets\":[";
    json += std::to_string(offset);
    json += ',';
    json += std::to_string(offset + size);
    json += "]}";
    offset += size;
    if (json.size() > max_safetensors_header_bytes) fail("header too large");
  }
  std::sort(names.begin(), names.end(), [](const auto* a, const auto* b) { return *a < *b; });
  const auto repeated =
      std::adjacent_find(names.begin(), names.end(), [](const auto* a, const auto* b) { return *a == *b; });
  if (repeated != names.end()) fail("tensor name `" + **repeated + "` appears twice");
  json += '}';
  json.append((8 - json.size() % 8) % 8, ' ');
  if (json.size() > max_safetensors_header_bytes) fail("header too large");
  append_le(layout.header, static_cast<std::uint64_t>(json.size()));
  append_text(layout.header, json);
  return layout;
}

}  // namespace detail

// Returns: the bytes of a safetensors file holding `tensors` and `metadata`,
// exactly as upstream's serialize would write them (see layout_safetensors).
// Throws: io_error naming `name` as write_safetensors.
inline std::vector<std::byte> serialize_safetensors(std::span<const tensor_view> tensors,
                                                    const std::map<std::string, std::string>& metadata = {},
                                                    const std::string& name = "safetensors") {
  auto layout = detail::layout_safetensors(tensors, metadata, name);
  std::vector<std::byte> out = std::move(layout.header);
  for (const auto k : layout.order) out.insert(out.end(), tensors[k].data.begin(), tensors[k].data.end());
  return out;
}

// Writes `tensors` and `metadata` as a safetensors file, through a temporary
// file renamed over `path` (so tensors viewing a mapping of `path` itself
// stay valid while it is rewritten). The tensors' `file` fields are ignored.
// Throws: io_error naming the file when a tensor's data size does not match
// its dtype and shape, a name repeats or is "__metadata__", a name or
// metadata string is not UTF-8, the header would exceed 100 MB, or the file
// cannot be written; nothing is written then.
inline void write_safetensors(const std::filesystem::path& path, std::span<const tensor_view> tensors,
                              const std::map<std::string, std::string>& metadata = {}) {
  const auto layout = detail::layout_safetensors(tensors, metadata, path.string());
  std::vector<std::span<const std::byte>> pieces{layout.header};
  for (const auto k : layout.order) pieces.push_back(tensors[k].data);
  write_file(path, pieces);
}

}  // namespace sphereocc::io
