// The drain of the RT event logs (core/rt/event_log.hpp) into spdlog: the catalogue of events
// (id -> level, fmt format string, argument types) registered at start-up, and the drain that
// formats every thread's pending records on a normal thread (docs/design.md §1,
// docs/realtime.md §4).
//
// Thread context: EventCatalog and EventDrain setup at start-up (they allocate and may fail);
// EventDrain::drain() on one normal thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "core/common/expected.hpp"
#include "core/rt/event_log.hpp"

namespace fbpf::drivers::platform {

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
[[nodiscard]] std::string format_event(const EventCatalog::Entry& entry,
                                       const core::rt::EventRecord& record);

// Formats every thread's pending records into a spdlog logger. Each line carries the record's
// own time (CLOCK_MONOTONIC mapped to the wall clock once, at construction) and the thread name.
class EventDrain {
 public:
  EventDrain(const EventCatalog& catalog, std::shared_ptr<spdlog::logger> logger);

  // Start-up: registers a thread's log; `log` must outlive the drain.
  void add_source(std::string thread_name, core::rt::EventLog& log);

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
    core::rt::EventLog* log = nullptr;
    std::uint64_t dropped_seen = 0;
  };
  const EventCatalog& catalog_;
  std::shared_ptr<spdlog::logger> logger_;
  std::vector<Source> sources_;
  std::int64_t wall_minus_monotonic_ns_ = 0;
  std::uint64_t unknown_events_ = 0;
  std::uint64_t dropped_reported_ = 0;
};

}  // namespace fbpf::drivers::platform
