// NumPy .npy arrays: reading (format versions 1.0, 2.0, 3.0) and writing.
//
// Format (numpy.lib.format): the magic "\x93NUMPY", major and minor version
// bytes, the header length (uint16 LE in 1.0, uint32 LE in 2.0 and 3.0), then
// a Python dict literal {'descr': ..., 'fortran_order': ..., 'shape': (...)}
// padded with spaces and a newline, then the elements in C order (Fortran
// order, first axis fastest, when 'fortran_order' is True).
//
// Conventions of this library:
// - dtypes: numpy's u1, i4, i8, f4, f8 and b1, the ones the field's files
//   use, i.e. the library's u8, i32, i64, f32, f64 and bool (npy_dtypes,
//   core/dtype.hpp); any other descr and structured dtypes are rejected.
//   Fortran-order files are reordered to C order on reading.
// - Byte order: arrays in memory are little-endian (the host's order).
//   Big-endian files ('>i4', ...) are byteswapped on reading (our choice;
//   numpy reads them too). Writing always produces little-endian.
// - Element values are not checked: NaN, ±Inf and -0.0 are read and written
//   bit for bit. An empty array (a dimension 0) has no data bytes.
// - bool elements must be bytes 0 or 1; any other byte is rejected, since a
//   C++ bool holding it is undefined behaviour.
// - Limits: a header of at most max_npy_header_bytes (64 KiB; numpy's own
//   reader stops at 10000 bytes unless told otherwise), at most max_npy_rank
//   dimensions (32, NPY_MAXDIMS of numpy 1.x).
// - The header dict must have exactly the three keys, each once; shapes are
//   tuples of non-negative decimal integers (a one-element tuple needs its
//   trailing comma, as in Python); strings have no escapes.
// - Writing produces the bytes numpy.save produces: version 1.0, the same key
//   order, spacing, growth padding and 64-byte alignment of the data.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sphereocc/core/dtype.hpp"
#include "sphereocc/core/shape.hpp"
#include "sphereocc/io/detail/bytes.hpp"
#include "sphereocc/io/error.hpp"
#include "sphereocc/io/file.hpp"

namespace sphereocc::io {

// The element types .npy files may hold here, with numpy's descr codes
// (kind letter and byte count; the byte-order character is separate).
inline constexpr std::array<std::pair<dtype, std::string_view>, 6> npy_dtypes{{
    {dtype::u8, "u1"},
    {dtype::i32, "i4"},
    {dtype::i64, "i8"},
    {dtype::f32, "f4"},
    {dtype::f64, "f8"},
    {dtype::boolean, "b1"},
}};

// Returns: numpy's code of `type` ("u1", "f4", ...), empty when npy files here cannot hold it.
constexpr std::string_view npy_code(dtype type) noexcept {
  for (const auto& [t, code] : npy_dtypes)
    if (t == type) return code;
  return {};
}

// The C++ element types a .npy array holds.
template <class T>
concept npy_element = dtype_element<T> && !npy_code(dtype_of<T>).empty();

// The largest .npy header this library reads, in bytes (our choice).
inline constexpr std::size_t max_npy_header_bytes = 65536;
// The largest rank this library reads or writes (numpy 1.x's NPY_MAXDIMS).
inline constexpr std::size_t max_npy_rank = max_shape_rank;

// An n-dimensional array as stored in a .npy file.
// Invariant (of arrays returned by the readers): shape entries ≥ 0, rank ≤
// max_npy_rank, data.size() == size() · dtype_size(type), bool bytes are 0 or 1,
// type one of npy_dtypes.
struct npy_array {
  dtype type = dtype::u8;
  sphereocc::shape shape;
  std::vector<std::byte> data;  // C order, little-endian
  std::string source;           // the file or buffer it was read from, for messages

  // Returns: the number of elements, the product of shape (1 for rank 0).
  std::int64_t size() const noexcept { return shape.numel(); }

  // Returns: the elements as T, viewing data.
  // Throws: io_error naming `source` when T's dtype is not `type`.
  template <npy_element T>
  std::span<const T> values() const {
    check_type(dtype_of<T>);
    return {reinterpret_cast<const T*>(data.data()), data.size() / sizeof(T)};
  }
  template <npy_element T>
  std::span<T> values() {
    check_type(dtype_of<T>);
    return {reinterpret_cast<T*>(data.data()), data.size() / sizeof(T)};
  }

