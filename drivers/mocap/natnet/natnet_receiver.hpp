// The mocap thread (docs/design.md §1): a NatNetClient's poll() loop on an RtThread with the
// priority and CPU of [daemon.mocap], falling back to SCHED_OTHER and saying so in its report.
// The client's events (malformed datagrams, model definitions...) cross to a normal thread
// through an SPSC ring, so the mocap thread never formats a log line; poses go to the
// latest-value cell the caller gives.
//
// Thread context: start() and stop() at start-up and shutdown on the owner's thread (they
// allocate, connect and join); pop_event() on one normal thread; stats() and the cell from any.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "core/common/expected.hpp"
#include "core/common/units.hpp"
#include "core/rt/counter.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"
#include "drivers/mocap/natnet/natnet_client.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace fbpf::drivers::mocap::natnet {

struct ReceiverOptions {
  platform::ThreadOptions thread{.name = "mocap"};
  // The longest poll() wait: how long stop() may take.
  std::int64_t wait_ns = 100 * core::kNsPerMs;
  std::size_t event_capacity = 64;  // events waiting for pop_event(); more are dropped, counted
};

class NatNetReceiver {
 public:
  // Connects (blocking, as NatNetClient::connect) and starts the mocap thread. `out` must
  // outlive the receiver.
  [[nodiscard]] static Expected<std::unique_ptr<NatNetReceiver>> start(
      const NatNetOptions& options, core::rt::LatestCell<MocapPose>& out,
      ReceiverOptions receiver = {});

  ~NatNetReceiver() = default;  // stops and joins (thread_ goes first), then disconnects
  NatNetReceiver(const NatNetReceiver&) = delete;
  NatNetReceiver& operator=(const NatNetReceiver&) = delete;

  // Stops and joins the mocap thread (also done by the destructor). After it, client() may be
  // read on the owner's thread (last_frame(), models()).
  void stop();

  // What the mocap thread obtained (SCHED_FIFO or why not, CPU).
  [[nodiscard]] const platform::ThreadReport& report() const { return thread_->report(); }
  // The client: session() and stats() from any thread; the rest once stopped.
  [[nodiscard]] const NatNetClient& client() const { return *client_; }
  // Normal thread: the next event the mocap thread reported.
  bool pop_event(NatNetEvent& out) noexcept { return events_.try_pop(out); }
  // Events lost because the ring was full.
  [[nodiscard]] std::uint64_t events_dropped() const noexcept { return events_dropped_.load(); }

 private:
  explicit NatNetReceiver(std::size_t event_capacity) : events_(event_capacity) {}
  static void push_event(void* self, const NatNetEvent& event);

  core::rt::SpscRing<NatNetEvent> events_;
  core::rt::Counter events_dropped_;
  std::unique_ptr<NatNetClient> client_;
  std::optional<platform::RtThread> thread_;  // last: destroyed (stopped) before the client
};

}  // namespace fbpf::drivers::mocap::natnet
