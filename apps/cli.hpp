// What sphereocc's command-line programs share: the usage error (the problem,
// then the usage text, on stderr; exit code 2) and strict number arguments
// (a value out of its range is an error, never wrapped or clamped). Their
// output files are all written by io::write_file (sphereocc/io/file.hpp).
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include <sphereocc/core/thread_pool.hpp>

namespace sphereocc::cli {

// Prints "<program>: <problem>" and the usage text to stderr and exits with 2.
[[noreturn]] inline void usage_exit(const char* program, const char* usage_text, const std::string& problem) {
  std::fprintf(stderr, "%s: %s\n%s", program, problem.c_str(), usage_text);
  std::exit(2);
}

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

// Returns: text as a finite number (strtod's syntax, nothing after it), or nullopt.
inline std::optional<double> parse_finite(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

// Returns: the value of option `what` as a decimal integer in [lo, hi];
// exits through usage_exit naming the option and the range otherwise.
inline unsigned long long unsigned_argument(const char* program, const char* usage_text, const std::string& what,
                                            const std::string& text, unsigned long long lo, unsigned long long hi) {
  if (const auto v = parse_unsigned(text, lo, hi)) return *v;
  usage_exit(
      program, usage_text,
      what + " needs a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + text + "'");
}

// Returns: a --threads value, in [1, thread_pool::max_threads] (or exits as
// unsigned_argument does).
inline std::size_t threads_argument(const char* program, const char* usage_text, const std::string& text) {
  return static_cast<std::size_t>(
      unsigned_argument(program, usage_text, "--threads", text, 1, thread_pool::max_threads));
}

}  // namespace sphereocc::cli
