#include "core/rt/trace_buffer.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>

namespace fbpf::core::rt {
namespace {

// Microseconds with three decimals: the trace-event format's unit, without losing nanoseconds.
std::string micros(std::int64_t t_ns) {
  const bool negative = t_ns < 0;
  const std::uint64_t magnitude =
      negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1 : static_cast<std::uint64_t>(t_ns);
  char text[32];
  std::snprintf(text, sizeof text, "%s%" PRIu64 ".%03" PRIu64, negative ? "-" : "",
                magnitude / 1000, magnitude % 1000);
  return text;
}

std::string json_string(const char* text) {
  std::string out = "\"";
  for (const char* c = text != nullptr ? text : "?"; *c != '\0'; ++c) {
    const auto byte = static_cast<unsigned char>(*c);
    if (*c == '"' || *c == '\\') {
      out += '\\';
      out += *c;
    } else if (byte < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", static_cast<unsigned>(byte));
      out += escaped;
    } else {
      out += *c;
    }
  }
  return out + "\"";
}

const char* phase(TraceKind kind) {
  switch (kind) {
    case TraceKind::kSlice:
      return "X";
    case TraceKind::kInstant:
      return "i";
    case TraceKind::kFlowBegin:
      return "s";
    case TraceKind::kFlowStep:
      return "t";
    case TraceKind::kFlowEnd:
      return "f";
  }
  return "i";
}

// Keeps the slices that nest: sorted by start, longer first at equal starts, a slice is kept
// when it lies inside the innermost kept slice still open (or outside all of them).
std::vector<TraceEvent> nested_slices(std::vector<TraceEvent> slices, std::uint64_t& dropped) {
  std::sort(slices.begin(), slices.end(), [](const TraceEvent& a, const TraceEvent& b) {
    if (a.t_ns != b.t_ns) {
      return a.t_ns < b.t_ns;
    }
    if (a.dur_ns != b.dur_ns) {
      return a.dur_ns > b.dur_ns;
    }
    return a.index < b.index;
  });
  std::vector<TraceEvent> kept;
  std::vector<std::int64_t> open_ends_ns;
  for (const TraceEvent& s : slices) {
    const std::int64_t end_ns = s.t_ns + std::max<std::int64_t>(s.dur_ns, 0);
    while (!open_ends_ns.empty() && open_ends_ns.back() <= s.t_ns) {
      open_ends_ns.pop_back();
    }
    if (!open_ends_ns.empty() && end_ns > open_ends_ns.back()) {
      ++dropped;
      continue;
    }
    open_ends_ns.push_back(end_ns);
    kept.push_back(s);
  }
  return kept;
}

struct Writer {
  std::ostream& out;
  bool first = true;

  void begin_event() {
    out << (first ? "\n" : ",\n");
    first = false;
  }
};

}  // namespace

TraceBuffer::TraceBuffer(std::size_t capacity)
    : capacity_(capacity < 1 ? 1 : capacity),
      slots_(std::make_unique<Seqlock<TraceEvent>[]>(capacity_)) {}

std::vector<TraceEvent> TraceBuffer::snapshot(std::uint64_t from_index) const {
  const std::uint64_t head = recorded();
  const std::uint64_t first = std::max(head > capacity_ ? head - capacity_ : 0, from_index);
  if (first >= head) {
    return {};
  }
  std::vector<TraceEvent> events;
  events.reserve(static_cast<std::size_t>(head - first));
  for (std::uint64_t i = first; i < head; ++i) {
    TraceEvent event;
    std::uint64_t sequence = 0;
    // A failed load or another index: the owner is overwriting this slot with a newer event,
    // so event i is gone.
    if (slots_[i % capacity_].try_load(event, sequence) && event.index == i) {
      events.push_back(event);
    }
  }
  return events;
}

TraceExportStats write_chrome_trace(std::ostream& out, std::span<const TraceTrack> tracks,
                                    const std::string& process_name, int pid) {
  TraceExportStats stats;
  Writer w{out};
  const std::string pid_text = std::to_string(pid);
  out << "{\"displayTimeUnit\":\"ns\",\"traceEvents\":[";
  w.begin_event();
  out << R"({"ph":"M","name":"process_name","pid":)" << pid_text << R"(,"tid":0,"args":{"name":)"
      << json_string(process_name.c_str()) << "}}";
  for (const TraceTrack& track : tracks) {
    const std::string where = "\"pid\":" + pid_text + ",\"tid\":" + std::to_string(track.tid);
    w.begin_event();
    out << R"({"ph":"M","name":"thread_name",)" << where << R"(,"args":{"name":)"
        << json_string(track.thread_name.c_str()) << "}}";
    if (track.buffer == nullptr && track.events == nullptr) {
      continue;
    }
    std::vector<TraceEvent> held;
    if (track.buffer != nullptr) {
      stats.overwritten += track.buffer->overwritten();
      held = track.buffer->snapshot();
    }
    const std::vector<TraceEvent>& events = track.buffer != nullptr ? held : *track.events;
    std::vector<TraceEvent> slices;
    std::vector<TraceEvent> others;
    for (const TraceEvent& e : events) {
      (e.kind == TraceKind::kSlice ? slices : others).push_back(e);
    }
    for (const TraceEvent& e : nested_slices(std::move(slices), stats.unnested_dropped)) {
      w.begin_event();
      out << R"({"ph":"X","cat":"fbpf","name":)" << json_string(e.name) << ',' << where
          << ",\"ts\":" << micros(e.t_ns) << ",\"dur\":" << micros(e.dur_ns)
          << ",\"args\":{\"arg\":" << e.arg << "}}";
      ++stats.events;
    }
    for (const TraceEvent& e : others) {
      w.begin_event();
      out << "{\"ph\":\"" << phase(e.kind) << "\",\"name\":" << json_string(e.name) << ',' << where
          << ",\"ts\":" << micros(e.t_ns);
      if (e.kind == TraceKind::kInstant) {
        out << R"(,"cat":"fbpf","s":"t","args":{"arg":)" << e.arg << '}';
      } else {
        // Flow events bind to the slice enclosing them on this thread.
        out << R"(,"cat":"flow","bp":"e","id":)" << e.id;
      }
      out << '}';
      ++stats.events;
    }
  }
  out << "\n]}\n";
  return stats;
}

}  // namespace fbpf::core::rt
