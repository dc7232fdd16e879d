// fbpfd in this process (fbpf::daemon) and as its executable, on loopback, without the simulated
// world: the configuration check, devices that are not there yet, the socket's rules, tuning.
#include "daemon/fbpfd/daemon.hpp"

#include <array>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>

#include <grp.h>
#include <gtest/gtest.h>
#include <sys/types.h>
#include <sys/wait.h>

#include "drivers/mocap/natnet/natnet_server.hpp"
#include "tests/drivers/radio/udp_crazyflie.hpp"
#include "tests/integration/daemon/daemon_support.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;
namespace nn = drivers::mocap::natnet;

const std::string kFbpfd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpfd/fbpfd";

// Runs a command, returns its exit status and its output (stdout and stderr).
int run(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) {
    return -1;
  }
  std::array<char, 512> chunk{};
  while (std::fgets(chunk.data(), chunk.size(), pipe) != nullptr) {
    output += chunk.data();
  }
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(FbpfdCheckConfig, TheShippedConfigurationsAreValid) {
  std::string out;
  EXPECT_EQ(run(kFbpfd + " --check-config --config " FBPF_SOURCE_DIR "/config/fbpf.toml", out), 0)
      << out;
  EXPECT_NE(out.find("configuration valid"), std::string::npos) << out;
  const std::filesystem::path sim = std::filesystem::path(FBPF_SOURCE_DIR) / "config/sim.toml";
  if (std::filesystem::exists(sim)) {
    EXPECT_EQ(run(kFbpfd + " --check-config --config " + sim.string(), out), 0) << out;
  }
}

TEST(FbpfdCheckConfig, ABadFileExitsTwoNamingTheFileLineAndKey) {
  const SocketDir dir;
  const std::filesystem::path file = dir.path() / "bad.toml";
  std::ofstream(file) << "[fbpf]\nlambda = 0.45\n[radio]\nuri = \"radio://0/200/2M/E7E7E7E7E7\"\n";
  std::string out;
  EXPECT_EQ(run(kFbpfd + " --check-config --config " + file.string(), out), 2) << out;
  EXPECT_NE(out.find(file.string() + ":4"), std::string::npos) << out;
  EXPECT_NE(out.find("radio.uri"), std::string::npos) << out;

  std::ofstream(file) << "[daemon]\nsocket = \"/tmp/x.sock\"\nunknown_key = 1\n";
  EXPECT_EQ(run(kFbpfd + " --check-config --config " + file.string(), out), 2) << out;
  EXPECT_NE(out.find("unknown_key"), std::string::npos) << out;

  EXPECT_EQ(run(kFbpfd + " --check-config --config " + (dir.path() / "none.toml").string(), out), 2)
      << out;
  EXPECT_NE(out.find("none.toml"), std::string::npos) << out;
}

TEST(FbpfdCheckConfig, HelpTellsTheOptions) {
  std::string out;
  EXPECT_EQ(run(kFbpfd + " --help", out), 0);
  for (const char* option : {"--config", "--check-config", "--socket", "--verbose"}) {
    EXPECT_NE(out.find(option), std::string::npos) << option << "\n" << out;
  }
}

// A daemon whose devices are all absent at start: a dongle that is not plugged in, a Motive that
// does not answer, a camera socket that does not exist.
struct AbsentDevices {
  SocketDir dir;
  std::uint16_t natnet_port = free_udp_port();
  std::uint16_t data_port = free_udp_port();
  std::string mocap_uri =
      "natnet://127.0.0.1:" + std::to_string(natnet_port) +
      "?local=127.0.0.1&multicast=239.255.42.77&data_port=" + std::to_string(data_port);
  std::string camera_uri = "sim://" + (dir.path() / "camera.sock").string();

  std::string config(const std::string& radio_uri, const std::string& group) const {
    return "[radio]\nuri = \"" + radio_uri + "\"\ntoc_cache_dir = \"" +
           (dir.path() / "toc").string() + "\"\n[mocap]\nuri = \"" + mocap_uri +
           "\"\nserver_info_timeout_ms = 100\nserver_info_attempts = 1\n[camera]\nuri = \"" +
           camera_uri + "\"\n" + test_daemon_table(dir.path() / "fbpfd.sock", group);
  }
};

