// A small JSON document model for the metrics files: a parser that treats its
// input as hostile and a writer whose output depends only on the document.
//
// Numbers keep their text, so integers of any size are read exactly (as
// std::uint64_t or std::int64_t, checked) and doubles are written in the
// shortest form that reads back to the same value (std::to_chars). NaN and
// ±Inf have no JSON form: they are written as null.
// Parser limits: nesting depth 64, numbers of at most 64 characters; strings
// are UTF-8 passed through, with the escapes \" \\ \/ \b \f \n \r \t and
// \uXXXX (BMP only, no surrogates). Any violation throws json_error with the
// byte offset.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace sphereocc::detail {

struct json_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct json_value;
using json_array = std::vector<json_value>;
using json_object = std::vector<std::pair<std::string, json_value>>;

struct json_number {
  std::string text;
};

struct json_value {
  std::variant<std::nullptr_t, bool, json_number, std::string, json_array, json_object> v;

  json_value() : v(nullptr) {}
  json_value(bool b) : v(b) {}
  json_value(std::string s) : v(std::move(s)) {}
  json_value(const char* s) : v(std::string(s)) {}
  json_value(json_array a) : v(std::move(a)) {}
  json_value(json_object o) : v(std::move(o)) {}
  template <class T>
    requires std::is_integral_v<T> && (!std::is_same_v<T, bool>)
  json_value(T n) : v(json_number{std::to_string(n)}) {}
  // NaN and ±Inf become null.
  json_value(double d) {
    if (!std::isfinite(d)) return;
    char buffer[32];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, d);
    v = json_number{std::string(buffer, r.ptr)};
  }

  bool is_null() const { return std::holds_alternative<std::nullptr_t>(v); }

  // Returns: the member `key` of an object.
  // Throws json_error when this is no object or has no such member.
  const json_value& at(std::string_view key) const {
    for (const auto& [k, value] : as<json_object>("an object"))
      if (k == key) return value;
    throw json_error("missing member \"" + std::string(key) + "\"");
  }

  // Throws json_error naming `what` when the value has another type.
  template <class T>
  const T& as(const char* what) const {
    if (const T* p = std::get_if<T>(&v)) return *p;
    throw json_error(std::string("expected ") + what);
  }

  const std::string& string() const { return as<std::string>("a string"); }
  const json_array& array() const { return as<json_array>("an array"); }

  // Returns: an integer number in [lo, hi].
  // Throws json_error for anything else (fractions, exponents, out of range).
  template <class T>
  T integer(T lo = std::numeric_limits<T>::min(), T hi = std::numeric_limits<T>::max()) const {
    const std::string& t = as<json_number>("an integer").text;
    T out{};
    const auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size() || out < lo || out > hi)
      throw json_error("expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + t);
    return out;
  }

  // Returns: the number as a double; null reads as NaN (the writer's form of NaN).
  double real() const {
    if (is_null()) return std::numeric_limits<double>::quiet_NaN();
    const std::string& t = as<json_number>("a number").text;
    double out = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size()) throw json_error("expected a number, got " + t);
    return out;
  }
};

class json_parser {
 public:
  static constexpr int max_depth = 64;
  static constexpr std::size_t max_number = 64;

  // Returns: the document of text, which must hold exactly one value.
  // Throws json_error("offset N: problem").
  static json_value parse(std::string_view text) {
    json_parser p(text);
    p.skip_space();
    json_value v = p.value(0);
    p.skip_space();
    if (p.pos_ != text.size()) p.fail("trailing characters after the document");
    return v;
  }

