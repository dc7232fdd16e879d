#include "drivers/platform/event_drain.hpp"

#include <algorithm>
#include <chrono>
#include <utility>

#include <fmt/args.h>
#include <fmt/format.h>

#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::platform {

using core::rt::EventLog;
using core::rt::EventRecord;
using core::rt::kEventArgs;
namespace {

fmt::dynamic_format_arg_store<fmt::format_context> arguments(const std::vector<ArgKind>& kinds,
                                                             const EventRecord& record) {
  fmt::dynamic_format_arg_store<fmt::format_context> store;
  const std::size_t n = std::min<std::size_t>(record.arg_count, kEventArgs);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t bits = record.args[i];
    switch (i < kinds.size() ? kinds[i] : ArgKind::kUint) {
      case ArgKind::kInt:
        store.push_back(static_cast<std::int64_t>(bits));
        break;
      case ArgKind::kUint:
        store.push_back(bits);
        break;
      case ArgKind::kDouble:
        store.push_back(std::bit_cast<double>(bits));
        break;
    }
  }
  return store;
}

}  // namespace

Expected<void> EventCatalog::add(std::uint32_t id, spdlog::level::level_enum level,
                                 std::string format, const std::string& arg_kinds) {
  if (find(id) != nullptr) {
    return make_error("RT event id " + std::to_string(id) + " registered twice", "id");
  }
  if (arg_kinds.size() > kEventArgs) {
    return make_error("RT event " + std::to_string(id) + " has " +
                          std::to_string(arg_kinds.size()) + " arguments; at most 4",
                      "arg_kinds");
  }
  Entry entry{id, level, std::move(format), {}};
  for (char kind : arg_kinds) {
    switch (kind) {
      case 'i':
        entry.kinds.push_back(ArgKind::kInt);
        break;
      case 'u':
        entry.kinds.push_back(ArgKind::kUint);
        break;
      case 'f':
        entry.kinds.push_back(ArgKind::kDouble);
        break;
      default:
        return make_error("RT event " + std::to_string(id) + ": argument kind '" +
                              std::string(1, kind) + "' is not one of i, u, f",
                          "arg_kinds");
    }
  }
  EventRecord probe;
  probe.arg_count = static_cast<std::uint32_t>(entry.kinds.size());
  try {
    static_cast<void>(fmt::vformat(entry.format, arguments(entry.kinds, probe)));
  } catch (const fmt::format_error& e) {
    return make_error(
        "RT event " + std::to_string(id) + ": bad format \"" + entry.format + "\": " + e.what(),
        "format");
  }
  const auto at = std::lower_bound(entries_.begin(), entries_.end(), id,
                                   [](const Entry& e, std::uint32_t key) { return e.id < key; });
  entries_.insert(at, std::move(entry));
  return {};
}

const EventCatalog::Entry* EventCatalog::find(std::uint32_t id) const {
  const auto at = std::lower_bound(entries_.begin(), entries_.end(), id,
                                   [](const Entry& e, std::uint32_t key) { return e.id < key; });
  return at != entries_.end() && at->id == id ? &*at : nullptr;
}

std::string format_event(const EventCatalog::Entry& entry, const EventRecord& record) {
  try {
    return fmt::vformat(entry.format, arguments(entry.kinds, record));
  } catch (const fmt::format_error& e) {
    // Fewer arguments than the format wants (a record logged with the wrong count).
    return fmt::format("event {}: cannot format \"{}\" with {} argument(s): {}", entry.id,
                       entry.format, record.arg_count, e.what());
  }
}

EventDrain::EventDrain(const EventCatalog& catalog, std::shared_ptr<spdlog::logger> logger)
    : catalog_(catalog), logger_(std::move(logger)) {
  const auto wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
  wall_minus_monotonic_ns_ = static_cast<std::int64_t>(wall_ns) - now_ns();
}

void EventDrain::add_source(std::string thread_name, EventLog& log) {
  sources_.push_back({std::move(thread_name), &log, log.dropped()});
}

std::size_t EventDrain::drain(std::size_t max_per_source) {
  std::size_t formatted = 0;
  for (Source& source : sources_) {
    EventRecord record;
    for (std::size_t n = 0; n < max_per_source && source.log->try_pop(record); ++n) {
      const auto when =
          spdlog::log_clock::time_point(std::chrono::duration_cast<spdlog::log_clock::duration>(
              std::chrono::nanoseconds(record.t_ns + wall_minus_monotonic_ns_)));
      const EventCatalog::Entry* entry = catalog_.find(record.event_id);
      if (entry == nullptr) {
        ++unknown_events_;
        logger_->log(when, spdlog::source_loc{}, spdlog::level::err,
                     fmt::format("[{}] unknown RT event id {} (args {:#x} {:#x} {:#x} {:#x})",
                                 source.name, record.event_id, record.args[0], record.args[1],
                                 record.args[2], record.args[3]));
      } else if (logger_->should_log(entry->level)) {
        logger_->log(when, spdlog::source_loc{}, entry->level,
                     fmt::format("[{}] {}", source.name, format_event(*entry, record)));
      }
      ++formatted;
    }
    const std::uint64_t dropped = source.log->dropped();
    if (dropped > source.dropped_seen) {
      logger_->warn("[{}] {} RT log records dropped (ring full), {} in total", source.name,
                    dropped - source.dropped_seen, dropped);
      dropped_reported_ += dropped - source.dropped_seen;
      source.dropped_seen = dropped;
    }
  }
  return formatted;
}

}  // namespace fbpf::drivers::platform
