// The client against the project's NatNet server through real sockets on loopback: multicast
// pinned to lo (IP_MULTICAST_IF 127.0.0.1, group joined on 127.0.0.1) and unicast with
// connect and keep-alive. Poses arrive; skipped frame numbers count as drops; malformed
// datagrams are counted; model definitions are re-requested when a frame says so.
//
// Multicast on lo: this sandbox's lo lacks the MULTICAST flag, yet Linux delivers looped-back
// multicast to a socket that joined the group on 127.0.0.1 (checked: without the join nothing
// arrives). Tests use a pid-derived data port and their own group, so that parallel runs and
// other programs do not see each other's frames.
#include <atomic>
#include <chrono>
#include <limits>
#include <stop_token>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/rt/latest_cell.hpp"
#include "drivers/mocap/natnet/natnet_client.hpp"
#include "drivers/mocap/natnet/natnet_receiver.hpp"
#include "drivers/mocap/natnet/natnet_server.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/device_status.hpp"

namespace fbpf::drivers::mocap::natnet {
namespace {

namespace proto = core::proto::natnet;

constexpr std::int64_t kMs = core::kNsPerMs;
constexpr std::int64_t kSecond = 1000 * kMs;
// Generous bound on loops that wait for a datagram to cross loopback: not a timing assertion,
// only a way to fail instead of hanging.
constexpr int kMaxIterations = 5000;

std::uint16_t test_port(int salt) {
  return static_cast<std::uint16_t>(20000 + (getpid() * 7 + salt * 101) % 20000);
}

struct Names {
  std::string wand = "Wand";
  std::string quad = "Crazyflie";
};

proto::ModelDefinitions models(const Names& names) {
  proto::ModelDefinitions m;
  proto::RigidBodyDescription wand;
  wand.name = names.wand;
  wand.id = 1;
  proto::RigidBodyDescription quad;
  quad.name = names.quad;
  quad.id = 7;
  m.rigid_bodies.push_back(wand);
  m.rigid_bodies.push_back(quad);
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kRigidBody, 0});
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kRigidBody, 1});
  return m;
}

proto::FrameOfData frame(std::int32_t number, std::uint64_t ticks, std::int16_t params = 0) {
  proto::FrameOfData f;
  f.frame_number = number;
  proto::RigidBody wand;
  wand.id = 1;
  wand.params = 1;
  proto::RigidBody quad;
  quad.id = 7;
  quad.position_m = proto::Vec3{0.5F, 1.2F, -0.3F};  // Y-up
  quad.orientation = proto::Quat{0.0F, 0.0F, 0.0F, 1.0F};
  quad.mean_error_m = 0.0004F;
  quad.params = proto::kRigidBodyTrackingValid;
  f.rigid_bodies.push_back(wand);
  f.rigid_bodies.push_back(quad);
  f.has_high_res_stamps = true;
  f.mid_exposure_ticks = ticks - 50'000;  // 5 ms at 10 MHz
  f.data_received_ticks = ticks - 10'000;
  f.transmit_ticks = ticks;
  f.params = params;
  return f;
}

struct EventLog {
  int malformed = 0;
  int models = 0;
  std::int64_t last_body = -2;
};

void record(void* context, const NatNetEvent& event) {
  auto* log = static_cast<EventLog*>(context);
  if (event.kind == NatNetEvent::Kind::kMalformed) {
    ++log->malformed;
  } else if (event.kind == NatNetEvent::Kind::kModelDefinitions) {
    ++log->models;
    log->last_body = event.value;
  }
}

// Runs the server's command loop on a thread while the client starts up (connect blocks until
// the server info arrives).
std::unique_ptr<NatNetClient> connect_with_server(NatNetServer& server, const NatNetOptions& o,
                                                  core::rt::LatestCell<MocapPose>& cell,
                                                  EventLog& log) {
  std::atomic<bool> done{false};
  std::thread serving([&] {
    while (!done.load(std::memory_order_acquire)) {
      server.poll_commands(5 * kMs);
    }
  });
  auto client = NatNetClient::connect(o, cell, &record, &log);
  done.store(true, std::memory_order_release);
  serving.join();
  EXPECT_TRUE(client) << client.error().message;
  return client ? std::move(*client) : nullptr;
}

