// A pull parser for JSON (safetensors headers, and every document that
// detail/json.hpp reads: configs, metrics, scenes), with serde_json's
// grammar (RFC 8259): whitespace is space, tab, LF and CR; numbers are
// -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?; strings hold no raw control
// characters and only the escapes \" \\ \/ \b \f \n \r \t \uXXXX, with UTF-16
// surrogates in pairs; nesting stops where serde_json's recursion limit (128) stops it.
// The reader keeps nothing it is not asked for, so a hostile header costs
// memory only for what the caller stores. Also: UTF-8 validation as Rust's
// str::from_utf8 and JSON string escaping as serde_json writes it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sphereocc::detail {

// The one error of sphereocc's JSON: malformed text (found by json_reader,
// with the byte offset of the problem) or a document of the wrong shape
// (found by its reader, detail/json.hpp, without one).
// Invariant: what() is "offset N: problem" when offset() has a value, else "problem".
class json_error : public std::runtime_error {
 public:
  explicit json_error(const std::string& problem) : std::runtime_error(problem), problem_(problem) {}
  json_error(const std::string& problem, std::size_t offset)
      : std::runtime_error("offset " + std::to_string(offset) + ": " + problem), problem_(problem), offset_(offset) {}
  const std::string& problem() const noexcept { return problem_; }
  std::optional<std::size_t> offset() const noexcept { return offset_; }

 private:
  std::string problem_;
  std::optional<std::size_t> offset_;
};

// Returns: the offset of the first byte that is not part of valid UTF-8
// (overlong forms, surrogates and code points over U+10FFFF are invalid), or
// nothing when all of `text` is valid.
inline std::optional<std::size_t> find_invalid_utf8(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = byte(i);
    std::size_t length;
    unsigned char low = 0x80, high = 0xbf;  // the range of the second byte
    if (c < 0x80) length = 1;
    else if (c >= 0xc2 && c <= 0xdf) length = 2;
    else if (c >= 0xe0 && c <= 0xef) length = 3, low = c == 0xe0 ? 0xa0 : 0x80, high = c == 0xed ? 0x9f : 0xbf;
    else if (c >= 0xf0 && c <= 0xf4) length = 4, low = c == 0xf0 ? 0x90 : 0x80, high = c == 0xf4 ? 0x8f : 0xbf;
    else return i;
    if (length > text.size() - i) return i;
    for (std::size_t k = 1; k < length; ++k) {
      const unsigned char b = byte(i + k);
      if (k == 1 ? (b < low || b > high) : (b < 0x80 || b > 0xbf)) return i;
    }
    i += length;
  }
  return std::nullopt;
}

