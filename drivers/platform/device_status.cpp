#include "drivers/platform/device_status.hpp"

#include <algorithm>

#include "core/common/enum_names.hpp"

namespace fbpf::drivers::platform {
namespace {

void copy_text(std::array<char, DeviceStatus::kTextBytes>& out, std::string_view text) noexcept {
  const std::size_t n = std::min(text.size(), out.size() - 1);
  std::copy_n(text.data(), n, out.data());
  out[n] = '\0';
}

// In the enumerations' order.
constexpr std::array<const char*, 3> kKindNames = {"camera", "radio", "mocap"};
constexpr std::array<const char*, 5> kStateNames = {"waiting", "open", "streaming", "lost",
                                                    "failed"};

}  // namespace

const char* to_string(DeviceKind kind) noexcept {
  return enum_name(kKindNames, kind);
}

const char* to_string(DeviceState state) noexcept {
  return enum_name(kStateNames, state);
}

void DeviceStatus::set_uri(std::string_view text) noexcept {
  copy_text(uri, text);
}

void DeviceStatus::set_error(int code, std::string_view text) noexcept {
  has_error = true;
  error_code = code;
  copy_text(error, text);
}

std::string DeviceStatus::describe() const {
  std::string text = std::string(to_string(kind)) + " " + std::string(uri_text()) + ": " +
                     to_string(state) + "; " + std::to_string(counters.items) + " items, " +
                     std::to_string(counters.errors) + " errors, " +
                     std::to_string(counters.drops) + " drops, " +
                     std::to_string(counters.timeouts) + " timeouts, " +
                     std::to_string(counters.reopens) + " reopens";
  if (has_error) {
    text += "; last error " + std::to_string(error_code) + ": " + std::string(error_text());
  }
  return text;
}

}  // namespace fbpf::drivers::platform
