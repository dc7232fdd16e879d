// SpscRing<T>: a bounded single-producer single-consumer FIFO (docs/realtime.md §1).
//
// Thread context: exactly one producer thread calls try_push / try_emplace, exactly one
// consumer thread calls front / pop / try_pop; size / empty / capacity are callable from any
// thread (size is a snapshot). The constructor allocates; after it, no call allocates, locks or
// waits: every operation is wait-free, so both sides may be RT threads.
//
// Layout: capacity + 1 slots (one stays empty to tell full from empty, so any capacity works),
// with a cache line of padding slots on both ends of the array. Each index lives on its own
// cache line, and each side keeps a private copy of the other side's index, re-reading the
// shared one only when its copy says "full" (producer) or "empty" (consumer): in steady state
// an operation touches no line the other core owns.
//
// T may be trivially copyable or merely movable; elements are constructed in place and
// destroyed on pop (or by the destructor for what is left).
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

#include "core/rt/cache_line.hpp"

namespace fbpf::core::rt {

template <class T>
class SpscRing {
 public:
  using value_type = T;

  // Room for `capacity` elements (at least 1). Allocates; call before the RT threads start.
  explicit SpscRing(std::size_t capacity)
      : slot_count_((capacity < 1 ? 1 : capacity) + 1),
        storage_(std::make_unique<Slot[]>(slot_count_ + 2 * kPaddingSlots)) {}

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  ~SpscRing() {
    while (front() != nullptr) {
      pop();
    }
  }

  // Producer: constructs an element in place at the back. False, and nothing is constructed,
  // when the ring is full.
  template <class... Args>
  bool try_emplace(Args&&... args) noexcept(std::is_nothrow_constructible_v<T, Args&&...>) {
    // Only this thread writes write_index_: relaxed reads its own last store.
    const std::size_t write = write_index_.load(std::memory_order_relaxed);
    const std::size_t next = advance(write);
    if (next == read_index_cache_) {
      // Acquire pairs with the consumer's release in pop(): the element it destroyed in that
      // slot is gone before we construct a new one there.
      read_index_cache_ = read_index_.load(std::memory_order_acquire);
      if (next == read_index_cache_) {
        return false;
      }
    }
    ::new (static_cast<void*>(slot(write))) T(std::forward<Args>(args)...);
    // Release publishes the constructed element to the consumer's acquire in front().
    write_index_.store(next, std::memory_order_release);
    return true;
  }

  // Producer: copies or moves `value` in; false when full.
  bool try_push(const T& value) noexcept(std::is_nothrow_copy_constructible_v<T>) {
    return try_emplace(value);
  }
  bool try_push(T&& value) noexcept(std::is_nothrow_move_constructible_v<T>) {
    return try_emplace(std::move(value));
  }

  // Consumer: the oldest element, or nullptr when empty. The pointer stays valid until pop().
  [[nodiscard]] T* front() noexcept {
    // Only this thread writes read_index_.
    const std::size_t read = read_index_.load(std::memory_order_relaxed);
    if (read == write_index_cache_) {
      // Acquire pairs with the producer's release in try_emplace(): the element is complete.
      write_index_cache_ = write_index_.load(std::memory_order_acquire);
      if (read == write_index_cache_) {
        return nullptr;
      }
    }
    return std::launder(reinterpret_cast<T*>(slot(read)));
  }

  // Consumer: destroys the oldest element. Only after front() returned non-null.
  void pop() noexcept {
    const std::size_t read = read_index_.load(std::memory_order_relaxed);
    // The cached index is what front() checked; popping without a non-null front() first would
    // walk past it.
    assert(read != write_index_cache_ && "pop() without a non-null front()");
    std::launder(reinterpret_cast<T*>(slot(read)))->~T();
    // Release: the destruction above happens before the producer reuses the slot.
    read_index_.store(advance(read), std::memory_order_release);
  }

  // Consumer: moves the oldest element into `out` and pops it; false when empty.
  bool try_pop(T& out) noexcept(std::is_nothrow_move_assignable_v<T>) {
    // front() and pop() in one: the own index is loaded once.
    const std::size_t read = read_index_.load(std::memory_order_relaxed);
    if (read == write_index_cache_) {
      // Acquire pairs with the producer's release in try_emplace().
      write_index_cache_ = write_index_.load(std::memory_order_acquire);
      if (read == write_index_cache_) {
        return false;
      }
    }
    T* element = std::launder(reinterpret_cast<T*>(slot(read)));
    out = std::move(*element);
    element->~T();
    // Release: the destruction above happens before the producer reuses the slot.
    read_index_.store(advance(read), std::memory_order_release);
    return true;
  }

  // Any thread: the number of elements at the moment of the two loads (exact only when called
  // by one of the two sides while the other is idle).
  [[nodiscard]] std::size_t size() const noexcept {
    const std::size_t write = write_index_.load(std::memory_order_acquire);
    const std::size_t read = read_index_.load(std::memory_order_acquire);
    return write >= read ? write - read : write + slot_count_ - read;
  }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }
  [[nodiscard]] std::size_t capacity() const noexcept { return slot_count_ - 1; }

 private:
  struct Slot {
    alignas(T) std::byte bytes[sizeof(T)];
  };
  // Enough padding slots to fill a cache line on each side of the array.
  static constexpr std::size_t kPaddingSlots = (kCacheLineBytes - 1) / sizeof(Slot) + 1;

  [[nodiscard]] std::size_t advance(std::size_t index) const noexcept {
    const std::size_t next = index + 1;
    return next == slot_count_ ? 0 : next;
  }
  [[nodiscard]] std::byte* slot(std::size_t index) noexcept {
    return storage_[index + kPaddingSlots].bytes;
  }

  // Read-only after construction; shared by both sides.
  const std::size_t slot_count_;
  const std::unique_ptr<Slot[]> storage_;

  // Producer's line: the index it publishes, then its private copy of the consumer's index.
  alignas(kCacheLineBytes) std::atomic<std::size_t> write_index_{0};
  alignas(kCacheLineBytes) std::size_t read_index_cache_ = 0;
  // Consumer's line: the index it publishes, then its private copy of the producer's index.
  alignas(kCacheLineBytes) std::atomic<std::size_t> read_index_{0};
  alignas(kCacheLineBytes) std::size_t write_index_cache_ = 0;
};

}  // namespace fbpf::core::rt
