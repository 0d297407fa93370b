// Argument checks shared by the samplers: extents are non-negative, their
// products fit in int64, and every span has exactly the size its shape says.
// Failures throw std::invalid_argument naming the function and the argument.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <span>
#include <stdexcept>
#include <string>

namespace sphereocc::detail {

// Returns: the product of the extents.
// Throws std::invalid_argument when an extent is negative or the product
// overflows int64.
inline std::int64_t checked_product(std::initializer_list<std::int64_t> extents, const char* function,
                                    const char* what) {
  std::int64_t product = 1;
  for (const std::int64_t e : extents) {
    if (e < 0)
      throw std::invalid_argument(std::string(function) + ": " + what + " has a negative extent " + std::to_string(e));
    if (__builtin_mul_overflow(product, e, &product))
      throw std::invalid_argument(std::string(function) + ": " + what + " has more than 2^63 elements");
  }
  return product;
}

// Throws std::invalid_argument unless s holds exactly `expected` elements.
template <class T>
inline void require_size(std::span<T> s, std::int64_t expected, const char* function, const char* what) {
  if (static_cast<std::int64_t>(s.size()) != expected)
    throw std::invalid_argument(std::string(function) + ": " + what + " has " + std::to_string(s.size()) +
                                " elements, its shape needs " + std::to_string(expected));
}

// Throws std::invalid_argument unless value > 0.
inline void require_positive(std::int64_t value, const char* function, const char* what) {
  if (value <= 0)
    throw std::invalid_argument(std::string(function) + ": " + what + " is " + std::to_string(value) +
                                ", it must be positive");
}

}  // namespace sphereocc::detail
