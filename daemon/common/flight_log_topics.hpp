// The flight log's topics (docs/flight-log.md §3): their names and JSON Schemas, shared by
// fbpfd's writer (daemon/fbpfd/flight_log.hpp) and the lockstep experiment's per-trial logs, so
// that both are read with the same tools.
// Thread context: reentrant (flight_topics() builds its table once, thread-safely).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "core/log/mcap_writer.hpp"

namespace fbpf::flightlog {

// "/latency" is reserved for the profiling mode's per-frame stages (issue 17, point 1).
enum FlightTopic : std::size_t {
  kConfig,
  kControl,
  kSetpoint,
  kPose,
  kVision,
  kEvent,
  kCommand,
  kLink,
  kFlight,
  kTopicCount
};

struct FlightTopicSpec {
  const char* topic;
  nlohmann::json schema;  // a JSON Schema (draft 2020-12), "title" fbpf.NAME
};

[[nodiscard]] const std::array<FlightTopicSpec, kTopicCount>& flight_topics();

// Adds a Schema (jsonschema) and a Channel (json) for every topic; the channel ids by topic.
[[nodiscard]] std::array<std::uint16_t, kTopicCount> add_flight_channels(core::log::McapWriter& w);

}  // namespace fbpf::flightlog
