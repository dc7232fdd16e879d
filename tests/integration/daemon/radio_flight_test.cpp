// fbpfd on the libusb path: a radio:// link through the fake Crazyradio under umockdev
// (tests/drivers/radio/fake_crazyradio.hpp), bridged to the live world's CRTP port, so the real
// RadioLink, libusb and the usbdevfs ioctls carry every setpoint and external pose, and the world's
// firmware model flies what arrives.
#include <algorithm>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "daemon/fbpfd/daemon.hpp"
#include "daemon/world/live_world.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/integration/daemon/daemon_support.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;
namespace crtp = core::proto::crtp;
const std::filesystem::path kSource(FBPF_SOURCE_DIR);

std::uint16_t port_of(const std::string& uri) {
  return static_cast<std::uint16_t>(std::stoi(uri.substr(uri.rfind(':') + 1)));
}

// The live world, the fake Crazyradio bridged to its CRTP port, and fbpfd flying through the
// fake (radio://0/80/2M/E7E7E7E7E7), hovering at 0.4 m once SetUp() returns.
struct FbpfdRadio : ::testing::Test {
  SocketDir dir;
  std::unique_ptr<world::LiveWorld> world;
  std::unique_ptr<tests::FakeCrazyradio> fake;
  std::unique_ptr<InProcessDaemon> daemon;
  std::unique_ptr<Client> client;
  std::uint64_t id = 0;

  json status() { return request(*client, {{"id", ++id}, {"cmd", "status"}}); }
  json command(json req) {
    req["id"] = ++id;
    return request(*client, req);
  }

  void SetUp() override {
    if (!tests::FakeCrazyradio::available()) {
      GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
    }
    world::LiveWorldOptions o;
    o.arena = kSource / "config/arenas/paper.toml";
    o.calibration = kSource / "config/calibration/sim_fisheye_120.yaml";
    o.crtp_port = 0;
    o.natnet_command_port = 0;
    o.natnet_data_port = free_udp_port();
    o.camera_socket = dir.path() / "camera.sock";
    auto started = world::LiveWorld::start(o);
    ASSERT_TRUE(started) << started.error().message;
    world = std::move(*started);
    fake = std::make_unique<tests::FakeCrazyradio>(
        tests::FakeRadioOptions{.bridge_udp_port = port_of(world->radio_uri())});
    const std::string config =
        "[radio]\nuri = \"radio://0/80/2M/E7E7E7E7E7\"\ntoc_cache_dir = \"" +
        (dir.path() / "toc").string() + "\"\n[mocap]\nuri = \"" + world->mocap_uri() +
        "\"\nup_axis = \"y\"\n[camera]\nuri = \"" + world->camera_uri() +
        "\"\n[vision]\ncalibration = \"" + o.calibration.string() +
        "\"\n[control.geofence]\nx_min_m = -0.3\ny_min_m = -0.3\nx_max_m = 4.3\ny_max_m = 3.3\n" +
        test_daemon_table(dir.path() / "fbpfd.sock", "");
    daemon = std::make_unique<InProcessDaemon>(config);
    ASSERT_TRUE(daemon->daemon);
    client = std::make_unique<Client>(daemon->socket());
    ASSERT_TRUE(wait_until(
        [&] {
          const json s = status();
          return s["flight"].value("pose_valid", false) &&
                 device(s, "radio").value("state", "") == "streaming";
        },
        30.0))
        << status().dump(2);
    const json reply = command({{"cmd", "takeoff"}, {"height", 0.4}});
    ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
    ASSERT_TRUE(wait_until([&] { return status().value("state", "") == "hovering"; }, 30.0))
        << status().dump(2);
  }
  void TearDown() override {
    client.reset();
    daemon.reset();
    fake.reset();
    world.reset();
  }
};

