// What sphereocc's command-line programs share: one table-driven option
// parser, and the options several programs take (--threads, --shard) on top
// of it. Their output files are all written by io::write_file
// (sphereocc/io/file.hpp).
//
// A program declares each option once, in a table (name, value placeholder,
// help, default, whether required, kind); the parser reads the command line
// against it and writes the usage line and the --help text from it. Every
// program answers --help (-h) and --version (exit 0, on stdout). A usage
// error (an unknown option, a missing value, an option given twice, a value
// of the wrong kind or out of its range, a missing required option) prints
// "<program>: <problem>" naming the option, then the usage, to stderr and
// exits with 2. Options are "--name value" or "--name=value"; a value is
// never taken from the next argument when that argument is one of the
// command's options. --help or --version anywhere on the line wins over
// any problem of the rest. Numbers are strict: decimal digits for whole numbers,
// strtod's syntax for the others, finite, within the option's range, never
// wrapped or clamped.
#pragma once

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <sphereocc/core/enum_names.hpp>
#include <sphereocc/core/thread_pool.hpp>
#include <sphereocc/runtime/precision.hpp>

#ifndef SPHEREOCC_VERSION
#error "SPHEREOCC_VERSION is the project's version; apps/CMakeLists.txt defines it (target sphereocc_app)"
#endif

namespace sphereocc::cli {

inline constexpr std::string_view version = SPHEREOCC_VERSION;

// Returns: text as a decimal integer in [lo, hi] (digits only: no sign, no
// spaces, nothing after them), or nullopt.
inline std::optional<unsigned long long> parse_unsigned(const std::string& text, unsigned long long lo = 0,
                                                        unsigned long long hi = ULLONG_MAX) {
  if (text.empty() || text[0] < '0' || text[0] > '9') return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE || v < lo || v > hi) return std::nullopt;
  return v;
}

// Returns: text as a finite number (strtod's syntax, nothing after it), or
// nullopt (also for NaN, Inf and values that overflow a double).
inline std::optional<double> parse_finite(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Returns: "A,B" as two finite numbers, or nullopt.
inline std::optional<std::array<double, 2>> parse_pair(const std::string& text) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) return std::nullopt;
  const auto a = parse_finite(text.substr(0, comma)), b = parse_finite(text.substr(comma + 1));
  if (!a || !b) return std::nullopt;
  return std::array<double, 2>{*a, *b};
}

// --- the option table ----------------------------------------------------------

enum class kind {
  flag,    // no value
  text,    // any value
  whole,   // a decimal integer in [min_whole, max_whole]
  number,  // a finite number within [min_number, max_number] (or above min_number)
  choice,  // one of `choices`
  list,    // any value, repeatable: every occurrence is kept in order
};

// One option of a command's table; made by the functions below.
struct option {
  std::string name{};         // "--out"
  std::string placeholder{};  // "DIR"; empty for a flag
  std::string help{};         // what it does, one phrase
  kind type = kind::text;
  std::string fallback{};  // the value when absent, "" for none; shown in --help
  bool is_required = false;
  unsigned long long min_whole = 0, max_whole = ULLONG_MAX;
  double min_number = -std::numeric_limits<double>::infinity(), max_number = std::numeric_limits<double>::infinity();
  bool above_min = false;  // number: min_number itself is excluded
  std::vector<std::string> choices{};

  // Returns: this option, required.
  option required() const {
    option o = *this;
    o.is_required = true;
    return o;
  }
};

inline option flag(std::string name, std::string help) {
  return {.name = std::move(name), .help = std::move(help), .type = kind::flag};
}

inline option text(std::string name, std::string placeholder, std::string help, std::string fallback = {}) {
  return {.name = std::move(name),
          .placeholder = std::move(placeholder),
          .help = std::move(help),
          .type = kind::text,
          .fallback = std::move(fallback)};
}

inline option list(std::string name, std::string placeholder, std::string help) {
  return {.name = std::move(name), .placeholder = std::move(placeholder), .help = std::move(help), .type = kind::list};
}

