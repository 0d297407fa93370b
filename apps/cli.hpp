// What sphereocc's command-line programs share: the usage error (the problem,
// then the usage text, on stderr; exit code 2), strict number arguments
// (a value out of its range is an error, never wrapped or clamped) and
// --shard k/n. Their output files are all written by io::write_file
// (sphereocc/io/file.hpp).
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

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
