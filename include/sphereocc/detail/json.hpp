// A small JSON document model (metrics files, model configs, scene files): the hostile-input
// parser is detail/json_reader.hpp (serde_json's grammar, nesting below 128,
// strings validated and unescaped); this header builds a document from it and
// writes documents in a form that depends only on the document.
//
// Numbers keep their text, so integers of any size are read exactly (as
// std::uint64_t or std::int64_t, checked) and doubles are written in the
// shortest form that reads back to the same value (std::to_chars). NaN and
// ±Inf have no JSON form: they are written as null. A number may have at most
// json_max_number characters. Every error throws json_error.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "sphereocc/detail/json_reader.hpp"

namespace sphereocc::detail {

inline constexpr std::size_t json_max_number = 64;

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

namespace json_detail {
// Builds the document of the value at the reader's cursor; numbers keep
// their text (the reader validates the grammar as it skips them).
inline json_value read_value(json_reader& r, std::string_view text, int depth) {
  json_value v;
  switch (r.peek()) {
    case '{': {
      json_object o;
      r.read_object(depth, [&](const std::string& key) { o.emplace_back(key, read_value(r, text, depth + 1)); });
      v.v = std::move(o);
      return v;
    }
    case '[': {
      json_array a;
      r.read_array(depth, [&] { a.push_back(read_value(r, text, depth + 1)); });
      v.v = std::move(a);
      return v;
    }
    case '"': v.v = r.read_string(); return v;
    case 'n': r.read_null(); return v;
    case 't':
    case 'f': v.v = text[r.offset()] == 't'; break;
    default: {
      const std::size_t start = r.offset();
      r.skip_value(depth);
      if (r.offset() - start > json_max_number)
        throw json_error("number longer than " + std::to_string(json_max_number) + " characters", start);
      v.v = json_number{std::string(text.substr(start, r.offset() - start))};
      return v;
    }
  }
  r.skip_value(depth);  // true or false
  return v;
}
}  // namespace json_detail

// Returns: the document of text, which must hold exactly one value.
// Throws json_error("offset N: problem") for malformed JSON.
inline json_value parse_json(std::string_view text) {
  json_reader r(text);
  json_value v = json_detail::read_value(r, text, 0);
  r.expect_end();
  return v;
}

// Writes v; arrays of scalars go on one line, everything else is indented by
// two spaces per level. The output ends without a newline.
inline void write_json(const json_value& v, std::string& out, int indent = 0) {
  auto newline = [&](int level) {
    out += '\n';
    out.append(2 * static_cast<std::size_t>(level), ' ');
  };
  struct visitor {
    std::string& out;
    int indent;
    decltype(newline)& nl;
    void operator()(std::nullptr_t) const { out += "null"; }
    void operator()(bool b) const { out += b ? "true" : "false"; }
    void operator()(const json_number& n) const { out += n.text; }
    void operator()(const std::string& s) const { append_json_string(out, s); }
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
        append_json_string(out, o[i].first);
        out += ": ";
        write_json(o[i].second, out, indent + 1);
      }
      if (!o.empty()) nl(indent);
      out += '}';
    }
  };
  std::visit(visitor{out, indent, newline}, v.v);
}

// Returns: the text of a document, ending with a newline.
inline std::string json_text(const json_value& doc) {
  std::string out;
  write_json(doc, out);
  out += '\n';
  return out;
}

}  // namespace sphereocc::detail