// Pumps both sides until `condition` holds.
template <class Condition>
bool pump(NatNetServer& server, NatNetClient& client, Condition condition) {
  for (int i = 0; i < kMaxIterations && !condition(); ++i) {
    server.poll_commands(0);
    client.poll(1 * kMs);
  }
  return condition();
}

// A server on an ephemeral command port, serving the two-body model definitions.
std::unique_ptr<NatNetServer> open_server(NatNetServerOptions so, const Names& names) {
  so.command_port = 0;
  auto server = NatNetServer::open(so);
  if (!server) {
    ADD_FAILURE() << server.error().message;
    return nullptr;
  }
  EXPECT_TRUE((*server)->set_models(models(names)));
  return std::move(*server);
}

// A NatNet 4.2 server multicasting to `group` on lo, on a data port of its own (`salt`).
NatNetServerOptions multicast_on_lo(const char* group, int salt) {
  NatNetServerOptions so;
  so.multicast = true;
  so.multicast_group = group;
  so.multicast_interface = "127.0.0.1";
  so.data_port = test_port(salt);
  so.version = proto::Version{4, 2, 0, 0};
  return so;
}

// A NatNet 3.0 server sending frames by unicast, on a data port of its own (`salt`).
NatNetServerOptions unicast_v3(int salt) {
  NatNetServerOptions so;
  so.multicast = false;
  so.data_port = test_port(salt);
  so.version = proto::Version{3, 0, 0, 0};
  return so;
}

NatNetOptions client_options(const NatNetServer& server, const std::string& body) {
  NatNetOptions o;
  o.server_ip = "127.0.0.1";
  o.local_ip = "127.0.0.1";
  o.command_port = server.command_endpoint().port;
  o.body = body;
  o.echo_period_ns = 20 * kMs;
  return o;
}

