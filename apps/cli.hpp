// What sphereocc's command-line programs share: the usage error (the problem,
// then the usage text, on stderr; exit code 2), strict number arguments and
// --shard k/n.
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstddef>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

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

// Returns: the shard's contiguous slice [count·(k−1)/n, count·k/n) of `all`.
template <class T>
std::vector<T> shard_slice(const std::vector<T>& all, shard_spec s) {
  const std::size_t count = all.size();
  return {all.begin() + static_cast<std::ptrdiff_t>(count * (s.k - 1) / s.n),
          all.begin() + static_cast<std::ptrdiff_t>(count * s.k / s.n)};
}

}  // namespace sphereocc::cli
