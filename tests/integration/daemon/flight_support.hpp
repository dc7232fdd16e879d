// What the flight tests share (flight_test.cpp, multi_flight_test.cpp): the live world's options
// on loopback, fbpfd's configuration for its URIs, and the requests a flight is made of.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

}  // namespace fbpf::test
