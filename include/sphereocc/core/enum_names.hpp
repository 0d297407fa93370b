// Enums ↔ names: the one convention of configs, reports and command lines.
// An enum E with names declares, next to E in E's namespace,
//   constexpr auto enum_names(E) { return std::array{std::pair{E::a, "a"sv}, ...}; }
// (found by argument-dependent lookup); name_of, enum_from_name and
// enum_name_list read that one table. Names are matched exactly
// (case-sensitive); an area that also accepts aliases (the taxonomy's names
// of a scene category, say) does so on top of enum_from_name.
#pragma once

#include <concepts>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace sphereocc {

template <class E>
concept named_enum = std::is_enum_v<E> && requires(E e) {
  { enum_names(e).begin()->second } -> std::convertible_to<std::string_view>;
};

// Returns: the name of e; empty for a value the table does not list (a value
// cast from an out-of-range integer).
template <named_enum E>
constexpr std::string_view name_of(E e) {
  for (const auto& [value, name] : enum_names(E{}))
    if (value == e) return name;
  return {};
}

// Returns: the value named `name`, or nullopt when no value has that name.
template <named_enum E>
constexpr std::optional<E> enum_from_name(std::string_view name) {
  for (const auto& [value, n] : enum_names(E{}))
    if (n == name) return value;
  return std::nullopt;
}

// Returns: every name of E in the table's order, as "a, b or c", for
// messages that say what would have been accepted.
template <named_enum E>
std::string enum_name_list() {
  const auto table = enum_names(E{});
  std::string out;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (i) out += i + 1 == table.size() ? " or " : ", ";
    out += table[i].second;
  }
  return out;
}

}  // namespace sphereocc
