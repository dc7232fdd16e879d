// Counts heap allocations, so that a test or a benchmark can prove (or measure) what a path
// allocates. Linking fbpf_test_alloc_counter (an object library: its definitions always win)
// replaces the program's global operator new/new[] and, where no sanitizer owns malloc, the malloc
// family too (malloc, calloc, realloc, posix_memalign, aligned_alloc, memalign, valloc, pvalloc:
// they forward to glibc's own). Take differences of two reads around the code under test.
// Thread context: any (relaxed atomics; the per-thread count is thread_local).
#pragma once

#include <cstdint>

namespace fbpf::test {

// Calls of the global operator new and new[] (C++ heap allocations): every build counts them.
[[nodiscard]] std::uint64_t new_count() noexcept;         // in the whole process
[[nodiscard]] std::uint64_t thread_new_count() noexcept;  // on the calling thread

// Every heap allocation of the process (operator new goes through malloc, and so does C code
// such as OpenCV's fastMalloc). False under sanitizers, which own malloc: malloc_count() then
// stays 0.
[[nodiscard]] bool malloc_counting() noexcept;
[[nodiscard]] std::uint64_t malloc_count() noexcept;

}  // namespace fbpf::test