TEST(NatNetLoopback, MulticastOnLoPosesDropsAndModelChanges) {
  const NatNetServerOptions so = multicast_on_lo("239.255.77.11", 1);
  const Names names;
  auto server = open_server(so, names);
  ASSERT_NE(server, nullptr);

  core::rt::LatestCell<MocapPose> cell;
  EventLog log;
  auto client = connect_with_server(*server, client_options(*server, "Crazyflie"), cell, log);
  ASSERT_NE(client, nullptr);
  const NatNetSession& session = client->session();
  EXPECT_TRUE(session.server_answered);
  EXPECT_EQ(session.version, (proto::Version{4, 2, 0, 0}));
  EXPECT_EQ(session.data_port, so.data_port);
  EXPECT_EQ(session.multicast_group, "239.255.77.11");
  EXPECT_EQ(session.clock_frequency_hz, 10'000'000U);
  EXPECT_GE(session.receive_buffer_bytes, 65536);

  // Model definitions map the name to id 7.
  ASSERT_TRUE(pump(*server, *client, [&] { return client->body_id() == 7; }));
  EXPECT_EQ(log.last_body, 7);
  // Echo exchanges synchronize the clock.
  ASSERT_TRUE(pump(*server, *client, [&] { return client->clock().synchronized(); }));

  // Frames 1, 2, 3, 5, 6, 10: four drops.
  std::uint64_t published = 0;
  for (const std::int32_t number : {1, 2, 3, 5, 6, 10}) {
    ASSERT_TRUE(server->send_frame(frame(number, server->ticks_now())));
    ++published;
    ASSERT_TRUE(pump(
        *server, *client,
        [&] { return client->stats().published.load(std::memory_order_relaxed) == published; }))
        << "frame " << number;
    MocapPose pose;
    ASSERT_NE(cell.read(pose), 0U);
    EXPECT_EQ(pose.frame_number, number);
    EXPECT_EQ(pose.body_id, 7);
    EXPECT_TRUE(pose.tracking_valid);
    EXPECT_FLOAT_EQ(pose.mean_error_m, 0.0004F);
    // Y-up (0.5, 1.2, −0.3) → Z-up (0.5, 0.3, 1.2).
    EXPECT_NEAR(pose.p_world_m[0], 0.5, 1e-6);
    EXPECT_NEAR(pose.p_world_m[1], 0.3, 1e-6);
    EXPECT_NEAR(pose.p_world_m[2], 1.2, 1e-6);
    EXPECT_GT(pose.t_receive_ns, 0);
    ASSERT_TRUE(pose.has_system_latency);
    EXPECT_NEAR(pose.system_latency_s, 0.005F, 1e-6F);
    ASSERT_TRUE(pose.has_mid_exposure);
    // The server's clock is this host's CLOCK_MONOTONIC: the mapped mid-exposure is 5 ms before
    // the send within the echo round trip's bound, and before the receive.
    EXPECT_LT(pose.t_mid_exposure_ns, pose.t_receive_ns);
  }
  EXPECT_EQ(client->stats().drops.load(std::memory_order_relaxed), 4U);
  EXPECT_EQ(client->stats().frames.load(std::memory_order_relaxed), 6U);

  // A malformed datagram on the data path is counted and reported, not trusted.
  const std::uint8_t junk[] = {7, 0, 8, 0, 1, 2, 3, 4, 0xFF, 0xFF, 0xFF, 0xFF};
  server->send_raw(junk);
  ASSERT_TRUE(pump(*server, *client,
                   [&] { return client->stats().malformed.load(std::memory_order_relaxed) == 1; }));
  EXPECT_EQ(log.malformed, 1);
  // The same in the common device shape: streaming, the decode error, frames, drops, errors.
  const auto status = device_status(*client, "natnet://127.0.0.1", platform::now_ns(), kSecond);
  EXPECT_EQ(status.state, platform::DeviceState::kStreaming);
  EXPECT_EQ(status.kind, platform::DeviceKind::kMocap);
  EXPECT_EQ(status.counters.items, 6U);
  EXPECT_EQ(status.counters.drops, 4U);
  EXPECT_EQ(status.counters.errors, 1U);
  EXPECT_TRUE(status.has_error);
  EXPECT_FALSE(status.error_text().empty());
  EXPECT_EQ(
      device_status(*client, "natnet://127.0.0.1", platform::now_ns() + 2 * kSecond, kSecond).state,
      platform::DeviceState::kLost)
      << "no frame for longer than lost_after_ns";

  // A frame saying the model list changed makes the client ask again.
  const std::uint64_t requests = server->stats().model_requests;
  ASSERT_TRUE(server->send_frame(frame(11, server->ticks_now(), proto::kFrameModelListChanged)));
  ASSERT_TRUE(pump(*server, *client, [&] { return server->stats().model_requests > requests; }));
  ASSERT_TRUE(pump(*server, *client, [&] { return log.models >= 2; }));
  EXPECT_EQ(client->body_id(), 7);
}

// A server of the two-body definitions and a client connected to it, following `body`.
struct Session {
  std::unique_ptr<NatNetServer> server;
  core::rt::LatestCell<MocapPose> cell;
  EventLog log;
  std::unique_ptr<NatNetClient> client;
};

void open_session(Session& s, const NatNetServerOptions& so, const std::string& body) {
  s.server = open_server(so, Names{});
  ASSERT_NE(s.server, nullptr);
  s.client = connect_with_server(*s.server, client_options(*s.server, body), s.cell, s.log);
  ASSERT_NE(s.client, nullptr);
}

