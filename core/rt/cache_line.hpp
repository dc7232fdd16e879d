// The cache-line size fbpf pads to, so that data written by different threads never shares a
// line (false sharing). Thread context: any (constants only).
//
// Not std::hardware_destructive_interference_size: GCC 12 warns (-Winterference-size) in every
// header that uses it and clang 14 with libstdc++ 12 does not define it (docs/realtime.md §1).
#pragma once

#include <cstddef>

namespace fbpf::core::rt {

// One x86-64 / ARMv8 cache line, in bytes.
inline constexpr std::size_t kCacheLineBytes = 64;

}  // namespace fbpf::core::rt
