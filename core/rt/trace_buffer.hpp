// TraceBuffer: a per-thread, preallocated flight recorder of trace events (complete slices,
// instants, and flows that follow one frame across threads), exported as Chrome trace-event JSON
// that Perfetto's UI and chrome://tracing open (docs/realtime.md §7).
//
// Recording: the owner thread writes fixed-size events into a ring that keeps the newest
// `capacity` events, overwriting the oldest (counted). Each slot is a Seqlock, so another thread
// may take a snapshot at any time, while the owner keeps recording, and gets only whole events;
// an event overwritten during the snapshot is left out. Names are `const char*` with static
// storage (string literals): recording copies the pointer, never the text.
//
// Export (write_chrome_trace): one track per thread (its tid and thread_name), slices as "X"
// events with µs timestamps, flows as "s"/"t"/"f" events bound to the enclosing slice ("bp":"e").
// Slices on one track must nest; recording them with TraceScope (drivers/platform/trace_scope.hpp)
// guarantees that, and the exporter drops (and counts) any slice that would overlap its parent
// partially, so what it writes nests. A flow event should be recorded inside a slice of its thread,
// which Perfetto draws it from.
//
// Thread context: record calls (slice, instant, flow_*) and TraceScope on the owner thread only;
// no allocation, lock, exception or formatting there (a few relaxed stores per event).
// snapshot(), counters, set_enabled() from any thread; the constructor and export allocate.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "core/rt/seqlock.hpp"

namespace fbpf::core::rt {

enum class TraceKind : std::uint8_t { kSlice, kInstant, kFlowBegin, kFlowStep, kFlowEnd };

struct TraceEvent {
  const char* name = nullptr;  // static storage
  std::int64_t t_ns = 0;       // start (slices) or time (instants, flows), CLOCK_MONOTONIC
  std::int64_t dur_ns = 0;     // slices only
  std::uint64_t id = 0;        // flows: the flow's id (e.g. the frame sequence number)
  std::int64_t arg = 0;        // one number shown in the event's args ("arg")
  std::uint64_t index = 0;     // position in the thread's record order, from 0
  TraceKind kind = TraceKind::kSlice;
};

class TraceBuffer {
 public:
  // Room for the newest `capacity` (>= 1) events. Allocates.
  explicit TraceBuffer(std::size_t capacity);

  // Owner thread. A slice from start_ns to end_ns.
  void slice(const char* name, std::int64_t start_ns, std::int64_t end_ns,
             std::int64_t arg = 0) noexcept {
    record({name, start_ns, end_ns - start_ns, 0, arg, 0, TraceKind::kSlice});
  }
  void instant(const char* name, std::int64_t t_ns, std::int64_t arg = 0) noexcept {
    record({name, t_ns, 0, 0, arg, 0, TraceKind::kInstant});
  }
  // A flow: begin on the thread where the item appears, step on each thread it passes, end on the
  // last one. All three share `flow_id`; record each inside a slice of that thread.
  void flow_begin(const char* name, std::uint64_t flow_id, std::int64_t t_ns) noexcept {
    record({name, t_ns, 0, flow_id, 0, 0, TraceKind::kFlowBegin});
  }
  void flow_step(const char* name, std::uint64_t flow_id, std::int64_t t_ns) noexcept {
    record({name, t_ns, 0, flow_id, 0, 0, TraceKind::kFlowStep});
  }
  void flow_end(const char* name, std::uint64_t flow_id, std::int64_t t_ns) noexcept {
    record({name, t_ns, 0, flow_id, 0, 0, TraceKind::kFlowEnd});
  }

  // Any thread: recording on or off (on by default); off makes the record calls return at once.
  void set_enabled(bool enabled) noexcept { enabled_.store(enabled, std::memory_order_relaxed); }
  [[nodiscard]] bool enabled() const noexcept { return enabled_.load(std::memory_order_relaxed); }

  // Any thread: the events held now, oldest first. Allocates.
  [[nodiscard]] std::vector<TraceEvent> snapshot() const { return snapshot(0); }
  // Any thread: the events held now whose index is >= from_index (a drain that already took the
  // ones before), oldest first. Allocates.
  [[nodiscard]] std::vector<TraceEvent> snapshot(std::uint64_t from_index) const;
  // Any thread: events recorded so far, and how many of them were overwritten.
  [[nodiscard]] std::uint64_t recorded() const noexcept {
    return head_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::uint64_t overwritten() const noexcept {
    const std::uint64_t head = recorded();
    return head > capacity_ ? head - capacity_ : 0;
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }

 private:
  void record(TraceEvent event) noexcept {
    if (!enabled_.load(std::memory_order_relaxed)) {
      return;
    }
    // Only the owner writes head_.
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    event.index = head;
    slots_[head % capacity_].store(event);
    // Release: a snapshot that sees head + 1 finds this event's slot stored (or newer).
    head_.store(head + 1, std::memory_order_release);
  }

  std::size_t capacity_;
  std::unique_ptr<Seqlock<TraceEvent>[]> slots_;
  std::atomic<std::uint64_t> head_{0};
  std::atomic<bool> enabled_{true};
};

// One thread's track in an export.
struct TraceTrack {
  std::string thread_name;
  int tid = 0;
  const TraceBuffer* buffer = nullptr;
  // Instead of `buffer`'s snapshot (when buffer is null): events drained from a buffer earlier
  // (a long session that outlives the ring), oldest first.
  const std::vector<TraceEvent>* events = nullptr;
};

struct TraceExportStats {
  std::uint64_t events = 0;            // trace events written (metadata not counted)
  std::uint64_t unnested_dropped = 0;  // slices left out because they overlapped partially
  std::uint64_t overwritten = 0;       // events the rings lost before the export
};

// Writes {"traceEvents":[...]} for the tracks' current snapshots. Off the RT path: allocates.
TraceExportStats write_chrome_trace(std::ostream& out, std::span<const TraceTrack> tracks,
                                    const std::string& process_name = "fbpfd", int pid = 1);

}  // namespace fbpf::core::rt
