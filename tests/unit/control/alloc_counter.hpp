// Counts the heap allocations of the test program, by replacing the global operator new in
// its own translation unit. Off under the sanitizers, which replace operator new themselves.
#pragma once

namespace fbpf::core::control::testing {

// False when the count is not available (sanitizer builds).
[[nodiscard]] bool counting_allocations();
[[nodiscard]] long allocation_count();

}  // namespace fbpf::core::control::testing
