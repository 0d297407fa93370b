// What sphereocc's command-line programs share: the usage error (the problem,
// then the usage text, on stderr; exit code 2) and strict number arguments.
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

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

}  // namespace sphereocc::cli
