// Counts the calling thread's C++ heap allocations (global operator new is replaced in
// alloc_counter.cpp), so that a test can prove a path allocates nothing.
#pragma once

#include <cstdint>

namespace fbpf::test {

[[nodiscard]] std::uint64_t thread_allocations() noexcept;

}  // namespace fbpf::test
