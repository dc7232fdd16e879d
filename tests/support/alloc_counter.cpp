#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

#include "tests/support/sanitizers.hpp"

namespace {

// Only incremented here and read by the accessors. Relaxed: pure event counters.
std::atomic<std::uint64_t> g_new_calls{0};
std::atomic<std::uint64_t> g_malloc_calls{0};
// initial-exec: a plain thread-pointer access, which itself never allocates.
__attribute__((tls_model("initial-exec"))) thread_local std::uint64_t t_new_calls = 0;

void* counted_new(std::size_t size) {
  g_new_calls.fetch_add(1, std::memory_order_relaxed);
  ++t_new_calls;
  // The replaced operator new takes its memory from malloc, as the default one does.
  if (void* p = std::malloc(size == 0 ? 1 : size)) {  // NOLINT(*-no-malloc,*-owning-memory)
    return p;
  }
  throw std::bad_alloc();
}

#if !FBPF_SANITIZER_OWNS_MALLOC
void count_malloc() {
  g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
}
#endif

}  // namespace

// The allocator replacement itself: operator new, the malloc family and glibc's reserved
// __libc_* entry points are its job.
// NOLINTBEGIN
void* operator new(std::size_t size) {
  return counted_new(size);
}
void* operator new[](std::size_t size) {
  return counted_new(size);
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

#if !FBPF_SANITIZER_OWNS_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  count_malloc();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  count_malloc();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) {
  count_malloc();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count_malloc();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_malloc();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count_malloc();
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) {
    return EINVAL;
  }
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) {
    return ENOMEM;
  }
  *out = p;
  return 0;
}
void* valloc(std::size_t size) {
  count_malloc();
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  count_malloc();
  return __libc_pvalloc(size);
}
void free(void* p) {
  __libc_free(p);
}
}
#endif
// NOLINTEND

namespace fbpf::test {

std::uint64_t new_count() noexcept {
  return g_new_calls.load(std::memory_order_relaxed);
}

std::uint64_t thread_new_count() noexcept {
  return t_new_calls;
}

bool malloc_counting() noexcept {
  return FBPF_SANITIZER_OWNS_MALLOC == 0;
}

std::uint64_t malloc_count() noexcept {
  return g_malloc_calls.load(std::memory_order_relaxed);
}

}  // namespace fbpf::test
