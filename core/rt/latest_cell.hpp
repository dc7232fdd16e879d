// LatestCell<T>: the newest value of some state (pose, setpoint, vision result, link status),
// one writer, any number of readers; a generation counter tells each reader whether the value
// is new and how many it missed, as PX4's uORB does (docs/realtime.md §1, §2).
//
// Why a seqlock and not a triple buffer: a triple buffer serves exactly one reader, and the
// pose cell has two (control and radio) and status cells have more; a seqlock serves any number,
// costs one copy of T (not three), and its writer never waits. Its price is that a reader may
// have to retry while a store is in progress; a store is a handful of word stores, so a retry
// loop normally ends at once. If the writer was preempted mid-store on the reader's core (a
// lower-priority writer), spinning cannot help, so a read gives up after kReadAttempts and says
// kBusy; the reader keeps its previous value for that cycle. A reader never acts on a torn
// value: try_read copies out only a value whose sequence number did not change.
//
// Thread context: publish() from the one writer thread; read() on a LatestReader from the
// thread that owns that reader; generation() from any thread. No call allocates, locks,
// throws or blocks. T must be trivially copyable (a bytewise copy is the protocol).
#pragma once

#include <cstdint>

#include "core/rt/cache_line.hpp"
#include "core/rt/seqlock.hpp"

namespace fbpf::core::rt {

enum class ReadStatus : std::uint8_t {
  kFresh,         // a value published since this reader's previous successful read
  kUnchanged,     // the same generation as last time (the value is copied again)
  kNeverWritten,  // nothing published yet; `out` untouched
  kBusy,          // the writer was mid-store for kReadAttempts attempts; `out` untouched
};

struct ReadResult {
  ReadStatus status = ReadStatus::kNeverWritten;
  // Generation of the value copied out: 1 for the first publication, +1 for each one after.
  std::uint64_t generation = 0;
  // Publications this reader never saw: those overwritten between its previous successful read
  // and this one (for the first read, those before the latest one).
  std::uint64_t missed = 0;
};

template <class T>
class alignas(kCacheLineBytes) LatestCell {
 public:
  // Attempts one read makes before reporting kBusy.
  static constexpr int kReadAttempts = 64;

  // Writer: publishes a new value; generation() goes up by one. Wait-free.
  void publish(const T& value) noexcept { seqlock_.store(value); }

  // Any thread: publications so far (0 = never written).
  [[nodiscard]] std::uint64_t generation() const noexcept { return seqlock_.sequence() / 2; }

  // Any thread: copies the newest whole value into `out`; returns its generation, or 0 (with
  // `out` untouched) when nothing was published or the writer stayed mid-store.
  std::uint64_t read(T& out) const noexcept {
    if (seqlock_.sequence() == 0) {
      return 0;  // never written: the sequence only grows, so a later load has one >= 2
    }
    std::uint64_t sequence = 0;
    for (int attempt = 0; attempt < kReadAttempts; ++attempt) {
      if (seqlock_.try_load(out, sequence)) {
        return sequence / 2;
      }
      cpu_relax();
    }
    return 0;
  }

 private:
  Seqlock<T> seqlock_;
};

// One reader's view of a LatestCell: remembers the last generation it read, so that updated() is
// one compare and read() can say how many publications were missed. Thread-bound: owned and used
// by one reader thread; create one per reader.
template <class T>
class LatestReader {
 public:
  explicit LatestReader(const LatestCell<T>& cell) : cell_(&cell) {}

  // True when a publication happened since the last successful read().
  [[nodiscard]] bool updated() const noexcept { return cell_->generation() != last_generation_; }

  // Copies the newest value into `out` (see ReadStatus for when it does not).
  ReadResult read(T& out) noexcept {
    if (cell_->generation() == 0) {
      return {ReadStatus::kNeverWritten, 0, 0};
    }
    const std::uint64_t generation = cell_->read(out);  // leaves `out` alone when it fails
    if (generation == 0) {
      ++busy_count_;
      return {ReadStatus::kBusy, last_generation_, 0};
    }
    if (generation == last_generation_) {
      return {ReadStatus::kUnchanged, generation, 0};
    }
    const std::uint64_t missed = generation - last_generation_ - 1;
    missed_total_ += missed;
    last_generation_ = generation;
    return {ReadStatus::kFresh, generation, missed};
  }

  // Totals over this reader's life, for status and uORB-style "lost" counters.
  [[nodiscard]] std::uint64_t missed_total() const noexcept { return missed_total_; }
  [[nodiscard]] std::uint64_t busy_count() const noexcept { return busy_count_; }
  [[nodiscard]] std::uint64_t last_generation() const noexcept { return last_generation_; }

 private:
  const LatestCell<T>* cell_;
  std::uint64_t last_generation_ = 0;
  std::uint64_t missed_total_ = 0;
  std::uint64_t busy_count_ = 0;
};

}  // namespace fbpf::core::rt