inline option whole(std::string name, std::string placeholder, std::string help, unsigned long long lo,
                    unsigned long long hi, std::string fallback = {}) {
  return {.name = std::move(name),
          .placeholder = std::move(placeholder),
          .help = std::move(help),
          .type = kind::whole,
          .fallback = std::move(fallback),
          .min_whole = lo,
          .max_whole = hi};
}

// A finite number in [lo, hi], or in (lo, hi] when above_lo.
inline option number(std::string name, std::string placeholder, std::string help, std::string fallback = {},
                     double lo = -std::numeric_limits<double>::infinity(),
                     double hi = std::numeric_limits<double>::infinity(), bool above_lo = false) {
  return {.name = std::move(name),
          .placeholder = std::move(placeholder),
          .help = std::move(help),
          .type = kind::number,
          .fallback = std::move(fallback),
          .min_number = lo,
          .max_number = hi,
          .above_min = above_lo};
}

inline option choice(std::string name, std::string help, std::vector<std::string> names, std::string fallback = {}) {
  std::string placeholder;
  for (const auto& n : names) placeholder += (placeholder.empty() ? "" : "|") + n;
  return {.name = std::move(name),
          .placeholder = std::move(placeholder),
          .help = std::move(help),
          .type = kind::choice,
          .fallback = std::move(fallback),
          .choices = std::move(names)};
}

// An option naming a value of E by its enum_names table (core/enum_names.hpp).
template <named_enum E>
option choice(std::string name, std::string help, std::optional<E> fallback = std::nullopt) {
  std::vector<std::string> names;
  for (const auto& [value, n] : enum_names(E{})) names.emplace_back(n);
  return choice(std::move(name), std::move(help), std::move(names),
                fallback ? std::string(name_of(*fallback)) : std::string());
}

// A form of a program: its subcommand ("" for the program without one), its
// options, and the positional arguments it takes (none when `positional` is
// empty; otherwise at least one, each a `positional_what`).
struct command {
  std::string name{};
  std::string summary{};
  std::vector<option> options{};
  std::string positional{}, positional_what{};
  std::string notes{};  // paragraphs printed after the options
};

// A program: its forms, the word for its subcommands ("operation"), and
// what --help prints first and last.
struct tool {
  std::string name{};
  std::string summary{};
  std::vector<command> commands{};
  std::string command_word = "command";
  std::string notes{};
};

// A problem with the command line; what() names the option.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

namespace text_layout {

// Returns: text split at its spaces.
inline std::vector<std::string> words_of(const std::string& text) {
  std::vector<std::string> words;
  for (std::size_t at = 0; at < text.size();) {
    const auto end = std::min(text.find(' ', at), text.size());
    if (end > at) words.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  return words;
}

// Appends the words to out, separated by spaces, wrapped before `width`
// columns with continuation lines indented by `indent`; `column` is where
// out's last line ends.
inline void wrap(std::string& out, std::size_t& column, const std::vector<std::string>& words, std::size_t indent,
                 std::size_t width = 100) {
  for (const std::string& word : words) {
    if (column > indent && column + 1 + word.size() > width) {
      out += "\n" + std::string(indent, ' ');
      column = indent;
    } else if (column > indent || (!out.empty() && out.back() != ' ' && out.back() != '\n')) {
      out += ' ';
      ++column;
    }
    out += word;
    column += word.size();
  }
}

// Returns: the paragraph wrapped at 100 columns, ending in a newline.
inline std::string paragraph(const std::string& text) {
  std::string out;
  std::size_t column = 0;
  wrap(out, column, words_of(text), 0);
  return out + "\n";
}

}  // namespace text_layout

// Returns: "N" or "--name N" as written in a usage line.
inline std::string usage_item(const option& o) {
  std::string item = o.name + (o.placeholder.empty() ? "" : " " + o.placeholder);
  if (!o.is_required) item = "[" + item + "]";
  if (o.type == kind::list) item += "...";
  return item;
}

// Returns: the usage lines of the program's commands, "usage: <program> ...".
inline std::string usage_text(const tool& t, const command* only = nullptr) {
  std::string out;
  for (const command& c : t.commands) {
    if (only && &c != only) continue;
    const std::string head = (out.empty() ? "usage: " : "       ") + t.name + (c.name.empty() ? "" : " " + c.name);
    out += head;
    std::size_t column = head.size();
    std::vector<std::string> items;
    for (const option& o : c.options) items.push_back(usage_item(o));
    if (!c.positional.empty()) items.push_back(c.positional + "...");
    text_layout::wrap(out, column, items, head.size() + 1);
    out += "\n";
  }
  return out;
}

// Returns: v as printed by %g, for defaults and ranges.
inline std::string number_text(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%g", v);
  return s;
}

// Returns: the names as "a, b or c".
inline std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return out;
}

