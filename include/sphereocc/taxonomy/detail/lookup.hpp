// Lookups in the constexpr tables of the taxonomy: by id and by name.
#pragma once

#include <algorithm>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace sphereocc::detail {

// Returns: the row of table whose id is id.
// Throws std::out_of_range naming `what` and the id when there is none.
template <class Table>
constexpr const auto& row_by_id(const Table& table, int id, std::string_view what) {
  for (const auto& row : table)
    if (row.id == id) return row;
  // Appended piecewise: GCC 12 warns (-Wrestrict, a false positive) on a
  // chain of operator+ that starts from a string_view.
  std::string message(what);
  message.append(" ").append(std::to_string(id)).append(" does not exist");
  throw std::out_of_range(message);
}

// Returns: a == b ignoring ASCII case.
constexpr bool equal_ignoring_case(std::string_view a, std::string_view b) {
  auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [&](char x, char y) { return lower(x) == lower(y); });
}

// Returns: the id of the first row one of whose `names` members equals name
// ignoring ASCII case, or nullopt.
template <class Table, class... Names>
constexpr std::optional<int> id_by_name(const Table& table, std::string_view name, Names... names) {
  for (const auto& row : table)
    if ((equal_ignoring_case(row.*names, name) || ...)) return row.id;
  return std::nullopt;
}

}  // namespace sphereocc::detail