TEST_F(FbpfdRadio, ThroughTheFakeCrazyradioTheSetpointsArriveAt100HzWithTheFirmwaresBytes) {
  const world::LiveWorld& w = *world;
  const std::int64_t from_ns = w.truth().t_ns;
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const std::int64_t to_ns = w.truth().t_ns;
  // The vehicle hovers on what crossed the fake dongle: the sign path and the bytes hold.
  EXPECT_NEAR(w.truth().position_m.z(), 0.4, 0.05);

  // Over the hover: legacy RPYT setpoints at 100 Hz (port 3 ch 0, 14 bytes), each new one sent
  // once (safelink resends and null packets aside), thrust in the flying range.
  std::vector<std::int64_t> setpoint_ns;
  for (const tests::AirFrame& f : fake->air_log()) {
    if (f.t_ns < from_ns || f.t_ns > to_ns || f.bytes.size() != 15 || (f.bytes[0] & 0xF3) != 0x30) {
      continue;
    }
    setpoint_ns.push_back(f.t_ns);
  }
  ASSERT_GE(setpoint_ns.size(), 150U) << "2 s of hover at 100 Hz";
  const double span_s =
      static_cast<double>(setpoint_ns.back() - setpoint_ns.front()) / core::kNsPerS;
  const double rate_hz = static_cast<double>(setpoint_ns.size() - 1) / span_s;
  EXPECT_GT(rate_hz, 85.0);
  EXPECT_LT(rate_hz, 115.0);
  int legacy = 0;
  int poses = 0;
  for (const crtp::Packet& p : fake->accepted()) {
    if (const auto sp = crtp::decode_legacy_setpoint(p)) {
      ++legacy;
      EXPECT_LE(sp->thrust, 60000);
      EXPECT_LE(std::abs(sp->roll_right_down_deg), 20.0F);
      EXPECT_LE(std::abs(sp->pitch_nose_down_deg), 20.0F);
    }
    poses += p.port() == crtp::Port::kLocalization ? 1 : 0;
  }
  EXPECT_GT(legacy, 200);
  EXPECT_GT(poses, 100);  // the mocap pose as external pose, on the same link
  // The world's firmware read them all as the Crazyflie does: nothing malformed.
  EXPECT_EQ(w.truth().link.malformed, 0U);
  EXPECT_GT(w.truth().link.rpyt, 200U);
  EXPECT_GT(w.truth().link.external_pose, 100U);
  std::cout << "through the fake Crazyradio: " << setpoint_ns.size() << " setpoints in " << span_s
            << " s (" << rate_hz << " Hz)\n";

  const json reply = command({{"cmd", "land"}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_TRUE(wait_until([&] { return status().value("state", "") == "idle"; }, 30.0));
}

// The lost-link failsafe, live on the libusb path: in the air, the vehicle moves to another
// channel (nothing is acked any more, as with a vehicle out of range); after [control.failsafe]
// link_lost_ms fbpfd goes to a landing (sub-state link_lost_landing), and when the vehicle is
// back the link carries that landing down to the floor, not the mission.
TEST_F(FbpfdRadio, ALostLinkLandsWhenItComesBack) {
  const world::LiveWorld& w = *world;
  fake->set_vehicle({.channel = 81});  // out of reach: no ack
  json s;
  bool lost = false;
  EXPECT_TRUE(wait_until(
      [&] {
        s = status();
        for (const auto& f : s.value("failsafes", json::array())) {
          lost = lost || f == "link_lost";
        }
        return lost && s.value("sub_state", "") == "link_lost_landing";
      },
      10.0))
      << s.dump(2);
  EXPECT_FALSE(s["link"]["silent_ms"].is_null());
  fake->set_vehicle({});  // back
  EXPECT_TRUE(wait_until([&] { return status().value("state", "") == "idle"; }, 30.0))
      << status().dump(2);
  EXPECT_TRUE(wait_until([&] { return w.truth().position_m.z() < 0.05; }, 5.0))
      << w.truth().position_m.z();
  EXPECT_TRUE(wait_until([&] { return !w.truth().motors_on; }, 5.0));
  // Once the link delivers again the failsafe clears (the landing stood).
  EXPECT_TRUE(wait_until(
      [&] {
        for (const auto& f : status().value("failsafes", json::array())) {
          if (f == "link_lost") return false;
        }
        return true;
      },
      5.0));
}

}  // namespace
}  // namespace fbpf::test