// Returns: what the option accepts, for messages and --help ("a whole
// number in [1, 4096]", "urban, expressway or rural").
inline std::string accepted(const option& o) {
  switch (o.type) {
    case kind::whole:
      if (o.max_whole == ULLONG_MAX && o.min_whole == 0) return "a whole number";
      return "a whole number in [" + std::to_string(o.min_whole) + ", " + std::to_string(o.max_whole) + "]";
    case kind::number: {
      const bool lo = std::isfinite(o.min_number), hi = std::isfinite(o.max_number);
      if (!lo && !hi) return "a finite number";
      if (!hi) return std::string("a number ") + (o.above_min ? "> " : ">= ") + number_text(o.min_number);
      if (!lo) return "a number <= " + number_text(o.max_number);
      return std::string("a number in ") + (o.above_min ? "(" : "[") + number_text(o.min_number) + ", " +
             number_text(o.max_number) + "]";
    }
    case kind::choice: return joined(o.choices);
    default: return o.placeholder;
  }
}

// Returns: the --help text of the program (command == nullptr) or of one of
// its commands.
inline std::string help_text(const tool& t, const command* c = nullptr) {
  std::string out = usage_text(t, c) + "\n" + text_layout::paragraph(c && !c->summary.empty() ? c->summary : t.summary);
  const auto describe = [&](const std::string& left, const std::string& help) {
    constexpr std::size_t indent = 26;
    std::string line = "  " + left;
    line += line.size() + 1 < indent ? std::string(indent - line.size(), ' ') : "\n" + std::string(indent, ' ');
    std::size_t column = indent;
    std::string body;
    text_layout::wrap(body, column, text_layout::words_of(help), indent);
    out += line + body + "\n";
  };
  const auto options = [&](const command& cmd) {
    out += "\n" + (cmd.name.empty() ? std::string("options") : t.name + " " + cmd.name) + ":\n";
    if (!cmd.name.empty() && !cmd.summary.empty() && !c) out += "  " + cmd.summary + "\n";
    for (const option& o : cmd.options) {
      std::string help = o.help;
      if (o.type == kind::whole || o.type == kind::number) help += "; " + accepted(o);
      if (o.type == kind::list) help += "; repeatable";
      if (o.is_required) help += " (required)";
      if (!o.fallback.empty()) help += " (default " + o.fallback + ")";
      describe(o.name + (o.placeholder.empty() ? "" : " " + o.placeholder), help);
    }
    if (!cmd.positional.empty()) describe(cmd.positional + "...", "one or more, each a " + cmd.positional_what);
    if (!cmd.notes.empty()) out += "\n" + text_layout::paragraph(cmd.notes);
  };
  if (c) {
    options(*c);
  } else {
    for (const command& cmd : t.commands) options(cmd);
  }
  out += "\ncommon:\n";
  describe("--help, -h", "print this help and exit");
  describe("--version", "print the version and exit");
  if (!t.notes.empty()) out += "\n" + text_layout::paragraph(t.notes);
  return out;
}

// Returns: "<program> (sphereocc) <version>".
inline std::string version_text(const tool& t) { return t.name + " (sphereocc) " + std::string(version) + "\n"; }

