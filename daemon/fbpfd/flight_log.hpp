// The flight log (docs/flight-log.md): one MCAP file a flight (take-off accepted → motors off or
// idle), JSON messages with a JSON Schema a channel, so Foxglove opens it as it is and `fbpf log`
// reads it. The control thread hands one FlightSample a step, and the command thread one
// OperatorCommand a flight command or setting, through SPSC rings (newest dropped and counted
// when full: neither RT producer blocks or allocates); the log thread encodes and writes.
//
// Chunks are closed at least every kChunkPeriodNs of the log thread's clock and written at once,
// so a SIGKILL loses at most that much and the file still reads (core/log/mcap_reader.hpp).
//
// Thread context: FlightLog is thread-bound (the log thread); the samples and commands are plain
// data filled by their producers.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "core/common/expected.hpp"
#include "core/common/mocap_pose.hpp"
#include "core/control/flight_state.hpp"
#include "core/control/setpoint.hpp"
#include "core/proto/command/command.hpp"
#include "daemon/fbpfd/control_snapshot.hpp"

namespace fbpf::daemon {

struct DaemonCore;

// A chunk open this long (log thread's clock) is closed and written.
inline constexpr std::int64_t kChunkPeriodNs = 500'000'000;
inline constexpr std::size_t kSampleEvents = 8;

// One control step, as the control thread saw it (plain data: the ring copies it).
struct FlightSample {
  ControlSnapshot snapshot;               // the step's, as published (t_ns: its wake-up time)
  double feature_action[2] = {0.0, 0.0};  // v̄_f (world, unit or zero)
  bool feature_present = false;
  // A mocap pose new this step.
  bool new_pose = false;
  core::MocapPose pose;
  // A vision result new this step.
  bool new_vision = false;
  std::int64_t vision_stamp_ns = 0, vision_published_ns = 0, vision_process_ns = 0;
  std::uint64_t vision_frame_index = 0, vision_sequence = 0;
  std::int32_t inliers = 0, tracked = 0, detected = 0;
  bool vision_lost = false;
  // The step's events (more than kSampleEvents: counted in events_dropped).
  std::uint8_t event_count = 0;
  std::uint8_t events_dropped = 0;
  std::array<core::control::Event, kSampleEvents> events{};
};

// A flight command or `set` the command thread forwarded to the control thread, with its peer.
struct OperatorCommand {
  std::int64_t t_ns = 0;
  std::uint32_t uid = 0;
  std::int32_t pid = 0;
  core::proto::command::CommandKind kind = core::proto::command::CommandKind::kStatus;
  std::uint32_t command_id = 0;  // the control command's id (its accept/reject event names it)
  double x_m = 0.0, y_m = 0.0;   // goto
  double z_m = 0.0, height_m = 0.0;
  bool has_z = false, has_height = false;
  std::array<char, 64> key{};  // set: the key, NUL-terminated
  double value = 0.0;          // set: the value in force
};

// What `fbpfctl status` shows of the log (under DaemonCore::devices_mutex).
struct FlightLogStatus {
  std::string dir;   // empty: off
  std::string file;  // the file being written, or the last one
  bool recording = false;
  std::uint64_t flights = 0;
  std::uint64_t messages = 0;  // of the current (or last) file
  std::uint64_t bytes = 0;
  std::uint64_t samples_dropped = 0;   // control → log ring full (whole run)
  std::uint64_t commands_dropped = 0;  // command → log ring full (whole run)
  std::string error;                   // the last write error, naming the file
};

// The log directory `log_dir` resolves to ("auto": $LOGS_DIRECTORY or none; "off": none),
// created when missing; an error names the key and the path. Empty: no flight log.
[[nodiscard]] Expected<std::filesystem::path> resolve_log_dir(const std::string& log_dir);

class FlightLog;
// The log thread's part, once a turn (devices.cpp): drain the rings, open, write and close
// files. flight_log_stop at the end of the thread closes a flight still open.
void flight_log_turn(DaemonCore& d, std::int64_t now_ns);
void flight_log_stop(DaemonCore& d);

// The FlightLog's owner: a deleter that sees the complete type.
struct FlightLogDeleter {
  void operator()(FlightLog* log) const;
};
using FlightLogPtr = std::unique_ptr<FlightLog, FlightLogDeleter>;
[[nodiscard]] FlightLogPtr make_flight_log(const DaemonCore& d, std::filesystem::path dir);

}  // namespace fbpf::daemon
