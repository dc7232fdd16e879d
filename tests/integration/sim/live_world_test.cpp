// The live world (daemon/world/live_world.hpp) through the host code that talks to it: the CRTP
// link tools over UDP, the NatNet client, the sim:// camera. Loopback only, ephemeral ports;
// timing bounds are generous (the machine is shared): only the firmware model's thresholds
// (500 ms level-out, 2 s motors-off) are checked as lower bounds.
#include "daemon/world/live_world.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/sim/quadrotor.hpp"
#include "drivers/camera/open_camera.hpp"
#include "drivers/mocap/natnet/natnet_client.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/link_tools.hpp"
#include "drivers/radio/log_param_client.hpp"
#include "drivers/radio/udp_link.hpp"
#include "tests/support/loopback_udp.hpp"

namespace fbpf::world {
namespace {

namespace crtp = core::proto::crtp;
namespace nn = drivers::mocap::natnet;
using core::kNsPerMs;
using core::kNsPerS;
using drivers::platform::now_ns;
using drivers::platform::sleep_for_ns;

const std::filesystem::path kSource(FBPF_SOURCE_DIR);

// A free UDP port on loopback for the NatNet data port (the client binds it, the world sends).
std::uint16_t free_udp_port() {
  const test::LoopbackUdpSocket probe;
  return probe.port();
}

LiveWorldOptions test_options(const char* tag) {
  LiveWorldOptions o;
  o.arena = kSource / "config/arenas/paper.toml";
  o.calibration = kSource / "config/calibration/sim_fisheye_120.yaml";
  o.crtp_port = 0;
  o.natnet_command_port = 0;
  o.natnet_data_port = free_udp_port();
  o.camera_socket = std::filesystem::temp_directory_path() /
                    ("fbpf-live-" + std::string(tag) + "-" + std::to_string(getpid()) + ".sock");
  return o;
}

std::unique_ptr<LiveWorld> start_world(const LiveWorldOptions& o) {
  auto world = LiveWorld::start(o);
  EXPECT_TRUE(world) << world.error().message;
  return world ? std::move(*world) : nullptr;
}

std::unique_ptr<drivers::radio::UdpLink> open_link(const LiveWorld& world) {
  auto uri = drivers::radio::parse_link_uri(world.radio_uri());
  EXPECT_TRUE(uri);
  auto link = drivers::radio::UdpLink::open(std::get<drivers::radio::UdpUri>(*uri));
  EXPECT_TRUE(link);
  return link ? std::move(*link) : nullptr;
}

TEST(LiveWorld, AnswersTheScanProbeTheEchoAndTheVersionQueries) {
  auto world = start_world(test_options("link"));
  ASSERT_TRUE(world);
  const std::uint16_t port = static_cast<std::uint16_t>(
      std::stoi(world->radio_uri().substr(world->radio_uri().rfind(':') + 1)));
  // cflib's scan: a lone 0xFF, any answer within 100 ms (here generous).
  EXPECT_EQ(drivers::radio::scan_udp("127.0.0.1", port, 1, 2000), std::vector<std::uint16_t>{port});
  EXPECT_GE(world->stats().crtp_scan_probes, 1U);

  auto link = open_link(*world);
  ASSERT_TRUE(link);
  const drivers::radio::CrazyflieIdentity id = drivers::radio::probe_protocol(*link);
  EXPECT_TRUE(id.crazyflie_banner);
  ASSERT_TRUE(id.protocol_version);
  EXPECT_EQ(*id.protocol_version, crtp::kProtocolSupervisorPort);
  ASSERT_TRUE(id.firmware);
  EXPECT_FALSE(id.firmware->empty());
  ASSERT_TRUE(id.device_type);
  EXPECT_EQ(*id.device_type, "CF2.1");
  EXPECT_TRUE(drivers::radio::echo_round_trip(*link, 0xC0FFEE));

  // Bad datagrams are counted and dropped; the world keeps answering.
  test::LoopbackUdpSocket peer;
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const std::vector<std::uint8_t> oversize(40, 0x3C);
  peer.send_to(oversize, to);
  peer.send_to(std::span<const std::uint8_t>(), to);
  EXPECT_TRUE(drivers::radio::echo_round_trip(*link, 7));
  EXPECT_GE(world->stats().crtp_bad_datagrams, 2U);
  EXPECT_GE(world->stats().crtp_datagrams_out, 5U);
}

TEST(LiveWorld, NamesThePortInUse) {
  auto first = start_world(test_options("busy1"));
  ASSERT_TRUE(first);
  const std::string uri = first->radio_uri();
  LiveWorldOptions o = test_options("busy1");  // the same camera socket too
  o.crtp_port = static_cast<std::uint16_t>(std::stoi(uri.substr(uri.rfind(':') + 1)));
  auto second = LiveWorld::start(o);
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find(std::to_string(o.crtp_port)), std::string::npos)
      << second.error().message;
  // The world that could not start left the first one's camera socket alone.
  EXPECT_TRUE(std::filesystem::exists(o.camera_socket));
  EXPECT_EQ(first->camera_uri(), "sim://" + o.camera_socket.string());