// Returns: nullopt when `value` is acceptable for o, else the problem.
inline std::optional<std::string> value_problem(const option& o, const std::string& value) {
  bool good = true;
  switch (o.type) {
    case kind::whole: good = parse_unsigned(value, o.min_whole, o.max_whole).has_value(); break;
    case kind::number: {
      const auto v = parse_finite(value);
      good = v && *v <= o.max_number && (o.above_min ? *v > o.min_number : *v >= o.min_number);
      break;
    }
    case kind::choice:
      good = false;
      for (const auto& c : o.choices) good = good || c == value;
      break;
    default: break;
  }
  if (good) return std::nullopt;
  return o.name + " needs " + accepted(o) + ", got '" + value + "'";
}

// --- the parsed command line ----------------------------------------------------

// A command line read against a program's table; the table must outlive it.
class arguments {
 public:
  arguments(const tool& t, const command& c) : tool_(&t), command_(&c) {}

  const tool& program() const { return *tool_; }
  const command& form() const { return *command_; }
  // The subcommand, "" for none.
  const std::string& command_name() const { return command_->name; }

  // Returns: whether the option is in this form's table.
  bool takes(std::string_view name) const {
    for (const option& o : command_->options)
      if (o.name == name) return true;
    return false;
  }

  // Returns: whether the option was given. Precondition: it is in the table
  // (else std::logic_error), as for every accessor below.
  bool has(std::string_view name) const {
    find(name);
    return given_.count(name) > 0;
  }

  // Returns: the option's value, else its default ("" when it has none).
  const std::string& text(std::string_view name) const {
    const option& o = find(name);
    const auto it = given_.find(name);
    return it == given_.end() ? o.fallback : it->second.front();
  }

  // Returns: a whole or number option's value (the parser checked it).
  // Throws std::logic_error when it has neither a value nor a default.
  unsigned long long whole(std::string_view name) const {
    if (const auto v = parse_unsigned(present(name))) return *v;
    throw std::logic_error(std::string(name) + ": not a whole number option");
  }
  double number(std::string_view name) const {
    if (const auto v = parse_finite(present(name))) return *v;
    throw std::logic_error(std::string(name) + ": not a number option");
  }

  // Returns: the value of a choice<E> option.
  template <named_enum E>
  E choice(std::string_view name) const {
    if (const auto v = enum_from_name<E>(present(name))) return *v;
    throw std::logic_error(std::string(name) + ": not a choice of this enum");
  }

  // Returns: every value of a list option, in order (none when absent).
  const std::vector<std::string>& all(std::string_view name) const {
    static const std::vector<std::string> none;
    find(name);
    const auto it = given_.find(name);
    return it == given_.end() ? none : it->second;
  }

  const std::vector<std::string>& positionals() const { return positionals_; }

  // Returns: parse(value) for the option's value (or default), nullopt when
  // it has neither; exits as a usage error "<name> needs <needs>, got '…'"
  // when parse returns nullopt.
  template <class F>
  auto convert(std::string_view name, F&& parse, const std::string& needs) const -> decltype(parse(std::string())) {
    const std::string& value = text(name);
    if (value.empty() && !has(name)) return std::nullopt;
    auto v = parse(value);
    if (!v) fail(std::string(name) + " needs " + needs + ", got '" + value + "'");
    return v;
  }

  // Prints "<program>: <problem>" and the usage to stderr; exits with 2.
  [[noreturn]] void fail(const std::string& problem) const;

  // The parser's side.
  void add(const option& o, std::string value) { given_[o.name].push_back(std::move(value)); }
  void add_positional(std::string value) { positionals_.push_back(std::move(value)); }

 private:
  const option& find(std::string_view name) const {
    for (const option& o : command_->options)
      if (o.name == name) return o;
    throw std::logic_error(std::string(name) + ": not an option of " + tool_->name + " " + command_->name);
  }
  const std::string& present(std::string_view name) const {
    const std::string& value = text(name);
    if (value.empty()) throw std::logic_error(std::string(name) + " has no value and no default");
    return value;
  }

