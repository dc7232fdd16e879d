// One status-and-error shape for every device kind (camera, radio link, motion capture): its
// state, its URI, the last error (the driver's own code and text) and its counters. Each driver
// keeps its detailed counters (camera::Stats, radio::LinkStatus, natnet::NatNetStats) and gives
// this common view of them, for the log, the status command and the daemon's failsafes.
//
// Plain data, trivially copyable (fixed-size text, cut to fit): an RT thread may fill one and
// publish it through a LatestCell. Thread context: any; set_*() never allocate; describe()
// allocates (not for RT threads).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace fbpf::drivers::platform {

enum class DeviceKind : std::uint8_t { kCamera, kRadio, kMocap };

enum class DeviceState : std::uint8_t {
  kWaiting,    // not open yet: opening, or waiting for the device or server to appear
  kOpen,       // open, nothing has arrived yet
  kStreaming,  // frames, acks or poses arriving
  kLost,       // was open, now gone or silent; the driver keeps trying to get it back
  kFailed,     // stopped: an error retrying does not fix, or the end of a recorded stream
};

[[nodiscard]] const char* to_string(DeviceKind kind) noexcept;
[[nodiscard]] const char* to_string(DeviceState state) noexcept;

struct DeviceCounters {
  std::uint64_t items = 0;     // frames (camera), acked packets (radio), frames decoded (mocap)
  std::uint64_t errors = 0;    // corrupt or malformed input, failed transfers
  std::uint64_t drops = 0;     // items lost: sequence gaps, packets given up, full queues
  std::uint64_t timeouts = 0;  // waits that ended with nothing
  std::uint64_t reopens = 0;   // times the device came back after it was lost
};

struct DeviceStatus {
  static constexpr std::size_t kTextBytes = 120;

  DeviceKind kind = DeviceKind::kCamera;
  DeviceState state = DeviceState::kWaiting;
  std::array<char, kTextBytes> uri{};    // NUL-terminated
  bool has_error = false;                // an error was seen (the last one below)
  int error_code = 0;                    // the driver's own code: errno, LinkError, ...
  std::array<char, kTextBytes> error{};  // its text, NUL-terminated
  DeviceCounters counters;
  std::int64_t t_ns = 0;  // CLOCK_MONOTONIC when the status was taken

  void set_uri(std::string_view text) noexcept;
  void set_error(int code, std::string_view text) noexcept;
  [[nodiscard]] std::string_view uri_text() const noexcept { return uri.data(); }
  [[nodiscard]] std::string_view error_text() const noexcept { return error.data(); }
  // "radio radio://0/80/2M/E7E7E7E7E7: streaming; 1200 items, 3 errors, 0 drops, 0 timeouts,
  // 0 reopens; last error 1: no ack" (the driver's code and text).
  [[nodiscard]] std::string describe() const;
};

}  // namespace fbpf::drivers::platform
