#include "core/proto/crtp/quaternion.hpp"

#include <cmath>
#include <numbers>

namespace fbpf::core::proto::crtp {

namespace {

// The largest value the second-largest component of a unit quaternion can take.
constexpr float kSmallMax = std::numbers::sqrt2_v<float> / 2.0F;
constexpr std::uint32_t kMagnitudeMask = (1U << 9) - 1U;

}  // namespace

std::uint32_t compress_quaternion(const Quaternion& q) {
  std::array<float, 4> v = {q.x, q.y, q.z, q.w};
  const float norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (!std::isfinite(norm) || norm < 1e-9F) {
    v = {0.0F, 0.0F, 0.0F, 1.0F};
  } else {
    for (float& c : v) {
      c /= norm;
    }
  }
  std::uint32_t largest = 0;
  for (std::uint32_t i = 1; i < 4; ++i) {
    if (std::fabs(v[i]) > std::fabs(v[largest])) {
      largest = i;
    }
  }
  const bool negate = v[largest] < 0.0F;
  std::uint32_t compressed = largest;
  for (std::uint32_t i = 0; i < 4; ++i) {
    if (i == largest) {
      continue;
    }
    const std::uint32_t sign = (v[i] < 0.0F) != negate ? 1U : 0U;
    // Rounded as the firmware's quatcompress rounds (+0.5 and truncation of a value >= 0), so
    // that the bits are the firmware's own.
    auto magnitude = static_cast<std::uint32_t>(
        // NOLINTNEXTLINE(bugprone-incorrect-roundings)
        static_cast<float>(kMagnitudeMask) * std::fabs(v[i]) / kSmallMax + 0.5F);
    magnitude = magnitude > kMagnitudeMask ? kMagnitudeMask : magnitude;
    compressed = (compressed << 10) | (sign << 9) | magnitude;
  }
  return compressed;
}

Quaternion decompress_quaternion(std::uint32_t compressed) {
  std::array<float, 4> v{};
  const std::uint32_t largest = compressed >> 30;
  float sum_squares = 0.0F;
  for (int i = 3; i >= 0; --i) {
    if (static_cast<std::uint32_t>(i) == largest) {
      continue;
    }
    const std::uint32_t magnitude = compressed & kMagnitudeMask;
    const bool negative = ((compressed >> 9) & 1U) != 0U;
    compressed >>= 10;
    float value = kSmallMax * static_cast<float>(magnitude) / static_cast<float>(kMagnitudeMask);
    value = negative ? -value : value;
    v[static_cast<std::size_t>(i)] = value;
    sum_squares += value * value;
  }
  // Garbage input can make the three small components exceed 1 in total: clamp at 0.
  v[largest] = std::sqrt(std::fmax(0.0F, 1.0F - sum_squares));
  return {v[0], v[1], v[2], v[3]};
}

}  // namespace fbpf::core::proto::crtp
