// An enumeration's names from a table in the enumeration's order: to_string() and parsing in one
// line each, and no switch to keep in step with the enumerators.
// Thread context: any (constexpr).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace fbpf {

// names[value], or "?" for a value beyond the table.
template <class Enum, std::size_t N>
[[nodiscard]] constexpr const char* enum_name(const std::array<const char*, N>& names, Enum value) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : "?";
}

// The enumerator whose name is `name`, or nothing (`Name` is const char* or std::string_view).
template <class Enum, class Name, std::size_t N>
[[nodiscard]] constexpr std::optional<Enum> enum_from_name(const std::array<Name, N>& names,
                                                           std::string_view name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (std::string_view(names[i]) == name) {
      return static_cast<Enum>(i);
    }
  }
  return std::nullopt;
}

}  // namespace fbpf
