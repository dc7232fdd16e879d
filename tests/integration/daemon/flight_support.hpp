// What the flight tests share (flight_test.cpp, multi_flight_test.cpp): the live world's options
// on loopback, fbpfd's configuration for its URIs, and the requests a flight is made of.
#pragma once

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "daemon/world/live_world.hpp"
#include "tests/integration/daemon/daemon_support.hpp"

namespace fbpf::test {

inline const std::filesystem::path kSource(FBPF_SOURCE_DIR);
inline const std::string kCalibration =
    (kSource / "config/calibration/sim_fisheye_120.yaml").string();

inline world::LiveWorldOptions world_options(const SocketDir& dir) {
  world::LiveWorldOptions o;
  o.arena = kSource / "config/arenas/paper.toml";
  o.calibration = kCalibration;
  o.crtp_port = 0;
  o.natnet_command_port = 0;
  o.natnet_data_port = free_udp_port();
  o.camera_socket = dir.path() / "camera.sock";
  return o;
}

// fbpfd's configuration for the world's URIs: the paper's settings (world::paper_setup's fence
// around the 4 m × 3 m arena), RPYT, the world's camera; its command socket DIR/`socket`.
inline std::string flight_config(const std::string& radio, const std::string& mocap,
                                 const std::string& camera, const SocketDir& dir,
                                 const std::string& socket = "fbpfd.sock") {
  return "[radio]\nuri = \"" + radio + "\"\ntoc_cache_dir = \"" + (dir.path() / "toc").string() +
         "\"\n[mocap]\nuri = \"" + mocap + "\"\nup_axis = \"y\"\n[camera]\nuri = \"" + camera +
         "\"\n[vision]\ncalibration = \"" + kCalibration +
         "\"\n[control]\noutput_mode = \"rpyt\"\n[control.geofence]\nx_min_m = -0.3\n"
         "y_min_m = -0.3\nx_max_m = 4.3\ny_max_m = 3.3\n" +
         test_daemon_table(dir.path() / socket, "");
}

inline nlohmann::json status(Client& c) {
  static std::uint64_t id = 1000;
  return request(c, {{"id", ++id}, {"cmd", "status"}});
}

inline bool wait_state(Client& c, const std::string& state, double timeout_s) {
  return wait_until([&] { return status(c).value("state", "") == state; }, timeout_s);
}

inline nlohmann::json command(Client& c, nlohmann::json req) {
  static std::uint64_t id = 1;
  req["id"] = ++id;
  return request(c, req);
}

// Take-off to the arena's flight height and wait for the hover.
inline void take_off(Client& c, const world::LiveWorld& w) {
  const nlohmann::json reply =
      command(c, {{"cmd", "takeoff"}, {"height", w.layout().flight_height_m}});
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  ASSERT_TRUE(wait_state(c, "hovering", 30.0)) << status(c).dump(2);
}

// Land and wait for vehicle k on the floor with its motors off.
inline void land(Client& c, const world::LiveWorld& w, int k = 0) {
  const nlohmann::json reply = command(c, {{"cmd", "land"}});
  EXPECT_TRUE(reply.value("ok", false)) << reply.dump();
  EXPECT_TRUE(wait_state(c, "idle", 30.0)) << status(c).dump(2);
  // Touchdown is judged on the (delayed) mocap pose: the truth settles on the floor at once after.
  EXPECT_TRUE(wait_until([&] { return w.truth(k).position_m.z() < 0.05; }, 3.0))
      << w.truth(k).position_m.z();
  EXPECT_TRUE(wait_until([&] { return !w.truth(k).motors_on; }, 2.0));
}

inline const std::string kFbpfd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpfd/fbpfd";

// fbpfd as its executable, flying the live world in the air: the test sends it signals.
struct DaemonProcess {
  SocketDir dir;
  std::unique_ptr<world::LiveWorld> world;
  pid_t pid = -1;

  // `edit` may change the configuration text (add a key).
  void start_hovering(const std::function<std::string(std::string)>& edit = {}) {
    auto started = world::LiveWorld::start(world_options(dir));
    ASSERT_TRUE(started) << started.error().message;
    world = std::move(*started);
    const std::filesystem::path config = dir.path() / "fbpfd.toml";
    const std::string text =
        flight_config(world->radio_uri(), world->mocap_uri(), world->camera_uri(), dir);
    std::ofstream(config) << (edit ? edit(text) : text);
    const std::string log = (dir.path() / "fbpfd.log").string();
    pid = ::fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::execl(kFbpfd.c_str(), kFbpfd.c_str(), "--config", config.c_str(), nullptr);
      ::_exit(127);
    }
    ASSERT_GT(pid, 0);
    const std::filesystem::path socket = dir.path() / "fbpfd.sock";
    ASSERT_TRUE(wait_until([&] { return Client(socket).connected(); }, 15.0));
    Client client(socket);
    ASSERT_TRUE(
        wait_until([&] { return status(client)["flight"].value("pose_valid", false); }, 20.0));
    take_off(client, *world);
    ASSERT_GT(world->truth().position_m.z(), 0.2);
  }
  // The exit status, or -1 when it did not exit in time (then it is killed).
  int wait_exit(double timeout_s) {
    int wstatus = 0;
    if (!wait_until([&] { return ::waitpid(pid, &wstatus, WNOHANG) == pid; }, timeout_s)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &wstatus, 0);
      pid = -1;
      return -1;
    }
    pid = -1;
    return WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  }
  ~DaemonProcess() {
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
};

// The flight fixtures' base: a live world and an in-process fbpfd flying it, its client
// connected and every device streaming (the link, the pose, the camera) once start() returns;
// `extra` is appended to the daemon's configuration.
struct LiveDaemon : ::testing::Test {
  SocketDir dir;
  std::unique_ptr<world::LiveWorld> world;
  std::unique_ptr<InProcessDaemon> daemon;
  std::unique_ptr<Client> client;

  void start(const std::string& extra = "") {
    auto started = world::LiveWorld::start(world_options(dir));
    ASSERT_TRUE(started) << started.error().message;
    world = std::move(*started);
    daemon = std::make_unique<InProcessDaemon>(
        flight_config(world->radio_uri(), world->mocap_uri(), world->camera_uri(), dir) + extra);
    ASSERT_TRUE(daemon->daemon);
    client = std::make_unique<Client>(daemon->daemon->socket_path());
    ASSERT_TRUE(client->connected());
    ASSERT_TRUE(wait_until(
        [&] {
          const nlohmann::json s = status(*client);
          return s["flight"].value("pose_valid", false) &&
                 device(s, "camera").value("state", "") == "streaming" &&
                 s["vision"].value("frames", 0) > 5;
        },
        30.0))
        << status(*client).dump(2);
  }
  void TearDown() override {
    client.reset();
    daemon.reset();
    world.reset();
  }
};

}  // namespace fbpf::test
