// CLOCK_MONOTONIC for the drivers: now, and an absolute sleep that retries EINTR.
// Thread context: any.
#pragma once

#include <cstdint>

namespace fbpf::drivers::camera {

[[nodiscard]] std::int64_t monotonic_ns() noexcept;
// Sleeps until CLOCK_MONOTONIC reaches `t_ns` (returns at once if it has).
void sleep_until_ns(std::int64_t t_ns) noexcept;

}  // namespace fbpf::drivers::camera