 private:
  void check_type(dtype wanted) const {
    if (wanted != type) {
      throw io_error(source.empty() ? std::string("npy_array") : source,
                     "holds " + std::string(name_of(type)) + " elements, not " + std::string(name_of(wanted)));
    }
  }
};

namespace detail {
// Returns: "(2, 3)", "(5,)" or "()", the Python tuple of a shape in a .npy header.
inline std::string python_tuple(std::span<const std::int64_t> shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

// Returns: the byte size of an array of `shape` with `item`-byte elements, or
// nothing when a dimension is negative or the size exceeds int64.
inline std::optional<std::uint64_t> shape_bytes(std::span<const std::int64_t> shape, std::size_t item) {
  std::uint64_t n = item;
  for (const auto d : shape) {
    const auto product = d < 0 ? std::nullopt : checked_mul(n, static_cast<std::uint64_t>(d));
    if (!product || *product > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      return std::nullopt;
    }
    n = *product;
  }
  return n;
}
}  // namespace detail

// Returns: an array of the given shape holding a copy of `values`.
// Throws: std::invalid_argument when a dimension is negative, the rank
// exceeds max_npy_rank or the shape's product is not values.size().
template <npy_element T>
npy_array make_npy_array(std::span<const std::int64_t> shape, std::span<const T> values) {
  const auto bytes = std::as_bytes(values);
  if (shape.size() > max_npy_rank || detail::shape_bytes(shape, sizeof(T)) != bytes.size()) {
    throw std::invalid_argument("make_npy_array: shape " + detail::python_tuple(shape) + " does not hold " +
                                std::to_string(values.size()) + " values");
  }
  npy_array a{dtype_of<T>, sphereocc::shape(shape), {}, {}};
  a.data.assign(bytes.begin(), bytes.end());
  return a;
}

namespace detail {

inline constexpr std::string_view npy_magic = "\x93NUMPY";

// What the header of a .npy file declares.
struct npy_header {
  dtype type = dtype::u8;
  bool big_endian = false;
  bool fortran_order = false;  // elements stored first axis fastest
  std::vector<std::int64_t> shape;
  std::size_t data_offset = 0;  // where the elements start in the file
  std::uint64_t data_bytes = 0;
};

// Returns: the dtype and byte order of a descr string such as "<f4" or "|b1".
inline std::optional<std::pair<dtype, bool>> parse_descr(std::string_view descr) {
  if (descr.size() != 3) return std::nullopt;
  const std::string_view code = descr.substr(1);
  const auto* it = std::find_if(npy_dtypes.begin(), npy_dtypes.end(), [&](const auto& c) { return c.second == code; });
  if (it == npy_dtypes.end()) return std::nullopt;
  const char order = descr[0];
  // One-byte types have no byte order: numpy writes '|', and '<' or '>' mean the same.
  if (dtype_size(it->first) == 1 && (order == '|' || order == '<' || order == '>')) return {{it->first, false}};
  if (order == '<' || order == '>') return {{it->first, order == '>'}};
  return std::nullopt;
}

// A cursor over the Python dict literal of a .npy header; every syntax error
// throws io_error naming the file.
class npy_literal_parser {
 public:
  npy_literal_parser(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  npy_header parse() {
    npy_header header;
    bool seen_descr = false, seen_order = false, seen_shape = false;
    skip_space();
    expect('{');
    skip_space();
    while (peek() != '}') {
      const std::string key = parse_string();
      skip_space();
      expect(':');
      skip_space();
      if (key == "descr") {
        mark(seen_descr, key);
        if (peek() != '\'' && peek() != '"') fail("'descr' is not a string (structured dtypes are not supported)");
        const std::string descr = parse_string();
        const auto parsed = parse_descr(descr);
        if (!parsed) fail("unsupported descr '" + descr + "' (supported: u1 i4 i8 f4 f8 b1, '<' or '>')");
        header.type = parsed->first;
        header.big_endian = parsed->second;
      } else if (key == "fortran_order") {
        mark(seen_order, key);
        const std::string_view order = parse_word();
        if (order != "False" && order != "True") fail("'fortran_order' is neither True nor False");
        header.fortran_order = order == "True";
      } else if (key == "shape") {
        mark(seen_shape, key);
        header.shape = parse_shape();
      } else {
        fail("unexpected key '" + key + "' in the header");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        skip_space();
      } else if (peek() != '}') {
        fail("expected ',' or '}' in the header dict");
      }
    }
    ++pos_;
    skip_space();
    if (pos_ != text_.size()) fail("unexpected characters after the header dict");
    const auto require = [&](bool seen, const char* key) {
      if (!seen) fail(std::string("missing key '") + key + "' in the header");
    };
    require(seen_descr, "descr");
    require(seen_order, "fortran_order");
    require(seen_shape, "shape");
    return header;
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const { throw io_error(name_, "npy header: " + problem); }

  char peek() const {
    if (pos_ >= text_.size()) fail("header ends inside the dict");
    return text_[pos_];
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "' at offset " + std::to_string(pos_));
    ++pos_;
  }
  void skip_space() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }
  void mark(bool& seen, const std::string& key) const {
    if (seen) fail("duplicate key '" + key + "' in the header");
    seen = true;
  }

