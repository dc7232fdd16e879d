#include "tests/unit/control/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define FBPF_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define FBPF_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef FBPF_COUNT_ALLOCATIONS
#define FBPF_COUNT_ALLOCATIONS 1
#endif

namespace {
std::atomic<long> g_allocations{0};
}

#if FBPF_COUNT_ALLOCATIONS
// The allocator replacement itself: malloc, free and owning raw pointers are its job.
// NOLINTBEGIN
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);  // a counter: no ordering needed
  if (void* p = std::malloc(size == 0 ? 1 : size)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
// NOLINTEND
#endif

namespace fbpf::core::control::testing {

bool counting_allocations() {
  return FBPF_COUNT_ALLOCATIONS != 0;
}

long allocation_count() {
  return g_allocations.load(std::memory_order_relaxed);
}

}  // namespace fbpf::core::control::testing