 private:
  explicit json_parser(std::string_view text) : text_(text) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw json_error("offset " + std::to_string(pos_) + ": " + what);
  }

  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\n' || text_[pos_] == '\r' || text_[pos_] == '\t'))
      ++pos_;
  }

  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }

  void literal(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word) fail("invalid literal");
    pos_ += word.size();
  }

  json_value value(int depth) {
    if (depth >= max_depth) fail("nesting deeper than " + std::to_string(max_depth));
    switch (peek()) {
      case '{': return object(depth);
      case '[': return array(depth);
      case '"': return string();
      case 't': literal("true"); return true;
      case 'f': literal("false"); return false;
      case 'n': literal("null"); return {};
      default: return number();
    }
  }

  json_value object(int depth) {
    expect('{');
    json_object out;
    skip_space();
    if (peek() == '}') {
      ++pos_;
      return out;
    }
    for (;;) {
      skip_space();
      std::string key = string();
      skip_space();
      expect(':');
      skip_space();
      out.emplace_back(std::move(key), value(depth + 1));
      skip_space();
      if (peek() == '}') {
        ++pos_;
        return out;
      }
      expect(',');
    }
  }

  json_value array(int depth) {
    expect('[');
    json_array out;
    skip_space();
    if (peek() == ']') {
      ++pos_;
      return out;
    }
    for (;;) {
      skip_space();
      out.push_back(value(depth + 1));
      skip_space();
      if (peek() == ']') {
        ++pos_;
        return out;
      }
      expect(',');
    }
  }

  std::string string() {
    expect('"');
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail("unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= text_.size()) fail("unterminated escape");
      switch (const char e = text_[pos_++]) {
        case '"': case '\\': case '/': out += e; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': unicode_escape(out); break;
        default: fail("invalid escape");
      }
    }
  }

  void unicode_escape(std::string& out) {
    if (text_.size() - pos_ < 4) fail("truncated \\u escape");
    unsigned code = 0;
    const auto r = std::from_chars(text_.data() + pos_, text_.data() + pos_ + 4, code, 16);
    if (r.ec != std::errc() || r.ptr != text_.data() + pos_ + 4) fail("invalid \\u escape");
    if (code >= 0xd800 && code <= 0xdfff) fail("surrogate \\u escapes are not supported");
    pos_ += 4;
    if (code < 0x80) {
      out += static_cast<char>(code);
    } else if (code < 0x800) {
      out += static_cast<char>(0xc0 | code >> 6);
      out += static_cast<char>(0x80 | (code & 0x3f));
    } else {
      out += static_cast<char>(0xe0 | code >> 12);
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3f));
      out += static_cast<char>(0x80 | (code & 0x3f));
    }
  }

  json_value number() {
    // JSON's grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
    const std::size_t start = pos_;
    auto digits = [&] {
      const std::size_t from = pos_;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
      if (pos_ == from) fail("invalid number");
    };
    if (peek() == '-') ++pos_;
    if (peek() == '0') ++pos_;
    else digits();
    if (peek() == '.') {
      ++pos_;
      digits();
    }
    if (peek() == 'e' || peek() == 'E') {
      ++pos_;
      if (peek() == '+' || peek() == '-') ++pos_;
      digits();
    }
    if (pos_ - start > max_number) fail("number longer than " + std::to_string(max_number) + " characters");
    json_value v;
    v.v = json_number{std::string(text_.substr(start, pos_ - start))};
    return v;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

// Writes v; arrays of scalars go on one line, everything else is indented by
// two spaces per level. The output ends without a newline.
inline void write_json(const json_value& v, std::string& out, int indent = 0) {
  auto newline = [&](int level) {
    out += '\n';
    out.append(static_cast<std::size_t>(2 * level), ' ');
  };
  struct visitor {
    std::string& out;
    int indent;
    decltype(newline)& nl;
    void operator()(std::nullptr_t) const { out += "null"; }
    void operator()(bool b) const { out += b ? "true" : "false"; }
    void operator()(const json_number& n) const { out += n.text; }
    void operator()(const std::string& s) const {
      out += '"';
      for (const char c : s) {
        if (c == '"' || c == '\\') {
          out += '\\';
          out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", static_cast<unsigned>(c));
          out += buffer;
        } else {
          out += c;
        }
      }
      out += '"';
    }
    void operator()(const json_array& a) const {
      bool flat = true;
      for (const auto& e : a)
        flat = flat && !std::holds_alternative<json_array>(e.v) && !std::holds_alternative<json_object>(e.v);
      out += '[';
      for (std::size_t i = 0; i < a.size(); ++i) {
        if (i) out += flat ? ", " : ",";
        if (!flat) nl(indent + 1);
        write_json(a[i], out, indent + 1);
      }
      if (!flat && !a.empty()) nl(indent);
      out += ']';
    }
    void operator()(const json_object& o) const {
      out += '{';
      for (std::size_t i = 0; i < o.size(); ++i) {
        if (i) out += ',';
        nl(indent + 1);
        (*this)(o[i].first);
        out += ": ";
        write_json(o[i].second, out, indent + 1);
      }
      if (!o.empty()) nl(indent);
      out += '}';
    }
  };
  std::visit(visitor{out, indent, newline}, v.v);
}

}  // namespace sphereocc::detail
