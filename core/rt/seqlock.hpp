// Seqlock<T>: one value of a trivially copyable T that one writer overwrites while any number of
// readers copy it; the building block of LatestCell and of the trace buffer's slots.
//
// Thread context: store() from one writer thread at a time; try_load() from any thread.
// Neither allocates nor locks; store() never waits, try_load() makes one attempt.
//
// Why it is written this way (docs/realtime.md §1): a plain memcpy that races with the writer is a
// data race in C++ even if the copy is discarded, so the payload is an array of
// std::atomic<uint64_t> words, stored with release and loaded with acquire:
//   writer: seq = s+1 (relaxed); word stores (release); seq = s+2 (release)
//   reader: s0 = seq (acquire); word loads (acquire); s1 = seq (relaxed);
//           the copy is whole only if s0 == s1 and s0 is even.
// A reader that loads any word of a newer store synchronises with it, so its later load of seq
// sees at least that store's odd number and the copy is discarded. This needs no standalone
// fences (Boehm's relaxed-words-plus-fences variant is equivalent), which matters because TSan
// does not model fences (google/sanitizers#1144) and GCC rejects them under -fsanitize=thread;
// on x86 a release store and an acquire load are plain moves, so the cost is the same.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace fbpf::core::rt {

// A hint to the CPU that this thread is spinning (PAUSE on x86, YIELD on ARM); no system call.
inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

template <class T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>, "a seqlock copies its value bytewise");

 public:
  static constexpr std::size_t kWords =
      (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

  // Writer: replaces the value. Readers that overlap this call see an odd or changed sequence
  // and discard their copy.
  void store(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    const std::uint64_t seq = seq_.load(std::memory_order_relaxed);  // only the writer stores it
    seq_.store(seq + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) {
      // Release: a reader that sees this word also sees the odd sequence number stored above.
      words_[i].store(words[i], std::memory_order_release);
    }
    // Release: a reader that sees seq + 2 also sees every word above.
    seq_.store(seq + 2, std::memory_order_release);
  }

  // Any thread: one attempt to copy the value. True, with `out` whole and `sequence` set to the
  // (even) sequence number it belongs to, unless a store overlapped; then `out` is garbage and
  // must not be used.
  bool try_load(T& out, std::uint64_t& sequence) const noexcept {
    // Acquire: the words read below are at least as new as this sequence number.
    const std::uint64_t before = seq_.load(std::memory_order_acquire);
    if ((before & 1U) != 0) {
      return false;
    }
    std::array<std::uint64_t, kWords> words{};
    for (std::size_t i = 0; i < kWords; ++i) {
      // Acquire: keeps the second sequence load below after every word load.
      words[i] = words_[i].load(std::memory_order_acquire);
    }
    const std::uint64_t after = seq_.load(std::memory_order_relaxed);
    if (before != after) {
      return false;
    }
    std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
    sequence = before;
    return true;
  }

  // Any thread: the current sequence number (even when no store is in progress); each store()
  // adds 2, so sequence / 2 is the number of stores.
  [[nodiscard]] std::uint64_t sequence() const noexcept {
    // Acquire so that a caller that sees a new sequence and then loads sees that store's words.
    return seq_.load(std::memory_order_acquire);
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace fbpf::core::rt
