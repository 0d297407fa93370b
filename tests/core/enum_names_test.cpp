// The enum ↔ name convention (core/enum_names.hpp) on an enum of the test's
// own, and every table of the library: names unique and non-empty, each
// value's name read back to the value.
#include <catch2/catch.hpp>

#include <set>
#include <string>

#include "sphereocc/core/dtype.hpp"
#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/metrics/partitions.hpp"
#include "sphereocc/metrics/protocol.hpp"
#include "sphereocc/sim/synthetic_scene.hpp"
#include "sphereocc/spherical_image/cubemap.hpp"
#include "sphereocc/spherical_image/interpolation.hpp"

namespace colour_test {
enum class colour { red, green, blue };
constexpr auto enum_names(colour) {
  using namespace std::string_view_literals;
  return std::array{std::pair{colour::red, "red"sv}, std::pair{colour::green, "green"sv},
                    std::pair{colour::blue, "blue"sv}};
}
enum class unnamed { a };
}  // namespace colour_test

namespace {
template <class E>
void check_table() {
  std::set<std::string_view> names;
  for (const auto& [value, name] : enum_names(E{})) {
    INFO(name);
    CHECK(!name.empty());
    CHECK(names.insert(name).second);
    CHECK(sphereocc::name_of(value) == name);
    CHECK(sphereocc::enum_from_name<E>(name) == value);
  }
}
}  // namespace

TEST_CASE("name_of, enum_from_name and enum_name_list read one table", "[enum_names]") {
  using colour_test::colour;
  static_assert(sphereocc::named_enum<colour>);
  static_assert(!sphereocc::named_enum<colour_test::unnamed>);
  static_assert(!sphereocc::named_enum<int>);
  static_assert(sphereocc::name_of(colour::green) == "green");
  static_assert(sphereocc::enum_from_name<colour>("blue") == colour::blue);
  CHECK_FALSE(sphereocc::enum_from_name<colour>("Blue"));  // exact, case included
  CHECK_FALSE(sphereocc::enum_from_name<colour>(""));
  CHECK(sphereocc::name_of(static_cast<colour>(7)).empty());
  CHECK(sphereocc::enum_name_list<colour>() == "red, green or blue");
  check_table<colour>();
}

TEST_CASE("the library's named enums have unique names that read back", "[enum_names]") {
  check_table<sphereocc::sim::scene_kind>();
  check_table<sphereocc::protocol>();
  check_table<sphereocc::dtype>();
  check_table<sphereocc::image_interpolation>();
  check_table<sphereocc::cube_layout>();
  check_table<sphereocc::azimuth_origin>();
  CHECK(sphereocc::enum_name_list<sphereocc::cube_layout>() == "horizon, dice, list or dict");
  CHECK(sphereocc::enum_name_list<sphereocc::protocol>() == "surroundocc or occ3d");
  CHECK_THROWS_WITH(sphereocc::protocol_by_name("OCC3D"), Catch::Contains("(surroundocc or occ3d)"));
}