// Appends `text` as a JSON string literal, escaped as serde_json escapes:
// '"' and '\\', the short escapes \b \t \n \f \r, other control characters
// as \u00xx (lowercase hex); everything else, non-ASCII included, as is.
inline void append_json_string(std::string& out, std::string_view text) {
  out += '"';
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          constexpr char hex[] = "0123456789abcdef";
          out += "\\u00";
          out += hex[c >> 4];
          out += hex[c & 15];
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

// A cursor over JSON text; every error throws json_error.
class json_reader {
 public:
  static constexpr int max_depth = 128;

  explicit json_reader(std::string_view text) : text_(text) {}

  [[noreturn]] void fail(const std::string& message) const { throw json_error(message, pos_); }

  void skip_space() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' || text_[pos_] == '\r'))
      ++pos_;
  }
  // Returns: the next non-space character. Fails at the end of the text.
  char peek() {
    skip_space();
    if (pos_ >= text_.size()) fail("EOF while parsing a value");
    return text_[pos_];
  }
  // Fails unless only whitespace is left.
  void expect_end() {
    skip_space();
    if (pos_ != text_.size()) fail("trailing characters");
  }
  // Consumes `null` and returns true if it comes next.
  bool read_null() {
    if (peek() != 'n') return false;
    read_literal("null");
    return true;
  }

  // Reads an object; calls on_member(key) with the cursor before the value,
  // which on_member must consume. `depth` counts the enclosing containers.
  template <class F>
  void read_object(int depth, F&& on_member) {
    if (peek() != '{') fail("invalid type: expected a map");
    enter(depth);
    ++pos_;
    if (peek() == '}') {
      ++pos_;
      return;
    }
    for (;;) {
      if (peek() != '"') fail("key must be a string");
      const std::string key = read_string();
      if (peek() != ':') fail("expected `:`");
      ++pos_;
      on_member(key);
      const char next = peek();
      ++pos_;
      if (next == '}') return;
      if (next != ',') fail("expected `,` or `}`");
    }
  }

  // Reads an array; calls on_item() with the cursor before each item.
  template <class F>
  void read_array(int depth, F&& on_item) {
    if (peek() != '[') fail("invalid type: expected a sequence");
    enter(depth);
    ++pos_;
    if (peek() == ']') {
      ++pos_;
      return;
    }
    for (;;) {
      on_item();
      const char next = peek();
      ++pos_;
      if (next == ']') return;
      if (next != ',') fail("expected `,` or `]`");
    }
  }

  // Returns: the decoded value of the string that comes next.
  std::string read_string() {
    if (peek() != '"') fail("invalid type: expected a string");
    ++pos_;
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail("EOF while parsing a string");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20)
        fail("control character (\\u0000-\\u001F) found while parsing a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) fail("EOF while parsing a string");
      switch (const char e = text_[pos_++]) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': append_utf8(out, read_code_point()); break;
        default: (void)e; fail("invalid escape");
      }
    }
  }

  // Returns: the non-negative integer that comes next, as serde reads a
  // usize: a number with a fraction or exponent, a negative one (-0
  // included) or one over 2^64 − 1 is an invalid type or value.
  std::uint64_t read_u64() {
    const char c = peek();
    if (c != '-' && (c < '0' || c > '9')) fail("invalid type: expected usize");
    const std::size_t start = pos_;
    const bool negative = c == '-';
    if (negative) ++pos_;
    std::uint64_t value = 0;
    bool overflow = false;
    const std::size_t digits = pos_;
    while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') {
      const auto digit = static_cast<std::uint64_t>(text_[pos_] - '0');
      overflow |= value > (UINT64_MAX - digit) / 10;
      value = value * 10 + digit;
      ++pos_;
    }
    if (pos_ == digits) fail("invalid number");
    if (pos_ - digits > 1 && text_[digits] == '0') fail("invalid number");
    const bool fraction = pos_ < text_.size() && (text_[pos_] == '.' || text_[pos_] == 'e' || text_[pos_] == 'E');
    pos_ = start;
    skip_number();
    if (fraction || overflow) fail("invalid type: floating point, expected usize");
    if (negative) fail("invalid value: negative integer, expected usize");
    return value;
  }

  // Skips the value that comes next, whatever it is.
  void skip_value(int depth) {
    switch (peek()) {
      case '{': read_object(depth, [&](const std::string&) { skip_value(depth + 1); }); return;
      case '[': read_array(depth, [&] { skip_value(depth + 1); }); return;
      case '"': (void)read_string(); return;
      case 't': read_literal("true"); return;
      case 'f': read_literal("false"); return;
      case 'n': read_literal("null"); return;
      default: skip_number();
    }
  }

  std::size_t offset() const noexcept { return pos_; }

 private:
  // serde_json counts down from 128 and fails when the count reaches 0, so
  // at most 127 containers nest.
  void enter(int depth) const {
    if (depth >= max_depth - 1) fail("recursion limit exceeded");
  }

  void read_literal(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word) fail("expected value");
    pos_ += word.size();
  }

  void skip_number() {
    const auto digit = [&] { return pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9'; };
    const auto digits = [&] {
      if (!digit()) fail("invalid number");
      while (digit()) ++pos_;
    };
    if (pos_ < text_.size() && text_[pos_] == '-') ++pos_;
    if (pos_ < text_.size() && text_[pos_] == '0') {
      ++pos_;
      if (digit()) fail("invalid number");
    } else {
      if (!digit()) fail("expected value");
      digits();
    }
    if (pos_ < text_.size() && text_[pos_] == '.') {
      ++pos_;
      digits();
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < text_.size() && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      digits();
    }
  }

  unsigned read_hex4() {
    if (text_.size() - pos_ < 4) fail("EOF while parsing a string");
    unsigned value = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = text_[pos_++];
      const int d = h >= '0' && h <= '9'   ? h - '0'
                    : h >= 'a' && h <= 'f' ? h - 'a' + 10
                    : h >= 'A' && h <= 'F' ? h - 'A' + 10
                                           : -1;
      if (d < 0) fail("invalid escape");
      value = value * 16 + static_cast<unsigned>(d);
    }
    return value;
  }

  // After "\u": the code point of one escape, or of a surrogate pair of two.
  char32_t read_code_point() {
    const unsigned first = read_hex4();
    if (first >= 0xdc00 && first <= 0xdfff) fail("lone trailing surrogate in hex escape");
    if (first < 0xd800 || first > 0xdbff) return first;
    if (text_.substr(pos_, 2) != "\\u") fail("lone leading surrogate in hex escape");
    pos_ += 2;
    const unsigned second = read_hex4();
    if (second < 0xdc00 || second > 0xdfff) fail("lone leading surrogate in hex escape");
    return 0x10000 + ((first - 0xd800) << 10) + (second - 0xdc00);
  }

  static void append_utf8(std::string& out, char32_t c) {
    const auto put = [&](unsigned v) { out += static_cast<char>(v); };
    if (c < 0x80) {
      put(c);
    } else if (c < 0x800) {
      put(0xc0 | (c >> 6)), put(0x80 | (c & 0x3f));
    } else if (c < 0x10000) {
      put(0xe0 | (c >> 12)), put(0x80 | ((c >> 6) & 0x3f)), put(0x80 | (c & 0x3f));
    } else {
      put(0xf0 | (c >> 18)), put(0x80 | ((c >> 12) & 0x3f)), put(0x80 | ((c >> 6) & 0x3f)), put(0x80 | (c & 0x3f));
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace sphereocc::detail
