// The UDP link (CRTP over UDP as CrazySim and cflib speak it) against a peer on loopback, and
// the radio thread driving it. Waits are bounded by counts, never asserted in time.
#include "drivers/radio/udp_link.hpp"

#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/service.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/open_link.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "tests/support/loopback_udp.hpp"
#include "tests/unit/rt/unprivileged.hpp"

using namespace fbpf::drivers::radio;
namespace crtp = fbpf::core::proto::crtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

// A UDP peer on 127.0.0.1 (the simulator's side).
class Peer {
 public:
  Peer() { EXPECT_TRUE(socket_.bound()); }
  [[nodiscard]] std::uint16_t port() const { return socket_.port(); }

  // The next datagram within 5 s (empty on timeout: the test then fails on content).
  Bytes receive() {
    Bytes buffer(64);
    buffer.resize(socket_.receive(buffer, 5000, from_));
    return buffer;
  }
  void reply(const Bytes& bytes) { socket_.send_to(bytes, from_); }

 private:
  fbpf::test::LoopbackUdpSocket socket_;
  sockaddr_in from_{};
};

Bytes frame(const crtp::Packet& p) {
  Bytes out(p.frame_size());
  p.write_frame(out);
  return out;
}

std::string uri_of(const Peer& peer) {
  return "udp://127.0.0.1:" + std::to_string(peer.port());
}

}  // namespace

