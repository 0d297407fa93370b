// Byte-level helpers of the sphereocc::io parsers: unaligned little- and
// big-endian loads and stores, and overflow-checked size arithmetic.
//
// Every format here is little-endian on disk except PNG (big-endian) and
// big-endian .npy files; the library assumes a little-endian host, checked
// at compile time.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace sphereocc::io::detail {

static_assert(std::endian::native == std::endian::little, "sphereocc::io assumes a little-endian host");

// Returns: the T stored little-endian at p (any alignment).
template <class T>
T load_le(const std::byte* p) noexcept {
  T value;
  std::memcpy(&value, p, sizeof value);
  return value;
}

// Returns: the T stored big-endian at p (any alignment).
template <class T>
T load_be(const std::byte* p) noexcept {
  std::byte reversed[sizeof(T)];
  std::reverse_copy(p, p + sizeof(T), reversed);
  return load_le<T>(reversed);
}

// Appends the bytes of `value`, little-endian.
template <class T>
void append_le(std::vector<std::byte>& out, T value) {
  const auto* p = reinterpret_cast<const std::byte*>(&value);
  out.insert(out.end(), p, p + sizeof value);
}

// Appends the bytes of `value`, big-endian.
template <class T>
void append_be(std::vector<std::byte>& out, T value) {
  const auto* p = reinterpret_cast<const std::byte*>(&value);
  out.insert(out.end(), std::make_reverse_iterator(p + sizeof value), std::make_reverse_iterator(p));
}

// Appends the characters of `text` as bytes.
inline void append_text(std::vector<std::byte>& out, std::string_view text) {
  const auto* p = reinterpret_cast<const std::byte*>(text.data());
  out.insert(out.end(), p, p + text.size());
}

// Returns: a · b, or nothing when it overflows 64 bits.
inline std::optional<std::uint64_t> checked_mul(std::uint64_t a, std::uint64_t b) noexcept {
  std::uint64_t product;
  if (__builtin_mul_overflow(a, b, &product)) return std::nullopt;
  return product;
}

// Returns: a + b, or nothing when it overflows 64 bits.
inline std::optional<std::uint64_t> checked_add(std::uint64_t a, std::uint64_t b) noexcept {
  std::uint64_t sum;
  if (__builtin_add_overflow(a, b, &sum)) return std::nullopt;
  return sum;
}

// Returns: the bytes of `bytes` as a string_view of chars.
inline std::string_view as_chars(std::span<const std::byte> bytes) noexcept {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

}  // namespace sphereocc::io::detail