// issue 18: only the server's address is heard. A host that sends frames to the group, or to
// the client's own port, is counted as foreign and never published; the frame-number gap is
// computed without overflow whatever the numbers.
TEST(NatNetLoopback, DatagramsFromAnyoneButTheServerAreCountedNotTrusted) {
  const NatNetServerOptions so = multicast_on_lo("239.255.77.15", 5);
  Session session;
  ASSERT_NO_FATAL_FAILURE(open_session(session, so, "7"));
  NatNetServer* server = session.server.get();
  NatNetClient* client = session.client.get();
  core::rt::LatestCell<MocapPose>& cell = session.cell;
  const auto published = [&] { return client->stats().published.load(std::memory_order_relaxed); };
  const auto foreign = [&] { return client->stats().foreign.load(std::memory_order_relaxed); };
  ASSERT_TRUE(server->send_frame(frame(1, server->ticks_now())));
  ASSERT_TRUE(pump(*server, *client, [&] { return published() == 1; }));

  // Another host on loopback (127.0.0.2) forges frames: to the group and to the command port.
  auto forger = UdpSocket::open(Endpoint{0x7F000002, 0}, false);
  ASSERT_TRUE(forger) << forger.error().message;
  ASSERT_TRUE(forger->set_multicast_interface(0x7F000001));
  proto::Datagram forged;
  proto::FrameOfData fake = frame(2, server->ticks_now());
  fake.rigid_bodies[1].position_m = proto::Vec3{9.0F, 9.0F, 9.0F};
  ASSERT_TRUE(proto::encode_frame(forged, so.version, fake));
  std::uint32_t group = 0;
  ASSERT_TRUE(parse_ipv4(so.multicast_group, group));
  ASSERT_TRUE(forger->send_to(Endpoint{group, so.data_port}, forged));
  ASSERT_TRUE(forger->send_to(client->command_endpoint(), forged));
  ASSERT_TRUE(pump(*server, *client, [&] { return foreign() >= 2; }));
  EXPECT_EQ(foreign(), 2U);
  EXPECT_EQ(published(), 1U);
  MocapPose pose;
  ASSERT_NE(cell.read(pose), 0U);
  EXPECT_EQ(pose.frame_number, 1);

  // Hostile frame numbers from the server itself: INT32_MIN, then INT32_MAX is a gap of
  // 2^32 - 2 frames (computed in 64 bits), then back to 1 is a restart.
  constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
  constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
  for (const std::int32_t number : {kMin, kMax, 1}) {
    ASSERT_TRUE(server->send_frame(frame(number, server->ticks_now())));
  }
  ASSERT_TRUE(pump(*server, *client, [&] { return published() == 4; }));
  EXPECT_EQ(client->stats().drops.load(std::memory_order_relaxed), 4294967294U);
  EXPECT_EQ(client->stats().duplicates.load(std::memory_order_relaxed), 2U);
}

// issue 18: the test server's unicast client list is bounded (every client gets every frame).
TEST(NatNetLoopback, TheServerBoundsItsUnicastClients) {
  NatNetServerOptions so;
  so.multicast = false;
  so.data_port = test_port(6);
  auto server = open_server(so, Names{});
  ASSERT_NE(server, nullptr);
  proto::Datagram connect;
  proto::ConnectRequest request;
  ASSERT_TRUE(proto::encode_connect(connect, request));
  std::vector<UdpSocket> peers;
  for (std::size_t i = 0; i <= NatNetServer::kMaxUnicastClients; ++i) {
    auto peer = UdpSocket::open(Endpoint{0x7F000001, 0}, false);
    ASSERT_TRUE(peer);
    ASSERT_TRUE(peer->send_to(server->command_endpoint(), connect));
    peers.push_back(std::move(*peer));
  }
  for (int i = 0;
       i < kMaxIterations && server->stats().connects <= NatNetServer::kMaxUnicastClients; ++i) {
    server->poll_commands(1 * kMs);
  }
  EXPECT_EQ(server->stats().connects, NatNetServer::kMaxUnicastClients + 1);
  EXPECT_EQ(server->unicast_clients(), NatNetServer::kMaxUnicastClients);
  EXPECT_EQ(server->stats().clients_refused, 1U);
}