  const tool* tool_;
  const command* command_;
  std::map<std::string, std::vector<std::string>, std::less<>> given_;
  std::vector<std::string> positionals_;
};

// What a command line asks for: the arguments to run with, or a text to
// print on stdout before exiting with 0 (--help, --version).
struct parse_result {
  arguments args;
  std::optional<std::string> reply;
};

// Returns: the command line args (without the program name) read against t.
// Throws usage_error for every problem (see the header); the message names
// the option.
inline parse_result parse_arguments(const tool& t, const std::vector<std::string>& args) {
  std::size_t i = 0;
  const command* c = nullptr;
  const auto names = [&] {
    std::vector<std::string> named;
    for (const command& cmd : t.commands)
      if (!cmd.name.empty()) named.push_back(cmd.name);
    return joined(named);
  };
  const std::string first = args.empty() ? std::string() : args[0];
  if (first == "--help" || first == "-h") return {arguments(t, t.commands.front()), help_text(t)};
  if (first == "--version") return {arguments(t, t.commands.front()), version_text(t)};
  for (const command& cmd : t.commands)
    if (!cmd.name.empty() && cmd.name == first) c = &cmd, i = 1;
  for (const command& cmd : t.commands)
    if (!c && cmd.name.empty()) c = &cmd;
  if (!c) {
    if (first.empty() || first.starts_with("-")) throw usage_error("needs an " + t.command_word + ": " + names());
    throw usage_error("unknown " + t.command_word + " '" + first + "' (" + names() + ")");
  }
  arguments out(t, *c);
  const auto option_named = [&](std::string_view name) -> const option* {
    for (const option& o : c->options)
      if (o.name == name) return &o;
    return nullptr;
  };
  for (std::size_t j = i; j < args.size(); ++j) {
    if (args[j] == "--help" || args[j] == "-h") return {std::move(out), help_text(t, c->name.empty() ? nullptr : c)};
    if (args[j] == "--version") return {std::move(out), version_text(t)};
  }
  for (; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (!a.starts_with("-") || a == "-") {
      if (c->positional.empty()) throw usage_error("unexpected argument '" + a + "'");
      out.add_positional(a);
      continue;
    }
    const auto equals = a.find('=');
    const std::string name = a.substr(0, equals);
    const option* o = option_named(name);
    if (!o) throw usage_error("unknown argument " + name + (c->name.empty() ? "" : " of " + c->name));
    if (o->type != kind::list && out.has(name)) throw usage_error(name + " is given twice");
    if (o->type == kind::flag) {
      if (equals != std::string::npos) throw usage_error(name + " takes no value");
      out.add(*o, "1");
      continue;
    }
    std::string value;
    if (equals != std::string::npos) {
      value = a.substr(equals + 1);
    } else {
      if (i + 1 >= args.size() || option_named(args[i + 1].substr(0, args[i + 1].find('='))))
        throw usage_error(name + " needs a value");
      value = args[++i];
    }
    if (const auto problem = value_problem(*o, value)) throw usage_error(*problem);
    out.add(*o, std::move(value));
  }
  for (const option& o : c->options)
    if (o.is_required && !out.has(o.name)) throw usage_error(o.name + " is required");
  if (!c->positional.empty() && out.positionals().empty())
    throw usage_error((c->name.empty() ? t.name : c->name) + " needs at least one " + c->positional_what);
  return {std::move(out), std::nullopt};
}

// Prints "<program>: <problem>", the usage and where the options are
// described, to stderr; exits with 2.
[[noreturn]] inline void usage_exit(const tool& t, const command* c, const std::string& problem) {
  std::fprintf(stderr, "%s: %s\n%s'%s%s --help' describes the options.\n", t.name.c_str(), problem.c_str(),
               usage_text(t, c).c_str(), t.name.c_str(), c && !c->name.empty() ? (" " + c->name).c_str() : "");
  std::exit(2);
}