  LiveWorldOptions bad = test_options("noarena");
  bad.arena = "/nonexistent/arena.toml";
  auto missing = LiveWorld::start(bad);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/arena.toml"), std::string::npos)
      << missing.error().message;
}

// Legacy RPYT at 100 Hz for `duration_ns`; returns the time of the last send.
std::int64_t stream_thrust(drivers::radio::UdpLink& link, std::uint16_t thrust,
                           std::int64_t duration_ns) {
  const std::int64_t end = now_ns() + duration_ns;
  std::int64_t sent = 0;
  for (std::int64_t t = now_ns(); t < end; t += 10 * kNsPerMs) {
    sent = now_ns();
    (void)link.exchange(crtp::encode_legacy_setpoint({.thrust = thrust}), sent);
    drivers::platform::sleep_until_ns(t + 10 * kNsPerMs);
  }
  return sent;
}

TEST(LiveWorld, HoverThrustLiftsThenTheWatchdogLevelsOutAndLocksTheMotors) {
  auto world = start_world(test_options("hover"));
  ASSERT_TRUE(world);
  auto link = open_link(*world);
  ASSERT_TRUE(link);
  const double z0 = world->truth().position_m.z();
  EXPECT_NEAR(z0, 0.0, 1e-9);  // on the floor at the start
  EXPECT_NEAR(world->truth().position_m.x(), world->layout().start_m.x(), 0.2);

  // Thrust above the unlock: the motors stay locked without the thrust-0 packet first.
  auto vehicle = core::sim::Quadrotor::create({}, {});
  ASSERT_TRUE(vehicle);
  const auto climb = static_cast<std::uint16_t>(vehicle->hover_command() * 1.15);
  stream_thrust(*link, climb, 300 * kNsPerMs);
  EXPECT_TRUE(world->truth().thrust_locked);
  EXPECT_LT(world->truth().position_m.z(), 0.001);

  stream_thrust(*link, 0, 300 * kNsPerMs);  // the unlock
  EXPECT_FALSE(world->truth().thrust_locked);
  const std::int64_t last_send = stream_thrust(*link, climb, 1500 * kNsPerMs);
  const LiveWorld::Truth flying = world->truth();
  EXPECT_TRUE(flying.motors_on);
  EXPECT_EQ(flying.supervisor, core::sim::SupervisorState::kFlying);
  EXPECT_GT(flying.position_m.z(), 0.1) << "1.15 x hover thrust for 1.5 s climbs";
  EXPECT_GE(flying.link.rpyt, 150U);

  // The stream stops: level-out after 500 ms, motors off after 2 s.
  std::int64_t level_out_ns = -1;
  std::int64_t locked_ns = -1;
  for (std::int64_t t = last_send; t - last_send < 6 * kNsPerS && locked_ns < 0; t = now_ns()) {
    const LiveWorld::Truth s = world->truth();
    if (s.supervisor == core::sim::SupervisorState::kLevelOut && level_out_ns < 0) {
      level_out_ns = s.t_ns - last_send;
    }
    if (s.supervisor == core::sim::SupervisorState::kLocked) {
      locked_ns = s.t_ns - last_send;
      EXPECT_FALSE(s.motors_on);
    }
    sleep_for_ns(5 * kNsPerMs);
  }
  ASSERT_GT(level_out_ns, 0) << "the level-out was seen";
  ASSERT_GT(locked_ns, 0) << "the motors were locked within 6 s";
  EXPECT_GE(level_out_ns, 500 * kNsPerMs);
  EXPECT_GE(locked_ns, 2000 * kNsPerMs);
  EXPECT_LT(level_out_ns, locked_ns);
  EXPECT_EQ(world->stats().crtp_queue_full, 0U);
}

// The log and param ports (docs/crtp.md §8): the firmware's TOCs, a parameter written, and a
// log block with the battery and the onboard estimate; under climb thrust the estimate rises and
// the battery sags.
TEST(LiveWorld, ServesLogAndParamWithTheBatteryAndTheEstimate) {
  auto world = start_world(test_options("logparam"));
  ASSERT_TRUE(world);
  auto link = open_link(*world);
  ASSERT_TRUE(link);
  drivers::radio::LogParamOptions o;
  o.request.timeout_ns = 2000 * kNsPerMs;
  auto params = drivers::radio::fetch_toc(*link, crtp::Port::kParam, nullptr, o);
  ASSERT_TRUE(params) << params.error().message;
  auto estimator = drivers::radio::find_param(params->toc, "stabilizer.estimator");
  ASSERT_TRUE(estimator);
  EXPECT_TRUE(drivers::radio::write_param(*link, *estimator, 2, o));
  auto logs = drivers::radio::fetch_toc(*link, crtp::Port::kLog, nullptr, o);
  ASSERT_TRUE(logs) << logs.error().message;
  const std::vector<std::string> names = {"pm.vbat", "pm.state", "stateEstimate.z",
                                          "supervisor.info"};
  auto block = drivers::radio::make_log_block(logs->toc, 3, names);
  ASSERT_TRUE(block) << block.error().message;
  ASSERT_TRUE(drivers::radio::create_log_block(*link, *block, o));
  ASSERT_TRUE(drivers::radio::start_log_block(*link, 3, 20, o));
  // Reads log packets for `for_ns` while streaming `thrust`; returns the last values.
  std::array<double, 4> last{};
  int packets = 0;
  const auto stream = [&](std::uint16_t thrust, std::int64_t for_ns) {
    const crtp::Packet sp = crtp::encode_legacy_setpoint({.thrust = thrust});
    for (const std::int64_t start = now_ns(); now_ns() - start < for_ns;) {
      (void)link->exchange(sp, now_ns());
      crtp::Packet p;
      while (link->receive(p, 2 * kNsPerMs)) {
        const auto data = crtp::decode_log_data(p);
        if (data && data->block == 3 && crtp::decode_log_values(*data, block->types, last)) {
          ++packets;
        }
      }
    }
  };
  stream(0, 300 * kNsPerMs);  // unlocks the thrust
  // A loaded machine may deliver fewer in that time: count packets, not time (at most 3 s more).
  for (int i = 0; i < 30 && packets <= 5; ++i) {
    stream(0, 100 * kNsPerMs);
  }
  const std::array<double, 4> rest = last;
  EXPECT_GT(packets, 5);
  EXPECT_NEAR(rest[0], 4.2, 0.05) << "a full battery at rest";
  EXPECT_EQ(rest[1], 0) << "pm.state: on battery";
  EXPECT_NEAR(rest[2], 0.0, 0.01) << "on the floor";
  auto vehicle = core::sim::Quadrotor::create({}, {});
  ASSERT_TRUE(vehicle);
  stream(static_cast<std::uint16_t>(vehicle->hover_command() * 1.15), 1200 * kNsPerMs);
  EXPECT_GT(last[2], 0.1) << "the onboard estimate climbed";
  EXPECT_LT(last[0], rest[0] - 0.1) << "the battery sags under thrust";
  EXPECT_NE(static_cast<unsigned>(last[3]) & (1u << 4), 0u) << "supervisor.info: is flying";
  EXPECT_TRUE(drivers::radio::stop_log_block(*link, 3, o));
  EXPECT_TRUE(drivers::radio::delete_log_block(*link, 3, o));
}

TEST(LiveWorld, StreamsTheRigidBodyOverNatNetAt120HzInMotivesYUpAxes) {
  auto world = start_world(test_options("natnet"));
  ASSERT_TRUE(world);
  nn::NatNetOptions o;
  ASSERT_TRUE(nn::apply_natnet_uri(world->mocap_uri(), o)) << world->mocap_uri();
  o.up_axis = nn::UpAxis::kYUp;  // as config/sim.toml says
  core::rt::LatestCell<core::MocapPose> cell;
  auto client = nn::NatNetClient::connect(o, cell);
  ASSERT_TRUE(client) << client.error().message;
  // Count frames over a window that starts once the first one arrived.
  for (std::int64_t t0 = now_ns();
       (*client)->stats().published.load() == 0 && now_ns() - t0 < 3 * kNsPerS;) {
    (*client)->poll(10 * kNsPerMs);
  }
  const std::uint64_t first = (*client)->stats().published.load();
  ASSERT_GT(first, 0U) << "no NatNet frame";
  const std::int64_t start = now_ns();
  while (now_ns() - start < kNsPerS) {
    (*client)->poll(10 * kNsPerMs);
  }
  const double seconds = static_cast<double>(now_ns() - start) / 1e9;
  const double rate_hz = static_cast<double>((*client)->stats().published.load() - first) / seconds;
  EXPECT_GT(rate_hz, 80.0);
  EXPECT_LT(rate_hz, 130.0);
  EXPECT_EQ((*client)->body_id(), 1) << "the model definitions name the body cf1";
  core::MocapPose pose;
  ASSERT_NE(cell.read(pose), 0U);
  const LiveWorld::Truth truth = world->truth();
  EXPECT_TRUE(pose.tracking_valid);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(pose.p_world_m[i], truth.position_m[i], 0.005) << "axis " << i;
  }
  // The identity attitude up to the noise and the start yaw: yaw from the quaternion.
  const double yaw = 2.0 * std::atan2(pose.q_world_body[2], pose.q_world_body[3]);
  EXPECT_NEAR(yaw, truth.yaw_rad, 0.02);
  EXPECT_GE(world->stats().natnet_connects, 1U);
  // Motive's stamps say when the sample was taken: at least the 8 ms latency before the frame
  // went out (plus up to a frame waiting for the next send; generous on a loaded machine).
  ASSERT_TRUE(pose.has_system_latency);
  EXPECT_GE(pose.system_latency_s, 0.0079F);
  EXPECT_LT(pose.system_latency_s, 0.060F);
  ASSERT_TRUE(pose.has_mid_exposure) << "the echo clock sync maps the stamp";
  EXPECT_GE(pose.t_receive_ns - pose.t_mid_exposure_ns, 7 * kNsPerMs);
  EXPECT_LT(pose.t_receive_ns - pose.t_mid_exposure_ns, 100 * kNsPerMs);
}

