#include "core/vision/field.hpp"

#include <array>
#include <cstddef>

#include "core/common/enum_names.hpp"

namespace fbpf::core::vision {

const char* to_string(Field field) {
  constexpr std::array<const char*, 5> kNames = {"progressive", "interlaced", "top", "bottom",
                                                 "alternate"};
  return enum_name(kNames, field);
}

const char* parity_name(Field field) {
  constexpr std::array<const char*, 5> kNames = {"none", nullptr, "even", "odd", nullptr};
  const auto i = static_cast<std::size_t>(field);
  return i < kNames.size() ? kNames[i] : nullptr;
}

std::optional<Field> parse_parity(std::string_view name) {
  for (Field f : {Field::kProgressive, Field::kTop, Field::kBottom}) {
    if (name == parity_name(f)) return f;
  }
  return std::nullopt;
}

}  // namespace fbpf::core::vision