TEST(UdpLink, OnePacketPerDatagramBothWays) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link) << link.error().message;
  EXPECT_FALSE((*link)->needs_polling());
  const auto setpoint = crtp::encode_legacy_setpoint({.thrust = 0});
  const Exchange e = (*link)->exchange(setpoint, 0);
  EXPECT_EQ(e.error, LinkError::kNone);
  EXPECT_EQ(peer.receive(), frame(setpoint));
  // The peer answers with console text: one datagram, one packet.
  peer.reply({0x00, 'o', 'k'});
  crtp::Packet down;
  ASSERT_TRUE((*link)->receive(down, 5'000'000'000));
  EXPECT_EQ(*crtp::decode_console(down), "ok");
  EXPECT_EQ((*link)->counters().downlink_packets, 1U);
}

TEST(UdpLink, GarbageFromThePeerIsCountedNotTrusted) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  (void)(*link)->exchange(crtp::null_packet(), 0);
  ASSERT_EQ(peer.receive(), Bytes{0xFF});
  peer.reply({});               // empty
  peer.reply(Bytes(40, 0xAA));  // oversize: more than header + 30
  peer.reply(Bytes(32, 0xAA));  // one byte too many
  peer.reply({0xFC, 1, 2});     // then a good one
  crtp::Packet down;
  ASSERT_TRUE((*link)->receive(down, 5'000'000'000));
  EXPECT_EQ(down.header, 0xFC);
  EXPECT_EQ(down.size, 2);
  EXPECT_EQ((*link)->counters().bad_responses, 3U);
}

TEST(UdpLink, ScanFindsAPeerThatAnswersTheProbe) {
  Peer peer;
  std::thread answer([&] {
    if (peer.receive() == Bytes{0xFF}) {
      peer.reply({0xFF});
    }
  });
  const auto found = scan_udp("127.0.0.1", peer.port(), 1, 5000);
  answer.join();
  ASSERT_EQ(found.size(), 1U);
  EXPECT_EQ(found[0], peer.port());
}

// CrazySim's older Gazebo plugin forwards nothing until a lone 0xF3 came, and takes a lone 0xF4
// as the client's disconnect: with `?handshake=1` the link opens with the one and closes with
// the other; its packets come between, unchanged. Nothing is acked over UDP, and the counters
// say so.
TEST(UdpLink, HandshakeOfTheOlderGazeboPlugin) {
  Peer peer;
  auto link = open_link(uri_of(peer) + "?handshake=1", {}, 0);
  ASSERT_TRUE(link) << link.error().message;
  EXPECT_EQ(peer.receive(), Bytes{0xF3}) << "the handshake first";
  const auto setpoint = crtp::encode_legacy_setpoint({.thrust = 0});
  EXPECT_EQ((*link)->exchange(setpoint, 0).error, LinkError::kNone);
  EXPECT_EQ(peer.receive(), frame(setpoint));
  EXPECT_FALSE((*link)->counters().has_acks);
  link->reset();
  EXPECT_EQ(peer.receive(), Bytes{0xF4}) << "the disconnect last";

  Peer plain;  // the current convention: the first datagram is the first packet
  auto quiet = open_link(uri_of(plain), {}, 0);
  ASSERT_TRUE(quiet);
  EXPECT_EQ((*quiet)->exchange(setpoint, 0).error, LinkError::kNone);
  EXPECT_EQ(plain.receive(), frame(setpoint));
}

TEST(UdpLink, OpenLinkByUri) {
  Peer peer;
  auto link = open_link(uri_of(peer), {}, 0);
  ASSERT_TRUE(link) << link.error().message;
  EXPECT_FALSE(open_link("udp://", {}, 0));
  EXPECT_FALSE(open_link("tcp://x", {}, 0));
}

TEST(RadioWorker, StreamsSetpointsAndQueuedPacketsOverUdp) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  RadioWorker worker(std::move(*link));
  ASSERT_TRUE(worker.start());
  // A queued external pose goes out once; setpoints: the newest one.
  const auto pose = crtp::encode_external_pose({{1.0F, 2.0F, 0.5F}, {}});
  ASSERT_TRUE(worker.enqueue(pose));
  EXPECT_EQ(peer.receive(), frame(pose));
  int seen = 0;
  for (std::uint16_t thrust = 1; thrust <= 20; ++thrust) {
    const auto sp = crtp::encode_legacy_setpoint({.thrust = thrust});
    worker.publish_setpoint(sp, fbpf::drivers::platform::now_ns());
    if (peer.receive() == frame(sp)) {
      ++seen;
    }
  }
  EXPECT_EQ(seen, 20);
  // Downlink from the peer comes out of the downlink ring.
  peer.reply({0xFC, 7});
  crtp::Packet down;
  bool got = false;
  for (int i = 0; i < 5000 && !got; ++i) {
    got = worker.pop_downlink(down);
    if (!got) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(down.header, 0xFC);
  worker.stop();
  const LinkStatus s = worker.status();
  EXPECT_FALSE(s.running);
  EXPECT_EQ(s.setpoints_sent, 20U);
  EXPECT_EQ(s.counters.downlink_packets, 1U);
}

// Latest-value and bounded-queue accounting and the order of one turn, deterministically: before
// the radio thread starts, five setpoints replace each other in their cell, three poses in
// theirs, and a two-packet ring refuses the third packet.
// The profile's stamps (WorkerOptions::profile): every setpoint sent is timed from its publish
// and its exchange; only those that carry an origin count end to end, and the trace gets a slice
// per send and a flow end for a frame's flow id.
TEST(RadioWorker, StampsEachSentSetpointForTheProfile) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  fbpf::core::rt::TraceBuffer trace(64);
  RadioProfile profile;
  profile.trace = &trace;
  WorkerOptions options;
  options.profile = &profile;
  RadioWorker worker(std::move(*link), options);
  ASSERT_TRUE(worker.start());
  for (std::uint16_t thrust = 1; thrust <= 6; ++thrust) {
    const auto sp = crtp::encode_legacy_setpoint({.thrust = thrust});
    const std::int64_t now = fbpf::drivers::platform::now_ns();
    SetpointOrigin origin;
    if (thrust % 2 == 0) {  // every other one computed from a new frame 5 ms old
      origin = {.frame_ns = now - 5'000'000, .frame_flow = thrust, .mocap_ns = now - 7'000'000};
    }
    worker.publish_setpoint(sp, now, origin);
    ASSERT_EQ(peer.receive(), frame(sp));
  }
  worker.stop();
  const auto* sent = profile.publish_to_sent.of_session(0);
  const auto* e2e = profile.frame_to_sent.of_session(0);
  const auto* mocap = profile.mocap_to_sent.of_session(0);
  ASSERT_TRUE(sent && e2e && mocap && profile.exchange.of_session(0));
  EXPECT_EQ(sent->count(), 6U);
  EXPECT_EQ(profile.exchange.of_session(0)->count(), 6U);
  EXPECT_EQ(e2e->count(), 3U);
  EXPECT_GE(e2e->summary().min_ns, 5'000'000);
  EXPECT_GE(mocap->summary().min_ns, 7'000'000);
  int slices = 0;
  int flow_ends = 0;
  for (const auto& e : trace.snapshot()) {
    slices += e.kind == fbpf::core::rt::TraceKind::kSlice ? 1 : 0;
    flow_ends += e.kind == fbpf::core::rt::TraceKind::kFlowEnd ? 1 : 0;
  }
  EXPECT_EQ(slices, 6);
  EXPECT_EQ(flow_ends, 3);
}

TEST(RadioWorker, SendsTheNewestSetpointThenTheNewestPoseThenTheQueue) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  WorkerOptions o;
  o.uplink_capacity = 2;
  RadioWorker worker(std::move(*link), o);
  for (std::uint16_t thrust = 1; thrust <= 5; ++thrust) {
    worker.publish_setpoint(crtp::encode_legacy_setpoint({.thrust = thrust}),
                            fbpf::drivers::platform::now_ns());
  }
  for (int i = 1; i <= 3; ++i) {
    const auto x_m = static_cast<float>(i);
    worker.publish_pose(crtp::encode_external_pose({{x_m, 0.0F, 0.5F}, {}}),
                        fbpf::drivers::platform::now_ns());
  }
  const auto a = crtp::encode_external_position({1.0F, 0.0F, 0.0F});
  const auto b = crtp::encode_external_position({2.0F, 0.0F, 0.0F});
  EXPECT_TRUE(worker.enqueue(a));
  EXPECT_TRUE(worker.enqueue(b));
  EXPECT_FALSE(worker.enqueue(crtp::encode_external_position({3.0F, 0.0F, 0.0F})));
  ASSERT_TRUE(worker.start());
  // The newest setpoint only, first, then the newest pose (neither waits behind the queue), then
  // the queue in order.
  EXPECT_EQ(peer.receive(), frame(crtp::encode_legacy_setpoint({.thrust = 5})));
  EXPECT_EQ(peer.receive(), frame(crtp::encode_external_pose({{3.0F, 0.0F, 0.5F}, {}})));
  EXPECT_EQ(peer.receive(), frame(a));
  EXPECT_EQ(peer.receive(), frame(b));
  LinkStatus s;
  for (int i = 0; i < 5000 && s.packets_sent < 2; ++i) {
    s = worker.status();
    if (s.packets_sent < 2) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  worker.stop();
  s = worker.status();
  EXPECT_EQ(s.setpoints_sent, 1U);
  EXPECT_EQ(s.setpoints_overwritten, 4U);
  EXPECT_EQ(s.poses_sent, 1U);
  EXPECT_EQ(s.poses_overwritten, 2U);
  EXPECT_EQ(s.poses_superseded + s.poses_dropped, 0U);
  EXPECT_EQ(s.packets_sent, 2U);
  EXPECT_EQ(s.enqueue_rejected, 1U);
  EXPECT_EQ(s.packets_dropped, 0U);
  EXPECT_EQ(worker.setpoint_age().count(), 1U);
  EXPECT_GE(s.setpoint_age_ns, 0);
  EXPECT_GE(s.pose_age_ns, 0);
}

// A setpoint already older than max_setpoint_age_ns when the radio thread reads it (the thread
// was held up) is dropped, counted, not sent late; a pose has no age limit.
TEST(RadioWorker, DropsASetpointThatIsAlreadyTooOld) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  RadioWorker worker(std::move(*link));
  const std::int64_t old_ns = fbpf::drivers::platform::now_ns() - fbpf::core::kNsPerS;
  worker.publish_setpoint(crtp::encode_legacy_setpoint({.thrust = 1}), old_ns);
  const auto old_pose = crtp::encode_external_pose({{1.0F, 0.0F, 0.5F}, {}});
  worker.publish_pose(old_pose, old_ns);
  ASSERT_TRUE(worker.start());
  EXPECT_EQ(peer.receive(), frame(old_pose)) << "the setpoint does not go out before it";
  LinkStatus s;
  for (int i = 0; i < 5000 && s.setpoints_dropped == 0; ++i) {
    s = worker.status();
    if (s.setpoints_dropped == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  EXPECT_EQ(s.setpoints_dropped, 1U);
  const auto fresh = crtp::encode_legacy_setpoint({.thrust = 2});
  worker.publish_setpoint(fresh, fbpf::drivers::platform::now_ns());
  EXPECT_EQ(peer.receive(), frame(fresh));
  worker.stop();
  s = worker.status();
  EXPECT_EQ(s.setpoints_sent, 1U);
  EXPECT_EQ(s.setpoints_dropped, 1U);
  EXPECT_EQ(s.poses_sent, 1U);
  EXPECT_GE(s.setpoint_age_ns, 0);
  EXPECT_EQ(worker.setpoint_age().count(), 2U) << "one age per setpoint read, dropped or not";
}

// The publisher wakes the radio thread: with an idle wait far longer than the peer waits (10 s
// against 5 s), a setpoint (a pose, a queued packet) published while the thread is idle still
// arrives, and stop() does not wait out the idle wait either.
TEST(RadioWorker, PublishWakesTheIdleRadioThread) {
  Peer peer;
  auto link = UdpLink::open({"127.0.0.1", peer.port()});
  ASSERT_TRUE(link);
  WorkerOptions o;
  o.idle_wait_ns = 10 * fbpf::core::kNsPerS;
  RadioWorker worker(std::move(*link), o);
  ASSERT_TRUE(worker.start());
  for (std::uint16_t thrust = 1; thrust <= 3; ++thrust) {
    // Let the thread go idle first: its status stops changing once it waits.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto sp = crtp::encode_legacy_setpoint({.thrust = thrust});
    worker.publish_setpoint(sp, fbpf::drivers::platform::now_ns());
    EXPECT_EQ(peer.receive(), frame(sp)) << "setpoint " << thrust;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto pose = crtp::encode_external_pose({{1.0F, 0.0F, 0.5F}, {}});
  worker.publish_pose(pose, fbpf::drivers::platform::now_ns());
  EXPECT_EQ(peer.receive(), frame(pose));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const auto position = crtp::encode_external_position({1.0F, 0.0F, 0.0F});
  ASSERT_TRUE(worker.enqueue(position));
  EXPECT_EQ(peer.receive(), frame(position));
  worker.stop();
  EXPECT_FALSE(worker.status().running);
}

// Started without the privileges for SCHED_FIFO (in a child that drops them, as CI runs), the
// radio thread still runs, at SCHED_OTHER, and its report says what it wanted and why not.
TEST(RadioWorker, ReportsItsFallbackWhenStartedUnprivileged) {
  const int code = fbpf::test::in_child([] {
    if (!fbpf::test::drop_realtime_privileges()) {
      return fbpf::test::kSkipExit;
    }
    Peer peer;
    auto link = UdpLink::open({"127.0.0.1", peer.port()});
    if (!link) {
      return 2;
    }
    WorkerOptions o;
    o.thread = {.name = "radio", .fifo_priority = 75, .cpu = 0};
    RadioWorker worker(std::move(*link), o);
    const auto report = worker.start();
    if (!report) {
      return 3;
    }
    const std::string text = report->describe();
    const bool fell_back = !report->realtime() && report->policy == SCHED_OTHER &&
                           report->sched == fbpf::drivers::platform::SchedOutcome::kRlimitRtprio &&
                           text.find("radio: SCHED_OTHER (wanted FIFO 75: RLIMIT_RTPRIO") == 0 &&
                           text.find("no CAP_SYS_NICE") != std::string::npos && report->pinned;
    // It still works: a setpoint goes out.
    const auto sp = crtp::encode_legacy_setpoint({.thrust = 1});
    worker.publish_setpoint(sp, fbpf::drivers::platform::now_ns());
    const bool sent = peer.receive() == frame(sp);
    worker.stop();
    return fell_back ? (sent ? 0 : 5) : 4;
  });
  if (code == fbpf::test::kSkipExit) {
    GTEST_SKIP() << "could not drop CAP_SYS_NICE / RLIMIT_RTPRIO in the child";
  }
  EXPECT_EQ(code, 0)
      << "2: no link, 3: no thread, 4: report did not show the fallback, 5: not sent";
}

// The radio link in the common device shape: waiting, streaming, lost, with its error and every
// counter that matters kept.
TEST(RadioWorker, ReportsThroughTheCommonDeviceStatus) {
  using fbpf::drivers::platform::DeviceState;
  LinkStatus s;
  EXPECT_EQ(device_status(s, "radio://0/80/2M/E7E7E7E7E7").state, DeviceState::kWaiting);
  s.counters.connected = true;
  EXPECT_EQ(device_status(s, "x").state, DeviceState::kOpen);
  s.counters.acked = 10;
  s.counters.no_ack = 2;
  s.counters.io_errors = 1;
  s.counters.timeouts = 4;
  s.setpoints_dropped = 1;
  s.poses_dropped = 4;
  s.packets_dropped = 2;
  s.downlink_overflow = 3;
  auto d = device_status(s, "radio://0/80/2M/E7E7E7E7E7");
  EXPECT_EQ(d.state, DeviceState::kStreaming);
  EXPECT_EQ(d.kind, fbpf::drivers::platform::DeviceKind::kRadio);
  EXPECT_EQ(d.uri_text(), "radio://0/80/2M/E7E7E7E7E7");
  EXPECT_FALSE(d.has_error);
  EXPECT_EQ(d.counters.items, 10U);
  EXPECT_EQ(d.counters.errors, 3U);
  EXPECT_EQ(d.counters.drops, 10U);
  EXPECT_EQ(d.counters.timeouts, 4U);
  s.counters.connected = false;
  s.counters.disconnects = 1;
  s.last_error = LinkError::kDisconnected;
  d = device_status(s, "radio://0/80/2M/E7E7E7E7E7");
  EXPECT_EQ(d.state, DeviceState::kLost);
  EXPECT_TRUE(d.has_error);
  EXPECT_EQ(d.error_code, static_cast<int>(LinkError::kDisconnected));
  EXPECT_EQ(d.error_text(), "disconnected");
}