TEST(LiveWorld, ServesTheRenderedCameraAt30Hz) {
  auto world = start_world(test_options("camera"));
  ASSERT_TRUE(world);
  auto camera = drivers::camera::open_camera(world->camera_uri());
  ASSERT_TRUE(camera) << camera.error().message;
  auto started = (*camera)->start();
  ASSERT_TRUE(started) << started.error().message;
  EXPECT_EQ((*camera)->format().width_px, 720);
  EXPECT_EQ((*camera)->format().height_px, 480);
  int frames = 0;
  std::uint64_t last_sequence = 0;
  double mean_luma = 0.0;
  const std::int64_t start = now_ns();
  while (now_ns() - start < kNsPerS) {
    drivers::camera::FrameView v;
    if ((*camera)->next(v, 500 * kNsPerMs) != drivers::camera::Status::kFrame) {
      continue;
    }
    EXPECT_TRUE(frames == 0 || v.sequence > last_sequence);
    EXPECT_LT(std::llabs(v.received_t_ns - v.t_ns), 500 * kNsPerMs) << "stamped on CLOCK_MONOTONIC";
    last_sequence = v.sequence;
    double sum = 0.0;
    for (int y = 0; y < v.height_px; y += 8) {
      for (int x = 0; x < v.width_px; x += 8) {
        sum += v.luma[static_cast<std::size_t>(y) * static_cast<std::size_t>(v.stride_bytes) +
                      static_cast<std::size_t>(x)];
      }
    }
    const int samples = (v.height_px / 8) * (v.width_px / 8);
    mean_luma = sum / samples;
    (*camera)->release(v);
    ++frames;
  }
  // 30 Hz; a loaded machine may render fewer, never more.
  EXPECT_GE(frames, 10);
  EXPECT_LE(frames, 32);
  EXPECT_GT(mean_luma, 20.0) << "the floor, not a black frame";
  // (the counter goes up just after the send a frame may already have arrived by)
  EXPECT_GE(world->stats().camera_frames_sent + 1, static_cast<std::uint64_t>(frames));
  (*camera)->stop();
}

}  // namespace
}  // namespace fbpf::world
