// fbpfd's radio traffic against the fake Crazyradio, for the rate test and bench_radio: a caller
// (the control thread's part) publishes the newest setpoint and the newest external pose every
// period, as fbpfd does with motion capture, while the RadioWorker's own thread drives the link.
// Every setpoint carries its sequence number in its thrust and every pose in its x, so the
// fake's stamped air log tells which packet went out when, and which never did.
// Thread context: the calling thread is the worker's single producer; call from one thread.
#pragma once

#include <cstdint>
#include <vector>

#include "drivers/radio/radio_worker.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"

namespace fbpf::tests {

struct TrafficOptions {
  int ticks = 100;                      // caller ticks; each publishes one setpoint (<= 65535)
  std::int64_t period_ns = 10'000'000;  // 100 Hz
  bool with_poses = true;               // and publishes one external pose per tick
  int drain_polls = 2000;               // 1 ms polls of the status after the last tick
};

struct TrafficResult {
  int setpoints_published = 0;
  int poses_published = 0;
  double duration_s = 0.0;  // first tick to last tick
  // The caller's cost per tick, nanoseconds: publish_setpoint() and publish_pose().
  std::vector<std::int64_t> publish_ns;
  std::vector<std::int64_t> pose_publish_ns;
  // From publish to the first bulk OUT that carried it, for every setpoint (pose) that went over
  // the air, nanoseconds.
  std::vector<std::int64_t> setpoint_out_ns;
  std::vector<std::int64_t> pose_out_ns;
  // Frames over the air during the run, by kind (resends included).
  std::uint64_t setpoint_frames = 0;
  std::uint64_t pose_frames = 0;
  std::uint64_t null_frames = 0;
  std::uint64_t other_frames = 0;
  // Sequence numbers in the order the vehicle accepted them (duplicates removed by safelink).
  std::vector<std::uint16_t> setpoints_accepted;
  std::vector<int> poses_accepted;
  // Link counters and ioctls the fake answered during the run only (differences).
  std::uint64_t acks = 0;
  std::uint64_t sent = 0;
  FakeIoctlCounts ioctls;
  bool drained = false;  // every published packet accounted for before the drain polls ran out
  drivers::radio::LinkStatus status;  // at the end
};

// Runs the traffic on a started worker whose link is the fake's; the worker keeps running.
[[nodiscard]] TrafficResult run_traffic(FakeCrazyradio& fake, drivers::radio::RadioWorker& worker,
                                        const TrafficOptions& options);

// The value below which a fraction q (0..1) of `values` lie (nearest rank); 0 when empty.
[[nodiscard]] std::int64_t percentile(std::vector<std::int64_t> values, double q);

}  // namespace fbpf::tests
