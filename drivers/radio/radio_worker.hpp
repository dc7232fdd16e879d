// The radio thread (docs/design.md §1): owns a Link (and with it libusb) on its own thread. Callers
// never touch the link: the control thread hands over the newest setpoint and the newest
// external pose (the mocap pose for the Crazyflie's estimator) through two latest-value cells,
// so neither can go stale behind a queue on a poor link, and other packets (commands, queries)
// through an SPSC ring; anyone reads the link status from another latest-value cell. Downlink
// packets come out of a second SPSC ring. No call on the caller side blocks, locks or allocates.
//
// The loop, each turn: a packet that failed is resent unchanged first (a setpoint or a pose only
// until a newer one of its kind arrives, a setpoint only while younger than
// max_setpoint_age_ns); then a new setpoint; then a new pose; then queued packets; when idle on
// a radio link a null packet every poll_period_ns pulls the downlink; otherwise it waits, up to
// idle_wait_ns (and on a radio link no later than the next null packet), for the publisher's
// wake-up or a downlink datagram. publish_setpoint(), publish_pose() and enqueue() wake it with
// one write to an eventfd (no lock, no allocation), so a packet goes out as soon as it is
// published instead of after the rest of an idle sleep; the write happens only when the thread
// waits (one atomic exchange tells), so a publish while it is busy sending costs no system call.
//
// The thread is an RtThread (drivers/platform/rt_thread.hpp) with WorkerOptions::thread's
// priority and CPU; without the privileges it runs SCHED_OTHER and start()'s report says why.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <stop_token>

#include "core/proto/crtp/packet.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/session_histogram.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/rt/trace_buffer.hpp"
#include "drivers/platform/device_status.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "drivers/radio/link.hpp"

namespace fbpf::drivers::radio {

// What a setpoint was computed from, for the end-to-end latencies of a profile
// (docs/profiling.md); zeros when unknown or not the first setpoint from that input.
struct SetpointOrigin {
  std::int64_t frame_ns = 0;     // the camera frame's capture stamp (CLOCK_MONOTONIC)
  std::uint64_t frame_flow = 0;  // the frame's trace flow id (0: none)
  std::int64_t mocap_ns = 0;     // the mocap frame's mid-exposure (CLOCK_MONOTONIC)
};

// The radio thread's latency stages for a profile (docs/profiling.md). Owned by the caller, who
// binds the histograms to its session counter before start() and keeps it alive as long as the
// worker; written by the radio thread only (cheap: a few histogram records per setpoint sent).
struct RadioProfile {
  core::rt::SessionHistogram publish_to_sent;  // a setpoint's publish → its exchange done
  core::rt::SessionHistogram exchange;         // one setpoint exchange: bulk OUT and ack, or send
  core::rt::SessionHistogram frame_to_sent;    // SetpointOrigin::frame_ns → that setpoint sent
  core::rt::SessionHistogram mocap_to_sent;    // SetpointOrigin::mocap_ns → that setpoint sent
  core::rt::TraceBuffer* trace = nullptr;      // the radio thread's track, or none
};

struct WorkerOptions {
  std::int64_t poll_period_ns = 10'000'000;  // null packets when idle (radio only)
  std::int64_t idle_wait_ns = 1'000'000;     // longest wait when there is nothing to send
  std::uint32_t max_resends = 100;           // then the packet is dropped and counted
  // A setpoint older than this (from its publish t_ns) is dropped, counted, instead of being sent
  // or resent, so a stale command never reaches the vehicle late. Well under the firmware's
  // 500 ms level-out (docs/crtp.md §3.6).
  std::int64_t max_setpoint_age_ns = 100'000'000;
  std::size_t uplink_capacity = 64;
  std::size_t downlink_capacity = 256;
  platform::ThreadOptions thread{.name = "radio"};  // priority and CPU: [daemon.radio]
  RadioProfile* profile = nullptr;                  // stamps for a latency profile, or none
};

// A setpoint or an external pose with the time it was produced.
struct TimedPacket {
  crtp::Packet packet;
  std::int64_t t_ns = 0;
  SetpointOrigin origin;  // setpoints only
};

// Every setpoint published ends in exactly one of: sent, overwritten, superseded, dropped (or is
// still the newest, not yet sent); so does every pose published. Every packet enqueue() took
// ends sent or dropped; those it refused are counted in enqueue_rejected.
struct LinkStatus {
  LinkCounters counters;
  LinkError last_error = LinkError::kNone;
  std::int64_t t_ns = 0;                    // when this status was published
  std::uint64_t setpoints_sent = 0;         // acked (radio) or sent (UDP)
  std::uint64_t setpoints_overwritten = 0;  // replaced in the cell before the radio thread read
                                            // them: never sent (latest-value semantics)
  std::uint64_t setpoints_superseded = 0;   // a failed setpoint replaced by a newer one
  std::uint64_t setpoints_dropped = 0;      // given up after max_resends or max_setpoint_age_ns
  std::uint64_t poses_sent = 0;             // the same four for external poses
  std::uint64_t poses_overwritten = 0;
  std::uint64_t poses_superseded = 0;
  std::uint64_t poses_dropped = 0;      // given up after max_resends
  std::uint64_t packets_sent = 0;       // queued packets acked (radio) or sent (UDP)
  std::uint64_t packets_dropped = 0;    // queued packets given up after max_resends
  std::uint64_t enqueue_rejected = 0;   // enqueue() calls that found the ring full
  std::uint64_t downlink_overflow = 0;  // downlink packets lost to a full ring
  // The last setpoint's age when it was handed to the link (publish t_ns to the send).
  std::int64_t setpoint_age_ns = 0;
  std::int64_t pose_age_ns = 0;  // the same for the last pose
  // The last time the link delivered (CLOCK_MONOTONIC): an exchange without error (acked on a
  // radio link; over UDP, taken by the socket: a weak proof, a peer gone shows only as socket
  // errors) or a downlink packet. 0 until then. The lost-link failsafe (core/control
  // FailsafeParams::link_lost_ns) counts from it.
  std::int64_t alive_ns = 0;
  bool running = false;
};

// The common device view (drivers/platform/device_status.hpp) of a link status: waiting until the
// link first connects, open until a packet is delivered, streaming while connected, lost when
// the dongle went away (reopening). Items are delivered packets; errors no-acks, I/O errors and
// bad responses; drops packets, setpoints and poses given up and downlink overflow; the error is
// the last exchange's LinkError when it failed. Any thread.
[[nodiscard]] platform::DeviceStatus device_status(const LinkStatus& status,
                                                   std::string_view uri) noexcept;

class RadioWorker {
 public:
  // Allocates the rings and the wake-up eventfd (should the process have no descriptor left,
  // the idle wait falls back to a plain sleep of idle_wait_ns).
  RadioWorker(std::unique_ptr<Link> link, WorkerOptions options = {});
  ~RadioWorker();  // stops and joins
  RadioWorker(const RadioWorker&) = delete;
  RadioWorker& operator=(const RadioWorker&) = delete;

