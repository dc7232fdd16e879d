// RT event log: RT threads log by pushing fixed-size binary records (event id, timestamp, up to
// four numbers) into their own SpscRing; a drain on a normal thread formats them into spdlog
// with the event's format string from a catalogue registered at start-up (docs/design.md §1,
// docs/realtime.md §4: spdlog itself locks and formats on the caller's thread, so RT threads never
// call it). When a ring is full the record is dropped and counted; the drain reports drops.
//
// Thread context: EventCatalog and EventDrain setup at start-up (they allocate and may fail);
// EventLog::log() on the one RT thread that owns that log (no formatting, allocation, lock or
// exception: a 48-byte copy into the ring); EventDrain::drain() on one normal thread.
#pragma once

#include <array>
#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "core/common/expected.hpp"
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

enum class ArgKind : std::uint8_t { kInt, kUint, kDouble };

// The events a daemon can log: id -> level, fmt format string and argument types.
class EventCatalog {
 public:
  // `arg_kinds` has one letter per argument, at most four: 'i' int64, 'u' uint64, 'f' double.
  // The format is checked against them now, so a bad one fails at start-up, not in the drain.
  Expected<void> add(std::uint32_t id, spdlog::level::level_enum level, std::string format,
                     const std::string& arg_kinds);

  struct Entry {
    std::uint32_t id = 0;
    spdlog::level::level_enum level = spdlog::level::info;
    std::string format;
    std::vector<ArgKind> kinds;
  };
  // The entry for `id`, or nullptr.
  [[nodiscard]] const Entry* find(std::uint32_t id) const;

 private:
  std::vector<Entry> entries_;  // sorted by id
};

// Formats one record with its catalogue entry (the drain's work; public for tests). A record
// whose argument count differs from the entry's is formatted with what it has, and an error in
// formatting yields a message that says so instead of throwing.
[[nodiscard]] std::string format_event(const EventCatalog::Entry& entry, const EventRecord& record);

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

// Formats every thread's pending records into a spdlog logger. Each line carries the record's
// own time (CLOCK_MONOTONIC mapped to the wall clock once, at construction) and the thread name.
class EventDrain {
 public:
  EventDrain(const EventCatalog& catalog, std::shared_ptr<spdlog::logger> logger);

  // Start-up: registers a thread's log; `log` must outlive the drain.
  void add_source(std::string thread_name, EventLog& log);

  // Drain thread: formats what is pending (at most max_per_source records per thread, so one
  // chatty thread cannot starve the others), then logs one warning per thread whose drop count
  // grew. Returns the number of records formatted.
  std::size_t drain(std::size_t max_per_source = 4096);

  // Records with an id the catalogue does not know (logged as errors with their raw numbers).
  [[nodiscard]] std::uint64_t unknown_events() const { return unknown_events_; }
  // Drops reported so far, over all sources.
  [[nodiscard]] std::uint64_t dropped_reported() const { return dropped_reported_; }

 private:
  struct Source {
    std::string name;
    EventLog* log = nullptr;
    std::uint64_t dropped_seen = 0;
  };
  const EventCatalog& catalog_;
  std::shared_ptr<spdlog::logger> logger_;
  std::vector<Source> sources_;
  std::int64_t wall_minus_monotonic_ns_ = 0;
  std::uint64_t unknown_events_ = 0;
  std::uint64_t dropped_reported_ = 0;
};

}  // namespace fbpf::core::rt