  std::string parse_string() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a string at offset " + std::to_string(pos_));
    const auto end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    const std::string_view s = text_.substr(pos_ + 1, end - pos_ - 1);
    if (s.find('\\') != std::string_view::npos) fail("escape sequences in strings are not supported");
    if (s.find('\n') != std::string_view::npos) fail("newline inside a string");
    pos_ = end + 1;
    return std::string(s);
  }

  std::string_view parse_word() {
    const auto start = pos_;
    while (pos_ < text_.size() && std::isalpha(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(start, pos_ - start);
  }

  std::vector<std::int64_t> parse_shape() {
    std::vector<std::int64_t> shape;
    expect('(');
    skip_space();
    bool trailing_comma = false;
    while (peek() != ')') {
      if (shape.size() == max_npy_rank) fail("shape has more than " + std::to_string(max_npy_rank) + " dimensions");
      shape.push_back(parse_dimension());
      skip_space();
      trailing_comma = peek() == ',';
      if (trailing_comma) {
        ++pos_;
        skip_space();
      } else if (peek() != ')') {
        fail("expected ',' or ')' in the shape");
      }
    }
    ++pos_;
    if (shape.size() == 1 && !trailing_comma) fail("shape (n) is not a tuple: a one-element shape is written (n,)");
    return shape;
  }

  std::int64_t parse_dimension() {
    const bool negative = peek() == '-';
    if (negative) ++pos_;
    const auto start = pos_;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    const std::string_view digits = text_.substr(start, pos_ - start);
    if (digits.empty()) fail("expected a dimension at offset " + std::to_string(start));
    if (digits.size() > 1 && digits[0] == '0') fail("dimension " + std::string(digits) + " has leading zeros");
    if (negative) fail("negative dimension -" + std::string(digits));
    // 19 digits always fit in uint64; int64's maximum has 19 digits.
    std::uint64_t value = 0;
    for (const char c : digits.substr(0, 19)) value = value * 10 + static_cast<std::uint64_t>(c - '0');
    if (digits.size() > 19 || value > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail("dimension " + std::string(digits) + " exceeds int64");
    }
    return static_cast<std::int64_t>(value);
  }

  std::string_view text_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

// Returns: the validated header of the .npy bytes `bytes`; data_bytes is
// checked to equal the bytes after the header.
// Throws: io_error naming `name` on any malformation.
inline npy_header parse_npy_header(std::span<const std::byte> bytes, const std::string& name) {
  const std::string_view chars = as_chars(bytes);
  if (chars.substr(0, npy_magic.size()) != npy_magic) throw io_error(name, "bad magic: not an .npy file");
  if (bytes.size() < 8) throw io_error(name, "truncated before the .npy version");
  const auto major = static_cast<unsigned>(bytes[6]), minor = static_cast<unsigned>(bytes[7]);
  if (major < 1 || major > 3 || minor != 0) {
    throw io_error(name, "unsupported .npy version " + std::to_string(major) + "." + std::to_string(minor));
  }
  const std::size_t length_bytes = major == 1 ? 2 : 4;
  const std::size_t prefix = 8 + length_bytes;
  if (bytes.size() < prefix) throw io_error(name, "truncated before the .npy header length");
  const std::uint64_t header_length =
      major == 1 ? load_le<std::uint16_t>(bytes.data() + 8) : load_le<std::uint32_t>(bytes.data() + 8);
  if (header_length > max_npy_header_bytes) {
    throw io_error(name, "npy header of " + std::to_string(header_length) + " bytes exceeds the limit of " +
                             std::to_string(max_npy_header_bytes));
  }
  if (header_length > bytes.size() - prefix) {
    throw io_error(name, "npy header length " + std::to_string(header_length) + " runs past the end of the file (" +
                             std::to_string(bytes.size()) + " bytes)");
  }
  npy_header header = npy_literal_parser(chars.substr(prefix, header_length), name).parse();
  header.data_offset = prefix + header_length;

  const auto needed = shape_bytes(header.shape, dtype_size(header.type));
  if (!needed) throw io_error(name, "shape " + python_tuple(header.shape) + " overflows 64-bit sizes");
  const std::uint64_t bytes_needed = header.data_bytes = *needed;
  const std::uint64_t available = bytes.size() - header.data_offset;
  if (available != bytes_needed) {
    throw io_error(name, "data is " + std::to_string(available) + " bytes, " +
                             (available < bytes_needed ? "shorter" : "longer") + " than the " +
                             std::to_string(bytes_needed) + " bytes of shape " + python_tuple(header.shape) +
                             " and dtype " + std::string(npy_code(header.type)));
  }
  return header;
}

// Returns: the numpy.save header (magic to newline) of an array of `type` and `shape`.
inline std::vector<std::byte> npy_header_bytes(dtype type, const shape& shape) {
  constexpr std::size_t growth_axis_max_digits = 21, array_align = 64;
  const char order = dtype_size(type) == 1 ? '|' : '<';
  std::string dict = std::string("{'descr': '") + order + std::string(npy_code(type)) +
                     "', 'fortran_order': False, 'shape': " + python_tuple(shape.dims()) + ", }";
  // numpy's spare room for growing the first axis in place.
  if (shape.rank() > 0) dict.append(growth_axis_max_digits - std::to_string(shape[0]).size(), ' ');
  // Version 1.0 always suffices: with rank ≤ max_npy_rank the dict stays far
  // under the 65535 bytes of its uint16 length.
  const std::size_t unpadded = npy_magic.size() + 2 + 2 + dict.size() + 1;
  const std::size_t header_length = dict.size() + 1 + (array_align - unpadded % array_align);
  std::string text(npy_magic);
  text += '\1';
  text += '\0';
  text += static_cast<char>(header_length & 0xff);
  text += static_cast<char>(header_length >> 8);
  text += dict;
  text.append(header_length - dict.size() - 1, ' ');
  text += '\n';
  const auto bytes = std::as_bytes(std::span(text));
  return {bytes.begin(), bytes.end()};
}

// Returns: the elements of a Fortran-order array (first axis fastest) of
// `shape` and `item`-byte elements in C order (last axis fastest).
// Precondition: data holds exactly the shape's elements.
inline std::vector<std::byte> c_order_of_fortran(std::span<const std::byte> data,
                                                 const std::vector<std::int64_t>& shape, std::size_t item) {
  std::vector<std::byte> out(data.size());
  if (data.empty()) return out;
  const std::size_t rank = shape.size();
  std::vector<std::size_t> stride(rank), index(rank, 0);  // Fortran strides, in elements
  for (std::size_t k = 0, s = 1; k < rank; s *= static_cast<std::size_t>(shape[k]), ++k) stride[k] = s;
  std::size_t from = 0;  // the Fortran offset of `index`
  for (std::size_t to = 0; to < data.size(); to += item) {
    std::memcpy(out.data() + to, data.data() + from * item, item);
    // The next index in C order: bump the last axis, carrying leftwards.
    for (std::size_t k = rank; k-- > 0;) {
      if (++index[k] < static_cast<std::size_t>(shape[k])) {
        from += stride[k];
        break;
      }
      from -= (index[k] - 1) * stride[k];
      index[k] = 0;
    }
  }
  return out;
}

// Returns: the index of the first b1 byte that is neither 0 nor 1, if any.
inline std::optional<std::size_t> find_bad_bool(std::span<const std::byte> data) {
  const auto it = std::find_if(data.begin(), data.end(), [](std::byte b) { return b > std::byte(1); });
  if (it == data.end()) return std::nullopt;
  return static_cast<std::size_t>(it - data.begin());
}

}  // namespace detail

// Parses a whole .npy file held in memory; `name` names it in errors.
// Returns: the array, little-endian and in C order (a Fortran-order file is
// reordered), owning a copy of the elements.
// Throws: io_error "<name>: <problem>" on a bad magic, an unsupported version,
// a header longer than max_npy_header_bytes or running past the end, a header
// that is not a dict with exactly descr, fortran_order and shape, an
// unsupported descr, a negative dimension, more than
// max_npy_rank dimensions, a shape whose byte size overflows, data shorter or
// longer than the shape declares, or a b1 byte other than 0 or 1. Nothing is
// allocated before the sizes are checked against `bytes`.
inline npy_array parse_npy(std::span<const std::byte> bytes, const std::string& name) {
  const auto header = detail::parse_npy_header(bytes, name);
  npy_array a{header.type, shape(header.shape), {}, name};
  const auto data = bytes.subspan(header.data_offset);
  const std::size_t item = dtype_size(a.type);
  if (header.fortran_order && header.shape.size() > 1) a.data = detail::c_order_of_fortran(data, header.shape, item);
  else a.data.assign(data.begin(), data.end());
  if (header.big_endian) {
    for (auto it = a.data.begin(); it != a.data.end(); it += static_cast<std::ptrdiff_t>(item)) {
      std::reverse(it, it + static_cast<std::ptrdiff_t>(item));
    }
  }
  if (a.type == dtype::boolean) {
    if (const auto bad = detail::find_bad_bool(a.data)) {
      throw io_error(name, "bool element " + std::to_string(*bad) + " is byte " +
                               std::to_string(static_cast<unsigned>(a.data[*bad])) + ", not 0 or 1");
    }
  }
  return a;
}

// Reads a .npy file (memory-mapped while it is parsed).
// Returns, Throws: as parse_npy, with the path as the name; also io_error when
// the file cannot be opened or is not a regular file.
inline npy_array read_npy(const std::filesystem::path& path) {
  const mapped_file file(path);
  return parse_npy(file.bytes(), path.string());
}

// Writes `array` as a .npy file, byte for byte as numpy.save would.
// Throws: io_error naming the file when the array breaks npy_array's
// invariant (negative dimension, rank over max_npy_rank, data size not
// matching the shape, a b1 byte other than 0 or 1) or the file cannot be
// written; nothing is written then.
inline void write_npy(const std::filesystem::path& path, const npy_array& array) {
  const std::string name = path.string();
  if (npy_code(array.type).empty())
    throw io_error(name, "npy files cannot hold " + std::string(name_of(array.type)) + " elements");
  const auto n = detail::shape_bytes(array.shape.dims(), dtype_size(array.type));
  if (!n) throw io_error(name, "cannot write shape " + array.shape.str());
  if (*n != array.data.size()) {
    throw io_error(name, "array data is " + std::to_string(array.data.size()) + " bytes, shape " + array.shape.str() +
                             " needs " + std::to_string(*n));
  }
  if (array.type == dtype::boolean && detail::find_bad_bool(array.data))
    throw io_error(name, "bool data holds a byte other than 0 or 1");
  const auto header = detail::npy_header_bytes(array.type, array.shape);
  const std::array<std::span<const std::byte>, 2> pieces{std::span<const std::byte>(header),
                                                         std::span<const std::byte>(array.data)};
  write_file(path, pieces);
}

// Writes `values` with the given shape as a .npy file.
// Throws: std::invalid_argument as make_npy_array; io_error as write_npy.
template <npy_element T>
void write_npy(const std::filesystem::path& path, std::span<const std::int64_t> shape, std::span<const T> values) {
  write_npy(path, make_npy_array(shape, values));
}

}  // namespace sphereocc::io