  // Starts the radio thread (once; later calls return the first report). The report says what
  // the thread obtained, with the reason when SCHED_FIFO or the CPU was refused; the error says
  // why the thread could not be created.
  Expected<platform::ThreadReport> start();
  void stop();

  // Control thread (the single producer): the newest setpoint; replaces any not yet sent, and
  // wakes the radio thread.
  // `origin` says what it was computed from (for WorkerOptions::profile).
  void publish_setpoint(const crtp::Packet& packet, std::int64_t t_ns,
                        const SetpointOrigin& origin = {});
  // The single producer of poses (the control thread; it may be another thread than the
  // setpoints' producer, each cell has one writer): the newest external pose (core/adapters'
  // external_pose, encoded), stamped t_ns (LinkStatus::pose_age_ns counts from it); replaces any
  // not yet sent, and wakes the radio thread.
  void publish_pose(const crtp::Packet& packet, std::int64_t t_ns);
  // Control thread (the single producer): a packet to send once, in order, waking the radio
  // thread. False (and counted in LinkStatus::enqueue_rejected) when full.
  bool enqueue(const crtp::Packet& packet);
  // One consumer thread: the next downlink packet (console, replies, echoes).
  bool pop_downlink(crtp::Packet& out);
  // Any thread: the newest link status.
  [[nodiscard]] LinkStatus status() const;
  // Any thread (a snapshot, see LatencyHistogram): each setpoint's age from its publish t_ns to
  // its first hand-over to the link, one record per setpoint read from the cell.
  [[nodiscard]] const core::rt::LatencyHistogram& setpoint_age() const { return setpoint_age_; }

 private:
  // What a packet handed to the link is, for the resend rule and the counters.
  enum class Kind : std::uint8_t { kSetpoint, kPose, kQueued };

  void run(const std::stop_token& stop);
  // Radio thread: gives up a failed packet that a newer one of its kind replaces (superseded)
  // or, for a setpoint, that grew older than max_setpoint_age_ns (dropped).
  void expire_retry(bool newer_setpoint, bool newer_pose, std::int64_t now_ns);
  // Radio thread: sends a setpoint or pose read from its cell unless it is already too old.
  void send_latest(const TimedPacket& latest, Kind kind);
  void send(const TimedPacket& packet, Kind kind, std::int64_t now_ns);
  // Radio thread: a setpoint's exchange into options_.profile (start_ns: its exchange began).
  void note_setpoint(const TimedPacket& packet, std::int64_t start_ns, bool sent);
  // Producer side: one write to the eventfd.
  void wake() noexcept;
  // Radio thread: waits up to timeout_ns for wake() or a readable link, unless a publish came
  // since its last look; consumes the wake-ups.
  void wait_for_work(std::int64_t timeout_ns) noexcept;

  std::unique_ptr<Link> link_;
  WorkerOptions options_;
  core::rt::LatestCell<TimedPacket> setpoint_;
  core::rt::LatestCell<TimedPacket> pose_;
  core::rt::SpscRing<crtp::Packet> uplink_;
  core::rt::SpscRing<crtp::Packet> downlink_;
  core::rt::LatestCell<LinkStatus> status_;
  core::rt::Counter enqueue_rejected_;       // written by the producer, read by the radio thread
  core::rt::LatencyHistogram setpoint_age_;  // written by the radio thread
  int wake_fd_ = -1;                         // eventfd, or -1 (then the idle wait is a plain sleep)
  // kBusy, kWaiting (the radio thread is in, or about to enter, its wait) or kNotified (a publish
  // came). Exchanged by both sides: whichever exchanges second sees the other's state, so a
  // publish is never left waiting for the idle wait to run out.
  enum WakeState : int { kBusy, kWaiting, kNotified };
  std::atomic<int> wake_state_{kBusy};
  std::optional<platform::RtThread> thread_;

  // Radio thread only.
  LinkStatus local_;
  TimedPacket retry_;
  bool retry_pending_ = false;
  Kind retry_kind_ = Kind::kQueued;
  std::uint32_t resends_ = 0;
  std::int64_t last_send_ns_ = 0;
};

}  // namespace fbpf::drivers::radio
