// fbpfd flies the live simulated world (daemon/world/live_world.hpp) over the real protocols on
// loopback: CRTP over UDP, NatNet multicast pinned to lo, the sim:// camera. The daemon runs in
// this process (fbpf::daemon) or as its executable (SIGTERM). Bounds on time are generous: the
// machine is shared; what is asserted is the outcome (reached, localized, landed, motors off).
#include <cmath>
#include <csignal>
#include <fstream>
#include <iterator>
#include <memory>
#include <thread>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "daemon/fbpfd/daemon.hpp"
#include "daemon/world/live_world.hpp"
#include "tests/integration/daemon/daemon_support.hpp"
#include "tests/integration/daemon/flight_support.hpp"
#include "tests/support/sanitizers.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's noexcept destructor may reach a throw
// (its non-recursive destroy() grows a std::vector); Mission's implicit members inherit that.
struct Mission {
  json navigation;
  bool vision_lost_seen = false;
  double time_s = 0.0;
};

// goto the goal and wait until navigation ends; watches the failsafes on the way.
Mission fly_to_goal(Client& c, const world::LiveWorld& w, double timeout_s) {
  Mission m;
  const Eigen::Vector2d goal = w.layout().goal_m;
  const json reply = command(
      c, {{"cmd", "goto"}, {"x", goal.x()}, {"y", goal.y()}, {"z", w.layout().flight_height_m}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  wait_until(
      [&] {
        const json s = status(c);
        for (const auto& f : s.value("failsafes", json::array())) {
          m.vision_lost_seen = m.vision_lost_seen || f == "vision_lost";
        }
        m.navigation = s["navigation"];
        return m.navigation.is_object() && !m.navigation.value("active", true);
      },
      timeout_s);
  if (m.navigation.is_object()) m.time_s = m.navigation.value("time_s", 0.0);
  return m;
}

struct LiveFlight : LiveDaemon {
  void SetUp() override { start(); }
};

// The experiment's criterion, flown live: the goal reached, localization kept. Under TSan the
// whole mission is flown too (every thread, every cell and ring), but the vision runs several
// times slower than real time there, so only the flight's end is checked, not its quality.
TEST_F(LiveFlight, ThePaperArenaMissionReachesTheGoalWithLocalizationKept) {
  take_off(*client, *world);
  const Mission m = fly_to_goal(*client, *world, FBPF_THREAD_SANITIZER ? 240.0 : 120.0);
  ASSERT_TRUE(m.navigation.is_object()) << status(*client).dump(2);
  if (FBPF_THREAD_SANITIZER) {
    EXPECT_FALSE(m.navigation.value("active", true)) << m.navigation.dump(2);
    std::cout << "paper mission under TSan: " << m.navigation.dump() << "\n";
    land(*client, *world);
    return;
  }
  EXPECT_NEAR(m.navigation["goal"][0].get<double>(), world->layout().goal_m.x(), 1e-9);
  EXPECT_TRUE(m.navigation.value("reached", false)) << m.navigation.dump(2);
  EXPECT_TRUE(m.navigation.value("localized", false)) << m.navigation.dump(2);
  const Eigen::Vector2d xy = world->truth().position_m.head<2>();
  EXPECT_LE((xy - world->layout().goal_m).norm(), world->layout().goal_radius_m + 0.05);
  std::cout << "paper mission: " << m.navigation.dump() << "\n";
  land(*client, *world);
}

// λ = 1 (the straight mode) flies over the plain floor: the status says vision lost.
TEST_F(LiveFlight, StraightModeLosesLocalizationAndTheStatusSaysVisionLost) {
  if (FBPF_THREAD_SANITIZER) GTEST_SKIP() << "real-time vision rates: not under TSan";
  const json set = command(*client, {{"cmd", "set"}, {"key", "fbpf.lambda"}, {"value", 1.0}});
  ASSERT_TRUE(set.value("ok", false)) << set.dump();
  take_off(*client, *world);
  const Mission m = fly_to_goal(*client, *world, 120.0);
  ASSERT_TRUE(m.navigation.is_object());
  EXPECT_FALSE(m.navigation.value("localized", true)) << m.navigation.dump(2);
  EXPECT_TRUE(m.vision_lost_seen);
  std::cout << "straight mission: " << m.navigation.dump() << "\n";
  land(*client, *world);
}

// A short flight every build runs (TSan included): take-off, a hop, `stop` in the air.
TEST_F(LiveFlight, StopMidFlightCutsTheMotorsAndTheyStayOff) {
  take_off(*client, *world);
  // The request goes out; the world's truth is sampled (it steps at 1 kHz) until the motors stop.
  ASSERT_TRUE(client->send(R"({"id":77,"cmd":"stop"})"
                           "\n"));
  std::int64_t off_ns = 0;
  for (int i = 0; i < 20000 && off_ns == 0; ++i) {
    const world::LiveWorld::Truth t = world->truth();
    off_ns = t.motors_on ? 0 : t.t_ns;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  const json accepted = json::parse(client->line(5000).value_or("{}"), nullptr, false);
  ASSERT_NE(off_ns, 0) << "the motors never stopped";
  ASSERT_TRUE(accepted.value("ok", false)) << accepted.dump();
  EXPECT_EQ(accepted.value("state", ""), "emergency");
  // The setpoint of the step that took the stop is the motors-off one: from that step to the
  // firmware model's motors off is the link's delivery, well inside one control period on an idle
  // machine (printed); the bound here is only the shared machine's, generously.
  {
    const double step_s = accepted.value("t_s", 0.0);
    const double after_ms = (static_cast<double>(off_ns) / 1e9 - step_s) * 1e3;
    std::cout << "stop: motors off " << after_ms << " ms after the control step that took it\n";
    EXPECT_LT(after_ms, 100.0);
  }
  const double z0 = world->truth().position_m.z();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(world->truth().motors_on);
  EXPECT_LT(world->truth().position_m.z(), z0);  // falling, motors off
  EXPECT_EQ(status(*client).value("state", ""), "emergency");
}

// A world whose ports are chosen before it starts, so that a daemon can be configured for it
// (and started) while no world is there yet.
struct FixedPorts {
  world::LiveWorldOptions options;
  std::string mocap_uri;

  explicit FixedPorts(const SocketDir& dir) : options(world_options(dir)) {
    options.crtp_port = free_udp_port();
    options.natnet_command_port = free_udp_port();
    mocap_uri = "natnet://127.0.0.1:" + std::to_string(options.natnet_command_port) +
                "?local=127.0.0.1&data_port=" + std::to_string(options.natnet_data_port);
  }
  [[nodiscard]] std::string config(const SocketDir& dir) const {
    return flight_config("udp://127.0.0.1:" + std::to_string(options.crtp_port), mocap_uri,
                         "sim://" + options.camera_socket.string(), dir);
  }
};

// A service starts before Motive streams: the daemon waits, then flies once poses arrive.
TEST(LiveFlightStartup, StartedWithNoMocapServerItWaitsThenFliesWhenOneAppears) {
  SocketDir dir;
  const FixedPorts fixed(dir);
  const world::LiveWorldOptions& o = fixed.options;
  const std::string& mocap = fixed.mocap_uri;
  InProcessDaemon d(fixed.config(dir));
  ASSERT_TRUE(d.daemon);
  Client client(d.daemon->socket_path());
  ASSERT_TRUE(wait_until(
      [&] { return device(status(client), "mocap").value("open_attempts", 0) >= 1; }, 15.0));
  json s = status(client);
  EXPECT_EQ(device(s, "mocap").value("state", ""), "waiting") << s.dump(2);
  EXPECT_NE(device(s, "mocap").value("last_error", "").find(mocap), std::string::npos);
  const json refused = command(client, {{"cmd", "takeoff"}});
  EXPECT_EQ(refused["error"].value("code", ""), "rejected") << refused.dump();

  auto started = world::LiveWorld::start(o);
  ASSERT_TRUE(started) << started.error().message;
  world::LiveWorld& w = **started;
  ASSERT_TRUE(wait_until(
      [&] {
        s = status(client);
        return device(s, "mocap").value("state", "") == "streaming" &&
               s["flight"].value("pose_valid", false);
      },
      20.0))
      << s.dump(2);
  take_off(client, w);
  land(client, w);
}

// The devices go away in the air (the whole world stops: no pose, no frames, no link) and come
// back: the pose failsafe starts the controlled descent, vision is lost, and when a world is there
// again the daemon's camera reconnects and the poses flow, with no restart.
TEST(LiveFlightStartup, DevicesLostInTheAirTriggerTheFailsafesAndAreReopened) {
  SocketDir dir;
  const FixedPorts fixed(dir);
  const world::LiveWorldOptions& o = fixed.options;
  auto first = world::LiveWorld::start(o);
  ASSERT_TRUE(first) << first.error().message;
  InProcessDaemon d(fixed.config(dir));
  ASSERT_TRUE(d.daemon);
  Client client(d.socket());
  ASSERT_TRUE(wait_until(
      [&] {
        const json s = status(client);
        return s["flight"].value("pose_valid", false) &&
               device(s, "camera").value("state", "") == "streaming";
      },
      30.0));
  take_off(client, **first);

  first->reset();  // every device gone at once, in the air
  json s;
  bool descent = false;
  bool vision_lost = false;
  EXPECT_TRUE(wait_until(
      [&] {
        s = status(client);
        descent = descent || s.value("sub_state", "") == "blind_descent";
        for (const auto& f : s.value("failsafes", json::array())) {
          vision_lost = vision_lost || f == "vision_lost";
        }
        return descent && vision_lost;
      },
      10.0))
      << s.dump(2);
  EXPECT_TRUE(wait_until([&] { return status(client).value("state", "") == "idle"; }, 20.0))
      << status(client).dump(2);  // the blind descent ends with the motors off

  auto second = world::LiveWorld::start(o);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_TRUE(wait_until(
      [&] {
        s = status(client);
        const json camera = device(s, "camera");
        return s["flight"].value("pose_valid", false) && camera.value("state", "") == "streaming" &&
               camera.value("reopens", 0) >= 1;
      },
      30.0))
      << s.dump(2);
  take_off(client, **second);  // and it flies again
  land(client, **second);
}

// The battery failsafe, live: a small, part-charged simulated battery drains under hover
// thrust until the firmware's pm.state says low power; the daemon lands (sub-state
// battery_landing), and at rest, below the configured take-off voltage, refuses a take-off and
// says why. Status shows the battery and the onboard estimate against mocap all along.
TEST(LiveFlightBattery, LowBatteryLandsAndTakeOffIsRefusedBelowTheVoltage) {
  SocketDir dir;
  world::LiveWorldOptions o = world_options(dir);
  // ~3.73 V at rest (above the 3.7 V below), ~3.3 V at hover: low power after some seconds of
  // hover, ~3.65 V at rest after it.
  o.battery_capacity_mah = 60.0;
  o.battery_charge = 0.3;
  auto started = world::LiveWorld::start(o);
  ASSERT_TRUE(started) << started.error().message;
  world::LiveWorld& w = **started;
  InProcessDaemon d(flight_config(w.radio_uri(), w.mocap_uri(), w.camera_uri(), dir) +
                    "[control.failsafe]\nmin_takeoff_voltage_v = 3.7\n");
  ASSERT_TRUE(d.daemon);
  Client client(d.socket());
  json s;
  ASSERT_TRUE(wait_until(
      [&] {
        s = status(client);
        return s["flight"].value("pose_valid", false) && s["flight"]["battery"].is_object() &&
               s["flight"]["estimate_error"].is_object();
      },
      30.0))
      << s.dump(2);
  EXPECT_EQ(s["vehicle"].value("state", ""), "ok") << s["vehicle"].dump(2);
  EXPECT_GT(s["flight"]["battery"].value("v", 0.0), 3.7);
  EXPECT_EQ(s["flight"]["battery"].value("state", ""), "battery");
  // The simulated estimator is the truth; mocap is the truth plus its noise and latency.
  EXPECT_LT(s["flight"]["estimate_error"].value("position_m", 1.0), 0.05) << s["flight"].dump(2);
  const json params = s["vehicle"]["params_set"];
  EXPECT_EQ(params.size(), 3U) << s["vehicle"].dump(2);

  take_off(client, w);
  bool raised = false;
  bool battery_landing = false;
  EXPECT_TRUE(wait_until(
      [&] {
        s = status(client);
        for (const auto& f : s.value("failsafes", json::array())) {
          raised = raised || f == "battery_low";
        }
        battery_landing = battery_landing || s.value("sub_state", "") == "battery_landing";
        return battery_landing && raised;
      },
      90.0))
      << s.dump(2);
  EXPECT_TRUE(wait_state(client, "idle", 30.0)) << status(client).dump(2);
  EXPECT_TRUE(wait_until([&] { return w.truth().position_m.z() < 0.05; }, 3.0));
  EXPECT_TRUE(wait_until([&] { return !w.truth().motors_on; }, 2.0));

  // At rest the cell recovers above pm.lowVoltage but stays below 3.7 V: refused, with the reason.
  ASSERT_TRUE(wait_until(
      [&] {
        s = status(client);
        for (const auto& f : s.value("failsafes", json::array())) {
          if (f == "battery_low") return false;  // (vision_lost may stand on the ground)
        }
        return s["flight"]["battery"].value("v", 9.0) < 3.7;
      },
      10.0))
      << s.dump(2);
  const json refused = command(client, {{"cmd", "takeoff"}, {"height", 0.5}});
  EXPECT_FALSE(refused.value("ok", true)) << refused.dump();
  EXPECT_NE(refused.dump().find("battery below the take-off voltage"), std::string::npos)
      << refused.dump();
  EXPECT_EQ(status(client).value("state", ""), "idle");
}

// SIGTERM in the air: fbpfd lands, stops the motors, exits 0.
TEST(LiveFlightSignals, SigtermMidFlightLandsThenExitsZero) {
  DaemonProcess p;
  ASSERT_NO_FATAL_FAILURE(p.start_hovering());
  ASSERT_EQ(::kill(p.pid, SIGTERM), 0);
  EXPECT_EQ(p.wait_exit(60.0), 0);
  EXPECT_LT(p.world->truth().position_m.z(), 0.06);  // it landed before it stopped the motors
  EXPECT_FALSE(p.world->truth().motors_on);
  EXPECT_GE(p.world->truth().link.stop, 1U);  // the stop setpoint went out last
}

// A second signal during the landing stops the motors at once, still in the air, and exits 0.
TEST(LiveFlightSignals, ASecondSignalStopsTheMotorsAtOnce) {
  DaemonProcess p;
  ASSERT_NO_FATAL_FAILURE(p.start_hovering());
  ASSERT_EQ(::kill(p.pid, SIGTERM), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(::kill(p.pid, SIGINT), 0);
  EXPECT_EQ(p.wait_exit(20.0), 0);
  const world::LiveWorld::Truth t = p.world->truth();
  EXPECT_FALSE(t.motors_on);
  EXPECT_GE(t.link.stop, 1U);
  // fbpfd says it cut the landing short (the landing from 0.4 m at 0.2 m/s takes 2 s).
  std::ifstream in(p.dir.path() / "fbpfd.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("second signal before touchdown"), std::string::npos) << log;
}

}  // namespace
}  // namespace fbpf::test