TEST(Fbpfd, StartsWithoutItsDevicesReportsEachWaitingWithItsUriAndOpensMocapWhenItAppears) {
  AbsentDevices a;
  InProcessDaemon d(a.config("radio://0/80/2M/E7E7E7E7E7", ""));
  ASSERT_TRUE(d.daemon);

  Client client(d.socket());
  ASSERT_TRUE(client.connected());
  json status;
  // Each device has been tried once (and keeps being tried with back-off).
  ASSERT_TRUE(wait_until(
      [&] {
        status = request(client, {{"id", 1}, {"cmd", "status"}});
        for (const char* kind : {"radio", "mocap", "camera"}) {
          const json dev = device(status, kind);
          if (!dev.is_object() || dev.value("open_attempts", 0) < 1) return false;
        }
        return true;
      },
      10.0))
      << status.dump(2);
  for (const auto& [kind, uri] :
       {std::pair<std::string, std::string>{"radio", "radio://0/80/2M/E7E7E7E7E7"},
        {"mocap", a.mocap_uri},
        {"camera", a.camera_uri}}) {
    const json dev = device(status, kind);
    EXPECT_EQ(dev.value("state", ""), "waiting") << kind;
    EXPECT_EQ(dev.value("uri", ""), uri) << kind;
    EXPECT_NE(dev.value("last_error", "").find(uri), std::string::npos) << dev.dump();
  }
  EXPECT_EQ(status.value("state", ""), "idle");
  EXPECT_EQ(
      status["rates"].value("control_hz", 0.0) > 0.0 || status["control"].value("cycles", 0) > 0,
      true);
  // Every thread says what it got; unprivileged or asked for nothing, none is realtime here.
  ASSERT_TRUE(status["threads"].is_array());
  EXPECT_GE(status["threads"].size(), 4U);

  // Motive starts streaming: the daemon connects and poses arrive.
  nn::NatNetServerOptions server_options;
  server_options.command_port = a.natnet_port;
  server_options.multicast_group = "239.255.42.77";
  server_options.data_port = a.data_port;
  auto server = nn::NatNetServer::open(server_options);
  ASSERT_TRUE(server) << server.error().message;
  std::stop_source serving;
  std::thread serve([&] {
    (void)nn::serve_frames(
        **server, {.rate_hz = 120.0},
        [](std::int32_t number, double, core::proto::natnet::FrameOfData& frame) {
          core::proto::natnet::RigidBody body;
          body.id = 1;
          body.position_m = core::proto::natnet::Vec3{0.5F, 0.0F, -1.5F};  // Y-up: (0.5, 1.5, 0)
          body.params = core::proto::natnet::kRigidBodyTrackingValid;
          frame.rigid_bodies.push_back(body);
          (void)number;
        },
        serving.get_token());
  });
  EXPECT_TRUE(wait_until(
      [&] {
        status = request(client, {{"id", 2}, {"cmd", "status"}});
        return device(status, "mocap").value("state", "") == "streaming" &&
               status["flight"].value("pose_valid", false);
      },
      10.0))
      << status.dump(2);
  EXPECT_NEAR(status["flight"]["position"][1].get<double>(), 1.5, 1e-3) << status.dump(2);
  serving.request_stop();
  serve.join();
}

// A Crazyflie that answers nothing when the link opens (switched on after the dongle was
// plugged in, or a simulator not started yet): the radio waits for it and says why, and once it
// answers, its log and param are set up (battery, parameters) and the setpoints flow.
TEST(Fbpfd, ACrazyflieThatDoesNotAnswerYetIsWaitedForAndSetUpWhenItDoes) {
  AbsentDevices a;
  tests::UdpCrazyflie crazyflie;
  crazyflie.set_silent(true);
  InProcessDaemon d(a.config(crazyflie.uri(), ""));
  ASSERT_TRUE(d.daemon);
  Client client(d.socket());
  ASSERT_TRUE(client.connected());
  std::uint64_t id = 0;
  json status;
  ASSERT_TRUE(wait_until(
      [&] {
        status = request(client, {{"id", ++id}, {"cmd", "status"}});
        return device(status, "radio").value("open_attempts", 0) >= 2;
      },
      15.0))
      << status.dump(2);
  const json radio = device(status, "radio");
  EXPECT_EQ(radio.value("state", ""), "waiting") << radio.dump();
  const std::string error = radio.value("last_error", "");
  EXPECT_NE(error.find(crazyflie.uri()), std::string::npos) << error;
  EXPECT_NE(error.find("the Crazyflie does not answer"), std::string::npos) << error;
  EXPECT_EQ(status["vehicle"].value("state", ""), "waiting") << status["vehicle"].dump();
  EXPECT_EQ(crazyflie.setpoints(), 0);

  crazyflie.set_silent(false);  // switched on
  EXPECT_TRUE(wait_until(
      [&] {
        status = request(client, {{"id", ++id}, {"cmd", "status"}});
        return device(status, "radio").value("state", "") == "streaming" &&
               status["vehicle"].value("state", "") == "ok";
      },
      15.0))
      << status.dump(2);
  EXPECT_EQ(status["vehicle"]["params_set"].size(), 3U) << status["vehicle"].dump();
  EXPECT_TRUE(wait_until([&] { return crazyflie.setpoints() > 20; }, 10.0));
}

