// An enumeration's names from a table in the enumeration's order: to_string() in one line and
// no switch to keep in step with the enumerators.
// Thread context: any (constexpr).
#pragma once

#include <array>
#include <cstddef>

namespace fbpf {

// names[value], or "?" for a value beyond the table.
template <class Enum, std::size_t N>
[[nodiscard]] constexpr const char* enum_name(const std::array<const char*, N>& names, Enum value) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : "?";
}

}  // namespace fbpf
