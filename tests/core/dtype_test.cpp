// The element types and shapes (core/dtype.hpp, core/shape.hpp) and the
// formats' tables that map their own spellings onto them.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

#include "sphereocc/core/dtype.hpp"
#include "sphereocc/core/shape.hpp"
#include "sphereocc/io/npy.hpp"
#include "sphereocc/io/safetensors.hpp"

using sphereocc::dtype;
using sphereocc::shape;

namespace {
template <class T>
void check_element() {
  INFO(sphereocc::name_of(sphereocc::dtype_of<T>));
  CHECK(sphereocc::dtype_size(sphereocc::dtype_of<T>) == sizeof(T));
}
}  // namespace

TEST_CASE("every C++ element type has the dtype of its size", "[dtype]") {
  check_element<bool>();
  check_element<std::uint8_t>();
  check_element<std::int8_t>();
  check_element<std::uint16_t>();
  check_element<std::int16_t>();
  check_element<std::uint32_t>();
  check_element<std::int32_t>();
  check_element<std::uint64_t>();
  check_element<std::int64_t>();
  check_element<float>();
  check_element<double>();
  CHECK(sphereocc::dtype_bits(dtype::f4_e2m1) == 4);
  CHECK(sphereocc::dtype_size(dtype::f4_e2m1) == 0);  // packed, no whole byte
  CHECK(sphereocc::dtype_bits(dtype::f6_e3m2) == 6);
  CHECK(sphereocc::dtype_size(dtype::bf16) == 2);
  CHECK(sphereocc::dtype_size(dtype::c64) == 8);
  CHECK(sphereocc::dtype_bits(static_cast<dtype>(200)) == 0);
  CHECK(sphereocc::name_of(dtype::i8) == "i8");  // 8 bits, never numpy's 8 bytes
}

TEST_CASE("the npy and safetensors tables name each dtype once", "[dtype]") {
  std::set<dtype> npy, safetensors;
  for (const auto& [type, code] : sphereocc::io::npy_dtypes) {
    CHECK(npy.insert(type).second);
    CHECK(sphereocc::io::npy_code(type) == code);
    // numpy's codes are the kind letter and the byte count.
    CHECK(code.substr(1) == std::to_string(sphereocc::dtype_size(type)));
  }
  CHECK(sphereocc::io::npy_code(dtype::bf16).empty());
  CHECK(sphereocc::io::npy_code(dtype::i64) == "i8");
  for (const auto& [type, name] : sphereocc::io::safetensors_dtypes) {
    INFO(name);
    CHECK(safetensors.insert(type).second);
    CHECK(sphereocc::io::safetensors_name(type) == name);
    CHECK(sphereocc::io::safetensors_dtype_from_name(name) == type);
    CHECK(sphereocc::dtype_bits(type) > 0);
  }
  CHECK(safetensors.size() == enum_names(dtype{}).size());  // safetensors knows every dtype
  CHECK(sphereocc::io::safetensors_name(dtype::f4_e2m1) == "F4");
  CHECK_FALSE(sphereocc::io::safetensors_dtype_from_name("f32"));
}

TEST_CASE("a shape keeps its invariant", "[shape]") {
  const shape s{2, 3, 5};
  CHECK(s.rank() == 3);
  CHECK(s.numel() == 30);
  CHECK(s[1] == 3);
  CHECK(s.back() == 5);
  CHECK(s.back(2) == 2);
  CHECK(s.str() == "[2, 3, 5]");
  CHECK(shape{}.numel() == 1);
  CHECK(shape{}.str() == "[]");
  CHECK(shape{7}.str() == "[7]");
  CHECK(shape{4, 0, 9}.numel() == 0);
  CHECK(s == shape{2, 3, 5});
  CHECK_FALSE(s == shape{2, 3});
  CHECK_THROWS_AS(s[3], std::out_of_range);
  CHECK_THROWS_AS(s.back(3), std::out_of_range);
  CHECK_THROWS_AS((shape{2, -1}), std::invalid_argument);
  CHECK_THROWS_AS((shape{1ll << 32, 1ll << 32}), std::invalid_argument);  // 2^64 elements
  // An extent of 0 makes any product safe.
  CHECK(shape{0, std::numeric_limits<std::int64_t>::max(), 2}.numel() == 0);
  const std::vector<std::int64_t> ones(sphereocc::max_shape_rank, 1), more(sphereocc::max_shape_rank + 1, 1);
  CHECK(shape(ones).rank() == sphereocc::max_shape_rank);
  CHECK_THROWS_AS(shape(more), std::invalid_argument);
  const std::vector<std::uint64_t> raw{1ull << 63, 0};
  CHECK(sphereocc::extents_text(std::span<const std::uint64_t>(raw)) == "[9223372036854775808, 0]");
}
