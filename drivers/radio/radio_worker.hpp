// The radio thread (docs/design.md §1): owns a Link (and with it libusb) on its own thread. Callers
// never touch the link: the control thread hands over the newest setpoint through a
// latest-value cell and other packets (external poses, commands) through an SPSC ring, and
// anyone reads the link status from another latest-value cell. Downlink packets come out of a
// second SPSC ring. No call on the caller side blocks, locks or allocates.
//
// The loop, each turn: a packet that failed is resent unchanged first (a setpoint only until a
// newer one arrives); then a new setpoint; then queued packets; when idle on a radio link a null
// packet every poll_period_ns pulls the downlink; otherwise it sleeps idle_wait_ns.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>

#include "core/proto/crtp/packet.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/latency_histogram.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"
#include "drivers/radio/link.hpp"

namespace fbpf::drivers::radio {

struct WorkerOptions {
  std::int64_t poll_period_ns = 10'000'000;  // null packets when idle (radio only)
  std::int64_t idle_wait_ns = 1'000'000;     // sleep when there is nothing to send
  std::uint32_t max_resends = 100;           // then the packet is dropped and counted
  std::size_t uplink_capacity = 64;
  std::size_t downlink_capacity = 256;
};

// A setpoint with the time it was produced.
struct TimedPacket {
  crtp::Packet packet;
  std::int64_t t_ns = 0;
};

// Every setpoint published ends in exactly one of: sent, overwritten, superseded, dropped (or is
// still the newest, not yet sent). Every packet enqueue() took ends sent or dropped; those it
// refused are counted in enqueue_rejected.
struct LinkStatus {
  LinkCounters counters;
  LinkError last_error = LinkError::kNone;
  std::int64_t t_ns = 0;                    // when this status was published
  std::uint64_t setpoints_sent = 0;         // acked (radio) or sent (UDP)
  std::uint64_t setpoints_overwritten = 0;  // replaced in the cell before the radio thread read
                                            // them: never sent (latest-value semantics)
  std::uint64_t setpoints_superseded = 0;   // a failed setpoint replaced by a newer one
  std::uint64_t setpoints_dropped = 0;      // a setpoint given up after max_resends
  std::uint64_t packets_sent = 0;           // queued packets acked (radio) or sent (UDP)
  std::uint64_t packets_dropped = 0;        // queued packets given up after max_resends
  std::uint64_t enqueue_rejected = 0;       // enqueue() calls that found the ring full
  std::uint64_t downlink_overflow = 0;      // downlink packets lost to a full ring
  // The last setpoint's age when it was handed to the link (publish t_ns to the send).
  std::int64_t setpoint_age_ns = 0;
  bool running = false;
};

// CLOCK_MONOTONIC in nanoseconds.
[[nodiscard]] std::int64_t monotonic_ns();

class RadioWorker {
 public:
  RadioWorker(std::unique_ptr<Link> link, WorkerOptions options = {});
  ~RadioWorker();  // stops and joins
  RadioWorker(const RadioWorker&) = delete;
  RadioWorker& operator=(const RadioWorker&) = delete;

  void start();
  void stop();

  // Control thread (the single producer): the newest setpoint; replaces any not yet sent.
  void publish_setpoint(const crtp::Packet& packet, std::int64_t t_ns);
  // Control thread (the single producer): a packet to send once, in order. False (and counted in
  // LinkStatus::enqueue_rejected) when full.
  bool enqueue(const crtp::Packet& packet);
  // One consumer thread: the next downlink packet (console, replies, echoes).
  bool pop_downlink(crtp::Packet& out);
  // Any thread: the newest link status.
  [[nodiscard]] LinkStatus status() const;
  // Any thread (a snapshot, see LatencyHistogram): each setpoint's age from its publish t_ns to
  // its first hand-over to the link, one record per setpoint read from the cell.
  [[nodiscard]] const core::rt::LatencyHistogram& setpoint_age() const { return setpoint_age_; }

 private:
  void run();
  void send(const crtp::Packet& packet, bool is_setpoint, std::int64_t now_ns);

  std::unique_ptr<Link> link_;
  WorkerOptions options_;
  core::rt::LatestCell<TimedPacket> setpoint_;
  core::rt::SpscRing<crtp::Packet> uplink_;
  core::rt::SpscRing<crtp::Packet> downlink_;
  core::rt::LatestCell<LinkStatus> status_;
  core::rt::Counter enqueue_rejected_;       // written by the producer, read by the radio thread
  core::rt::LatencyHistogram setpoint_age_;  // written by the radio thread
  std::atomic<bool> running_{false};
  std::thread thread_;

  // Radio thread only.
  LinkStatus local_;
  crtp::Packet retry_;
  bool retry_pending_ = false;
  bool retry_is_setpoint_ = false;
  std::uint32_t resends_ = 0;
  std::int64_t last_send_ns_ = 0;
};

}  // namespace fbpf::drivers::radio