// The mocap thread: the receiver connects, polls on its own RtThread, publishes poses to the
// cell and hands the client's events to this thread through its ring.
TEST(NatNetLoopback, ReceiverRunsTheClientOnTheMocapThread) {
  const NatNetServerOptions so = multicast_on_lo("239.255.77.12", 3);
  auto server = open_server(so, Names{});
  ASSERT_NE(server, nullptr);
  std::atomic<bool> done{false};
  std::thread serving([&] {
    while (!done.load(std::memory_order_acquire)) {
      server->poll_commands(1 * kMs);
    }
  });
  core::rt::LatestCell<MocapPose> cell;
  auto receiver = NatNetReceiver::start(client_options(*server, "Crazyflie"), cell,
                                        {.thread = {.name = "mocap-test"}, .wait_ns = 5 * kMs});
  done.store(true, std::memory_order_release);
  serving.join();  // from here on only this thread drives the server
  ASSERT_TRUE(receiver) << receiver.error().message;
  EXPECT_FALSE((*receiver)->report().realtime());
  EXPECT_TRUE((*receiver)->client().session().server_answered);
  // The server answers the model request; the event comes through the ring, and frames sent
  // now reach the cell without this thread polling the client.
  bool models = false;
  MocapPose pose;
  for (int i = 0; i < kMaxIterations && (!models || pose.frame_number != 42); ++i) {
    server->poll_commands(0);
    for (NatNetEvent e; (*receiver)->pop_event(e);) {
      models = models || e.kind == NatNetEvent::Kind::kModelDefinitions;
    }
    if (models && i % 50 == 0) {
      ASSERT_TRUE(server->send_frame(frame(42, server->ticks_now())));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    cell.read(pose);
  }
  EXPECT_TRUE(models);
  EXPECT_EQ(pose.frame_number, 42);
  EXPECT_EQ(pose.body_id, 7);
  (*receiver)->stop();
  EXPECT_EQ((*receiver)->events_dropped(), 0U);
}

TEST(NatNetLoopback, UnicastConnectKeepAliveAndDisconnect) {
  const NatNetServerOptions so = unicast_v3(2);
  const Names names;
  auto server = open_server(so, names);
  ASSERT_NE(server, nullptr);

  core::rt::LatestCell<MocapPose> cell;
  EventLog log;
  NatNetOptions o = client_options(*server, "7");  // by id
  // By host name, as Motive users write the server (issue 19, point 4): resolved when the
  // client starts, its replies recognised by the resolved address.
  o.server_ip = "localhost";  // /etc/hosts
  o.unicast = true;
  o.keepalive_period_ns = 10 * kMs;
  o.up_axis = UpAxis::kZUp;
  auto client = connect_with_server(*server, o, cell, log);
  ASSERT_NE(client, nullptr);
  EXPECT_FALSE(client->session().server_multicast);
  EXPECT_EQ(server->unicast_clients(), 1U);
  EXPECT_EQ(client->body_id(), 7);

  ASSERT_TRUE(pump(*server, *client, [&] { return server->stats().keepalives >= 3; }));
  EXPECT_GE(client->stats().keepalives_sent.load(std::memory_order_relaxed), 3U);

  ASSERT_TRUE(server->send_frame(frame(100, server->ticks_now())));
  ASSERT_TRUE(server->send_frame(frame(103, server->ticks_now())));
  ASSERT_TRUE(pump(*server, *client,
                   [&] { return client->stats().published.load(std::memory_order_relaxed) == 2; }));
  MocapPose pose;
  ASSERT_NE(cell.read(pose), 0U);
  EXPECT_EQ(pose.frame_number, 103);
  EXPECT_NEAR(pose.p_world_m[1], 1.2, 1e-6);  // Z-up: unchanged
  EXPECT_EQ(client->stats().drops.load(std::memory_order_relaxed), 2U);

  client.reset();  // sends NAT_DISCONNECT
  for (int i = 0; i < kMaxIterations && server->stats().disconnects == 0; ++i) {
    server->poll_commands(1 * kMs);
  }
  EXPECT_EQ(server->stats().disconnects, 1U);
  EXPECT_EQ(server->unicast_clients(), 0U);
}

TEST(NatNetLoopback, ForcedVersionWhenTheServerNeverAnswers) {
  // A bound socket that never answers stands in for a silent server.
  auto silent = UdpSocket::open(Endpoint{0x7F000001, 0}, false);
  ASSERT_TRUE(silent);
  NatNetOptions o;
  o.command_port = silent->local().port;
  o.data_port = test_port(3);
  o.multicast_group = "239.255.77.12";
  o.server_info_timeout_ns = 20 * kMs;
  o.server_info_attempts = 2;
  core::rt::LatestCell<MocapPose> cell;
  auto refused = NatNetClient::connect(o, cell);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().field, "natnet_version");
  o.forced_version = proto::Version{3, 0, 0, 0};
  auto client = NatNetClient::connect(o, cell);
  ASSERT_TRUE(client) << client.error().message;
  EXPECT_FALSE((*client)->session().server_answered);
  EXPECT_EQ((*client)->session().version, o.forced_version);
}

