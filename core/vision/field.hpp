// Interlaced video: which lines of the picture a frame holds, or which of them to read. One
// type for the camera's frames and options, the tracker and the renderer, modelled on V4L2's
// field order (enum v4l2_field: https://docs.kernel.org/userspace-api/media/v4l/field-order.html).
// An analog frame is two fields, the top one on the frame's even lines 0, 2, 4... and the bottom
// one on its odd lines, exposed half a frame apart.
// Thread context: any (values and pure functions).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace fbpf::core::vision {

enum class Field : std::uint8_t {
  // A whole frame of one exposure (V4L2_FIELD_NONE). As a request (the camera's field option,
  // the tracker's field): whole frames, not split into fields, woven ones included.
  kProgressive,
  kInterlaced,  // a whole frame of both fields woven line by line (V4L2_FIELD_INTERLACED)
  kTop,         // one field: the frame's even lines (V4L2_FIELD_TOP)
  kBottom,      // one field: the frame's odd lines (V4L2_FIELD_BOTTOM)
  kAlternate,   // the camera's option: top and bottom fields in turn (V4L2_FIELD_ALTERNATE)
};

// "progressive", "interlaced", "top", "bottom", "alternate".
[[nodiscard]] const char* to_string(Field field);

// kTop or kBottom: a single field of a frame.
[[nodiscard]] constexpr bool is_one_field(Field field) {
  return field == Field::kTop || field == Field::kBottom;
}

// The tracker's names (configuration vision.field, `fbpf track --field`): "none" for whole
// frames, "even" for the top field, "odd" for the bottom one; other fields have none (nullptr).
[[nodiscard]] const char* parity_name(Field field);
[[nodiscard]] std::optional<Field> parse_parity(std::string_view name);

}  // namespace fbpf::core::vision