TEST(Fbpfd, FlightCommandsAreAnsweredByTheStateTableAndStopAlwaysGoesThrough) {
  AbsentDevices a;
  tests::UdpCrazyflie crazyflie;
  InProcessDaemon d(a.config(crazyflie.uri(), ""));
  ASSERT_TRUE(d.daemon);
  Client client(d.socket());
  ASSERT_TRUE(client.connected());

  // Setpoints stream over the link from the start (zero thrust while idle).
  EXPECT_TRUE(wait_until([&] { return crazyflie.setpoints() > 20; }, 10.0));
  // No pose: take-off is refused with the state table's reason.
  json reply = request(client, {{"id", 1}, {"cmd", "takeoff"}});
  EXPECT_FALSE(reply.value("ok", true)) << reply.dump();
  EXPECT_EQ(reply["error"].value("code", ""), "rejected") << reply.dump();
  EXPECT_NE(reply["error"].value("message", "").find("no fresh pose"), std::string::npos)
      << reply.dump();
  reply = request(client, {{"id", 2}, {"cmd", "goto"}, {"x", 1.0}, {"y", 1.0}});
  EXPECT_EQ(reply["error"].value("code", ""), "rejected") << reply.dump();
  // Stop is taken in any state: motors off (RPYT thrust 0 in RPYT mode).
  reply = request(client, {{"id", 3}, {"cmd", "stop"}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_EQ(reply.value("state", ""), "emergency") << reply.dump();
  EXPECT_EQ(crazyflie.stops(), 0);

  d.stop();
  // The last thing the vehicle got was the stop setpoint, sent once at exit.
  EXPECT_GE(crazyflie.stops(), 1);
  const std::string log = crazyflie.commander_log();
  ASSERT_FALSE(log.empty());
  EXPECT_EQ(log.back(), 'X') << log;
}

TEST(Fbpfd, GetAndSetTheInFlightParametersWithTheConfigurationsChecks) {
  AbsentDevices a;
  InProcessDaemon d(a.config("udp://127.0.0.1:9", ""));
  ASSERT_TRUE(d.daemon);
  Client client(d.socket());

  json reply = request(client, {{"id", 1}, {"cmd", "get"}});
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_DOUBLE_EQ(reply["values"].value("fbpf.lambda", 0.0), 0.45);
  EXPECT_TRUE(reply["values"].contains("control.goal.cruise_speed_mps"));

  reply = request(client, {{"id", 2}, {"cmd", "set"}, {"key", "fbpf.lambda"}, {"value", 0.6}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  reply = request(client, {{"id", 3}, {"cmd", "get"}, {"key", "fbpf.lambda"}});
  EXPECT_DOUBLE_EQ(reply.value("value", 0.0), 0.6) << reply.dump();

  reply = request(client, {{"id", 4}, {"cmd", "set"}, {"key", "fbpf.lambda"}, {"value", 1.5}});
  EXPECT_EQ(reply["error"].value("code", ""), "bad_argument") << reply.dump();
  EXPECT_NE(reply["error"].value("message", "").find("lambda"), std::string::npos) << reply.dump();
  reply =
      request(client, {{"id", 5}, {"cmd", "set"}, {"key", "fbpf.theta_cs_deg"}, {"value", true}});
  EXPECT_EQ(reply["error"].value("code", ""), "bad_argument") << reply.dump();
  reply = request(client, {{"id", 6}, {"cmd", "set"}, {"key", "radio.uri"}, {"value", "x"}});
  EXPECT_EQ(reply["error"].value("code", ""), "unknown_key") << reply.dump();
  reply = request(client, {{"id", 7}, {"cmd", "get"}, {"key", "nope"}});
  EXPECT_EQ(reply["error"].value("code", ""), "unknown_key") << reply.dump();
  reply = request(client, {{"id", 8}, {"cmd", "version"}});
  EXPECT_EQ(reply.value("name", ""), "fbpfd") << reply.dump();
  // The refused values changed nothing.
  reply = request(client, {{"id", 9}, {"cmd", "get"}, {"key", "fbpf.lambda"}});
  EXPECT_DOUBLE_EQ(reply.value("value", 0.0), 0.6) << reply.dump();
}

// A peer outside the group may read but not command: the test forks a child that drops to nobody
// (which needs root; the daemon's own user may always command, so without root there is no
// outsider to make).
TEST(Fbpfd, TheSocketRefusesAMutatingCommandFromAPeerOutsideTheGroup) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to fork a peer of another user";
  AbsentDevices a;
  InProcessDaemon d(a.config("udp://127.0.0.1:9", ""));
  ASSERT_TRUE(d.daemon);
  const std::filesystem::path socket = d.socket();

  // The child's verdict: 0 refused as forbidden and status still readable, 1 otherwise.
  auto outsider = [&socket]() -> int {
    Client c(socket);
    if (!c.connected()) return 1;
    c.send(R"({"id":1,"cmd":"takeoff"})"
           "\n");
    auto line = c.line(5000);
    if (!line || line->find("\"forbidden\"") == std::string::npos) return 1;
    c.send(R"({"id":2,"cmd":"status"})"
           "\n");
    line = c.line(5000);
    return line && line->find("\"ok\":true") != std::string::npos ? 0 : 1;
  };
  {
    // The socket is 0660: let the outsider open it (its group decides mutation, not the mode).
    std::filesystem::permissions(socket, std::filesystem::perms::all);
    std::filesystem::permissions(a.dir.path(), std::filesystem::perms::all);
    const pid_t child = ::fork();
    if (child == 0) {
      if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) {
        ::_exit(2);
      }
      ::_exit(outsider());
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
}

}  // namespace
}  // namespace fbpf::test
