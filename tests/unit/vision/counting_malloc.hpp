// A counting allocator for allocation-free claims: this object file replaces malloc, calloc,
// realloc, posix_memalign, aligned_alloc, memalign, valloc and pvalloc in the program that
// links it (operator new and OpenCV's fastMalloc go through them), counts every call, and
// forwards to glibc's own implementation. Under sanitizers (which own malloc) nothing is
// replaced and counting_available() is false.
// Thread context: any (the counter is a relaxed atomic).
#pragma once

#include <cstdint>

namespace fbpf::test {

[[nodiscard]] bool counting_available();
// Allocation calls in this process so far.
[[nodiscard]] std::uint64_t allocation_count();

}  // namespace fbpf::test