// The server's own loop: paced frames numbered from 1, stamped, answering the client's commands
// between frames; it ends when stop is requested.
TEST(NatNetLoopback, ServeFramesStreamsUntilStopAndAnswersCommandsMeanwhile) {
  NatNetServerOptions so;
  so.multicast = false;
  so.data_port = test_port(4);
  const Names names;
  auto server = open_server(so, names);
  ASSERT_NE(server, nullptr);
  std::stop_source stop;
  std::atomic<int> filled{0};
  Expected<void> served;
  std::thread serving([&] {
    served = serve_frames(
        *server, {.rate_hz = 200.0},
        [&](std::int32_t number, double t_s, proto::FrameOfData& f) {
          EXPECT_EQ(f.frame_number, number);
          EXPECT_DOUBLE_EQ(f.timestamp_s, t_s);
          EXPECT_DOUBLE_EQ(t_s, number / 200.0);
          EXPECT_TRUE(f.rigid_bodies.empty());  // cleared for each frame
          proto::RigidBody quad;
          quad.id = 7;
          quad.position_m = proto::Vec3{0.5F, 1.2F, -0.3F};
          quad.orientation = proto::Quat{0.0F, 0.0F, 0.0F, 1.0F};
          quad.params = proto::kRigidBodyTrackingValid;
          f.rigid_bodies.push_back(quad);
          filled.fetch_add(1, std::memory_order_relaxed);
        },
        stop.get_token());
  });
  // The client's connect is answered by serve_frames() between frames (no other thread polls).
  core::rt::LatestCell<MocapPose> cell;
  EventLog log;
  NatNetOptions o = client_options(*server, "Crazyflie");
  o.unicast = true;
  auto client = NatNetClient::connect(o, cell, &record, &log);
  ASSERT_TRUE(client) << client.error().message;
  for (int i = 0;
       i < kMaxIterations && (*client)->stats().published.load(std::memory_order_relaxed) < 10;
       ++i) {
    (*client)->poll(1 * kMs);
  }
  stop.request_stop();
  serving.join();
  EXPECT_TRUE(served) << served.error().message;
  EXPECT_GE((*client)->stats().published.load(std::memory_order_relaxed), 10U);
  MocapPose pose;
  ASSERT_NE(cell.read(pose), 0U);
  EXPECT_GT(pose.frame_number, 1);
  EXPECT_NEAR(pose.p_world_m[0], 0.5, 1e-6);
  // The stamps say the cameras exposed 4 ms and Motive received 1 ms before sending.
  ASSERT_TRUE(pose.has_system_latency);
  EXPECT_NEAR(pose.system_latency_s, 0.004, 1e-6);
  ASSERT_TRUE(pose.has_software_latency);
  EXPECT_NEAR(pose.software_latency_s, 0.001, 1e-6);
  EXPECT_EQ(server->stats().frames_sent, static_cast<std::uint64_t>(filled.load()));
  EXPECT_GE(server->stats().connects, 1U);
}

TEST(NatNetLoopback, ServeFramesSendsCountFramesOrNoneWhenStoppedOrBadRate) {
  NatNetServerOptions so;
  so.data_port = test_port(5);
  so.multicast_group = "239.255.42.98";
  const Names names;
  auto server = open_server(so, names);
  ASSERT_NE(server, nullptr);
  std::int32_t last = 0;
  const FrameFill note = [&](std::int32_t number, double, proto::FrameOfData&) { last = number; };
  ASSERT_TRUE(serve_frames(*server, {.rate_hz = 1000.0, .count = 5}, note, {}));
  EXPECT_EQ(last, 5);
  EXPECT_EQ(server->stats().frames_sent, 5U);
  std::stop_source stopped;
  stopped.request_stop();
  ASSERT_TRUE(serve_frames(*server, {.rate_hz = 1000.0, .count = 5}, note, stopped.get_token()));
  EXPECT_EQ(server->stats().frames_sent, 5U);
  EXPECT_FALSE(serve_frames(*server, {.rate_hz = 0.0}, note, {}));
  EXPECT_FALSE(serve_frames(*server, {.rate_hz = 2000.0}, note, {}));
}

}  // namespace
}  // namespace fbpf::drivers::mocap::natnet
