// RT event log: RT threads log by pushing fixed-size binary records (event id, timestamp, up to
// four numbers) into their own SpscRing; a drain on a normal thread formats them into spdlog
// (drivers/platform/event_drain.hpp, with the event's format string from a catalogue registered
// at start-up; docs/design.md §1, docs/realtime.md §4: spdlog itself locks and formats on the
// caller's thread, so RT threads never call it). When a ring is full the record is dropped and
// counted; the drain reports drops.
//
// Thread context: EventLog::log() on the one RT thread that owns that log (no formatting,
// allocation, lock or exception: a 48-byte copy into the ring); try_pop() on the drain thread.
#pragma once

#include <array>
#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>

#include "core/rt/counter.hpp"
#include "core/rt/spsc_ring.hpp"

namespace fbpf::core::rt {

inline constexpr std::size_t kEventArgs = 4;

struct EventRecord {
  std::int64_t t_ns = 0;  // CLOCK_MONOTONIC
  std::uint32_t event_id = 0;
  std::uint32_t arg_count = 0;
  std::array<std::uint64_t, kEventArgs> args{};  // bit patterns; the catalogue says the types
};
static_assert(sizeof(EventRecord) == 48);

// One RT thread's log.
class EventLog {
 public:
  // Room for `capacity` records before drops start. Allocates.
  explicit EventLog(std::size_t capacity) : ring_(capacity) {}

  // Owner (RT) thread: queues event `id` at t_ns with up to four numeric arguments (integers or
  // floating point, matching the catalogue's kinds). False, and counted as dropped, when full.
  template <class... Args>
  requires(sizeof...(Args) <= kEventArgs &&
           ((std::integral<Args> ||
             std::floating_point<Args>)&&...)) bool log(std::uint32_t id, std::int64_t t_ns,
                                                        Args... args) noexcept {
    EventRecord record{t_ns, id, static_cast<std::uint32_t>(sizeof...(Args)), {}};
    std::size_t i = 0;
    ((record.args[i++] = to_bits(args)), ...);
    if (!ring_.try_push(record)) {
      dropped_.add();
      return false;
    }
    return true;
  }

  // Drain thread: the oldest record, if any.
  bool try_pop(EventRecord& out) noexcept { return ring_.try_pop(out); }
  // Any thread: records dropped because the ring was full.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(); }

 private:
  template <class T>
  static std::uint64_t to_bits(T value) noexcept {
    if constexpr (std::floating_point<T>) {
      return std::bit_cast<std::uint64_t>(static_cast<double>(value));
    } else if constexpr (std::signed_integral<T>) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(value));
    } else {
      return static_cast<std::uint64_t>(value);
    }
  }

  SpscRing<EventRecord> ring_;
  Counter dropped_;
};

}  // namespace fbpf::core::rt