inline void arguments::fail(const std::string& problem) const { usage_exit(*tool_, command_, problem); }

// Returns: the command line read against t; prints --help or --version and
// exits with 0, or prints a usage error and exits with 2.
inline arguments parse(const tool& t, int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    parse_result r = parse_arguments(t, args);
    if (r.reply) {
      std::fputs(r.reply->c_str(), stdout);
      std::exit(0);
    }
    return std::move(r.args);
  } catch (const usage_error& e) {
    const command* c = nullptr;
    for (const command& cmd : t.commands)
      if (!args.empty() && !cmd.name.empty() && cmd.name == args[0]) c = &cmd;
    usage_exit(t, c, e.what());
  }
}

// --- options several programs take ------------------------------------------

// --threads N, 1..thread_pool::max_threads; threads_of gives the default,
// default_thread_count().
inline option threads_option() {
  return whole("--threads", "N", "worker threads, by default one per core", 1, thread_pool::max_threads);
}

inline std::size_t threads_of(const arguments& a) {
  return a.has("--threads") ? static_cast<std::size_t>(a.whole("--threads")) : default_thread_count();
}

// --max-memory GIB: the memory a program may plan for, in GiB (2^30 bytes),
// a number in (0, 10^6]; the library refuses work above it before the large
// allocations (model::options::max_bytes, sim::frame_options::max_bytes).
inline option memory_option(std::uint64_t default_bytes) {
  return number("--max-memory", "GIB", "the memory limit in GiB (the estimate is checked before allocating)",
                number_text(static_cast<double>(default_bytes) / double(1 << 30)), 0, 1e6, true);
}

// Returns: the --max-memory value (its fallback when absent) in bytes.
inline std::uint64_t max_memory_of(const arguments& a) {
  return static_cast<std::uint64_t>(a.number("--max-memory") * double(1 << 30));
}

// --precision f32|bf16: model::options::precision; bf16 where the CPU has
// AVX-512 BF16, else the program stops with the executor's message.
inline option precision_option() {
  return choice("--precision", "the products of convolutions and linear layers in float or in bf16 (AVX-512 BF16)",
                {"f32", "bf16"}, "f32");
}

inline rt::kernels::precision precision_of(const arguments& a) {
  return a.text("--precision") == "bf16" ? rt::kernels::precision::bf16 : rt::kernels::precision::f32;
}

// A slice of a data set for one of n processes: --shard k/n.
struct shard_spec {
  std::size_t k = 1, n = 1;  // 1 ≤ k ≤ n
};

inline constexpr std::size_t max_shards = 1000000;

// Returns: "k/n" (decimal digits) with 1 ≤ k ≤ n ≤ max_shards as a shard, or nullopt.
inline std::optional<shard_spec> parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  const auto n = parse_unsigned(text.substr(slash + 1), 1, max_shards);
  const auto k = n ? parse_unsigned(text.substr(0, slash), 1, *n) : std::nullopt;
  if (!k) return std::nullopt;
  return shard_spec{static_cast<std::size_t>(*k), static_cast<std::size_t>(*n)};
}

inline option shard_option(const std::string& what) {
  return text("--shard", "k/n", "only the k-th of n contiguous slices of " + what);
}

// Returns: the --shard value (1/1 when absent), or exits as a usage error.
inline shard_spec shard_of(const arguments& a) {
  return a.convert("--shard", parse_shard, "k/n with 1 <= k <= n").value_or(shard_spec{});
}

// Returns: the shard's contiguous slice [count·(k−1)/n, count·k/n) of `all`.
template <class T>
std::vector<T> shard_slice(const std::vector<T>& all, shard_spec s) {
  const std::size_t count = all.size();
  return {all.begin() + static_cast<std::ptrdiff_t>(count * (s.k - 1) / s.n),
          all.begin() + static_cast<std::ptrdiff_t>(count * s.k / s.n)};
}

}  // namespace sphereocc::cli
