// The allocation counter counts: operator new in the process and per thread, malloc where it is
// replaced; another thread's allocations stay out of this thread's count.
#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace fbpf::test {
namespace {

// Where the allocations escape to, so that the compiler cannot elide a new/delete or
// malloc/free pair.
void* volatile g_sink = nullptr;

TEST(AllocCounter, CountsOperatorNewInTheProcessAndOnTheThread) {
  const std::uint64_t process = new_count();
  const std::uint64_t thread = thread_new_count();
  auto one = std::make_unique<int>(1);
  g_sink = one.get();
  std::vector<int> many(1000);
  g_sink = many.data();
  const std::uint64_t process_after = new_count();
  const std::uint64_t thread_after = thread_new_count();
  EXPECT_EQ(process_after - process, 2U);
  EXPECT_EQ(thread_after - thread, 2U);
}

TEST(AllocCounter, AnotherThreadsAllocationsAreNotThisThreads) {
  std::atomic<bool> go{false};
  std::uint64_t worker_count = 0;
  // Started (which allocates on this thread) before the reads; it allocates only after `go`.
  std::thread worker([&] {
    while (!go.load(std::memory_order_acquire)) {
      std::this_thread::yield();
    }
    const std::uint64_t before = thread_new_count();
    auto a = std::make_unique<double>(2.0);
    g_sink = a.get();
    auto b = std::make_unique<double>(3.0);
    g_sink = b.get();
    worker_count = thread_new_count() - before;
  });
  const std::uint64_t process = new_count();
  const std::uint64_t thread = thread_new_count();
  go.store(true, std::memory_order_release);
  worker.join();
  const std::uint64_t process_after = new_count();
  const std::uint64_t thread_after = thread_new_count();
  EXPECT_EQ(worker_count, 2U);
  EXPECT_GE(process_after - process, 2U);
  EXPECT_EQ(thread_after - thread, 0U);
}

TEST(AllocCounter, CountsMallocWhereItIsReplaced) {
  if (!malloc_counting()) {
    GTEST_SKIP() << "malloc is the sanitizer's in this build";
  }
  const std::uint64_t before = malloc_count();
  // What is counted is malloc itself.
  void* p = std::malloc(64);  // NOLINT(*-no-malloc,*-owning-memory)
  g_sink = p;
  const std::uint64_t after = malloc_count();
  EXPECT_EQ(after - before, 1U);
  std::free(p);  // NOLINT(*-no-malloc,*-owning-memory)
}

}  // namespace
}  // namespace fbpf::test
