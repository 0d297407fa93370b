// Element types: the one vocabulary for what an array holds. npy files
// (io/npy.hpp), safetensors files (io/safetensors.hpp) and runtime tensors
// (runtime/tensor.hpp) all name their elements by `dtype`; each file format
// maps its own spellings onto it in a table of its own and supports the
// subset that table lists. Names (core/enum_names.hpp) are the short forms
// "bool", "u8", "i32", "f32", ...: bits and kind, never numpy's byte counts,
// so that "i8" always means an 8-bit integer.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

#include "sphereocc/core/enum_names.hpp"

namespace sphereocc {

// Every element type a file this library reads may declare. The formats'
// 4-, 6- and 8-bit floats and the complex type are known (so that a file
// holding them is parsed and its sizes checked) but have no C++ element type.
enum class dtype : std::uint8_t {
  boolean,
  u8,
  i8,
  u16,
  i16,
  u32,
  i32,
  u64,
  i64,
  f16,
  bf16,
  f32,
  f64,
  c64,  // two f32
  f4_e2m1,
  f6_e2m3,
  f6_e3m2,
  f8_e5m2,
  f8_e4m3,
  f8_e8m0,
  f8_e4m3fnuz,
  f8_e5m2fnuz
};

constexpr auto enum_names(dtype) {
  using namespace std::string_view_literals;
  return std::array{
      std::pair{dtype::boolean, "bool"sv},
      std::pair{dtype::u8, "u8"sv},
      std::pair{dtype::i8, "i8"sv},
      std::pair{dtype::u16, "u16"sv},
      std::pair{dtype::i16, "i16"sv},
      std::pair{dtype::u32, "u32"sv},
      std::pair{dtype::i32, "i32"sv},
      std::pair{dtype::u64, "u64"sv},
      std::pair{dtype::i64, "i64"sv},
      std::pair{dtype::f16, "f16"sv},
      std::pair{dtype::bf16, "bf16"sv},
      std::pair{dtype::f32, "f32"sv},
      std::pair{dtype::f64, "f64"sv},
      std::pair{dtype::c64, "c64"sv},
      std::pair{dtype::f4_e2m1, "f4_e2m1"sv},
      std::pair{dtype::f6_e2m3, "f6_e2m3"sv},
      std::pair{dtype::f6_e3m2, "f6_e3m2"sv},
      std::pair{dtype::f8_e5m2, "f8_e5m2"sv},
      std::pair{dtype::f8_e4m3, "f8_e4m3"sv},
      std::pair{dtype::f8_e8m0, "f8_e8m0"sv},
      std::pair{dtype::f8_e4m3fnuz, "f8_e4m3fnuz"sv},
      std::pair{dtype::f8_e5m2fnuz, "f8_e5m2fnuz"sv},
  };
}

// Returns: the bits of one element of `type` (8 for bool); 0 for a value
// outside the enum.
constexpr std::size_t dtype_bits(dtype type) noexcept {
  switch (type) {
    case dtype::f4_e2m1: return 4;
    case dtype::f6_e2m3:
    case dtype::f6_e3m2: return 6;
    case dtype::boolean:
    case dtype::u8:
    case dtype::i8:
    case dtype::f8_e5m2:
    case dtype::f8_e4m3:
    case dtype::f8_e8m0:
    case dtype::f8_e4m3fnuz:
    case dtype::f8_e5m2fnuz: return 8;
    case dtype::u16:
    case dtype::i16:
    case dtype::f16:
    case dtype::bf16: return 16;
    case dtype::u32:
    case dtype::i32:
    case dtype::f32: return 32;
    case dtype::u64:
    case dtype::i64:
    case dtype::f64:
    case dtype::c64: return 64;
  }
  return 0;
}

// Returns: the bytes of one element of `type`; 0 for the sub-byte types
// (f4_e2m1, f6_*), whose elements are packed.
constexpr std::size_t dtype_size(dtype type) noexcept { return dtype_bits(type) % 8 ? 0 : dtype_bits(type) / 8; }

// The C++ types that hold one element of a dtype.
template <class T>
concept dtype_element =
    std::same_as<T, bool> || std::same_as<T, std::uint8_t> || std::same_as<T, std::int8_t> ||
    std::same_as<T, std::uint16_t> || std::same_as<T, std::int16_t> || std::same_as<T, std::uint32_t> ||
    std::same_as<T, std::int32_t> || std::same_as<T, std::uint64_t> || std::same_as<T, std::int64_t> ||
    std::same_as<T, float> || std::same_as<T, double>;

// The dtype of the C++ element type T.
template <dtype_element T>
inline constexpr dtype dtype_of = std::same_as<T, bool>            ? dtype::boolean
                                  : std::same_as<T, std::uint8_t>  ? dtype::u8
                                  : std::same_as<T, std::int8_t>   ? dtype::i8
                                  : std::same_as<T, std::uint16_t> ? dtype::u16
                                  : std::same_as<T, std::int16_t>  ? dtype::i16
                                  : std::same_as<T, std::uint32_t> ? dtype::u32
                                  : std::same_as<T, std::int32_t>  ? dtype::i32
                                  : std::same_as<T, std::uint64_t> ? dtype::u64
                                  : std::same_as<T, std::int64_t>  ? dtype::i64
                                  : std::same_as<T, float>         ? dtype::f32
                                                                   : dtype::f64;

}  // namespace sphereocc
