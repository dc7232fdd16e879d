// fbpf's one units header: time in int64 nanoseconds of CLOCK_MONOTONIC (`t_ns`, docs/style.md
// §2) and angles in radians, with the conversions every module shares. Pure constants.
// Thread context: any.
#pragma once

#include <cstdint>
#include <numbers>

namespace fbpf::core {

inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;
inline constexpr double kNsPerSecond = 1e9;  // for floating-point seconds ↔ ns

inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Whole nanoseconds of a time in seconds, and seconds of a time in nanoseconds.
[[nodiscard]] constexpr std::int64_t seconds_to_ns(double t_s) noexcept {
  return static_cast<std::int64_t>(t_s * kNsPerSecond);
}
[[nodiscard]] constexpr double ns_to_seconds(std::int64_t t_ns) noexcept {
  return static_cast<double>(t_ns) / kNsPerSecond;
}

}  // namespace fbpf::core
