// int64 nanoseconds (`t_ns`, CLOCK_MONOTONIC in fbpf) to a POSIX timespec: pure arithmetic for
// the calls that take one (clock_nanosleep, FUTEX_WAIT). Reading and sleeping on the clock is
// drivers/platform/clock.hpp's. Thread context: any; no allocation, no lock.
#pragma once

#include <cstdint>
#include <ctime>

#include "core/common/units.hpp"

namespace fbpf::core::rt {

[[nodiscard]] constexpr timespec to_timespec(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  return ts;
}

}  // namespace fbpf::core::rt
