// config/sim.toml against the world it flies, and `fbpf sim` end to end: the URIs it prints, a
// short climb flown through its CRTP port, truth.csv and the figures (--out, --beside).
#include <array>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/sim/quadrotor.hpp"
#include "daemon/common/config.hpp"
#include "daemon/world/live_world.hpp"
#include "daemon/world/paper_setup.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/read_file.hpp"
#include "drivers/radio/udp_link.hpp"
#include "tests/support/loopback_udp.hpp"

namespace fbpf::world {
namespace {

namespace fs = std::filesystem;
namespace nn = drivers::mocap::natnet;
using core::kNsPerMs;

const fs::path kSource(FBPF_SOURCE_DIR);

TEST(SimConfig, NamesTheWorldsDefaultsAndThePaperSetup) {
  auto config = config::load_config(kSource / "config/sim.toml");
  ASSERT_TRUE(config) << config.error().message;
  EXPECT_EQ(config->radio.uri, "udp://127.0.0.1:" + std::to_string(kDefaultCrtpPort));
  EXPECT_EQ(config->camera.uri, std::string("sim://") + kDefaultCameraSocket);
  // The mocap URI is the one a world with the default options serves; Y-up as it streams.
  const LiveWorldOptions defaults;
  nn::NatNetOptions served;
  ASSERT_TRUE(nn::apply_natnet_uri(natnet_uri(defaults, defaults.natnet_command_port), served));
  const nn::NatNetOptions& m = config->mocap;
  EXPECT_EQ(std::tie(m.server_ip, m.command_port, m.local_ip, m.multicast_group, m.data_port,
                     m.unicast, m.body),
            std::tie(served.server_ip, served.command_port, served.local_ip, served.multicast_group,
                     served.data_port, served.unicast, served.body));
  EXPECT_EQ(m.body, defaults.rigid_body_name);
  EXPECT_EQ(m.up_axis, defaults.up_axis);
  // The calibration is the file the world renders with (written relative to the configuration's
  // folder, which the loader resolves it against).
  EXPECT_TRUE(fs::equivalent(config->vision.calibration_file,
                             kSource / "config/calibration/sim_fisheye_120.yaml"))
      << config->vision.calibration_file;

  // The paper's settings exactly as the experiment's setup has them for the paper arena.
  auto world =
      load_world(kSource / "config/arenas/paper.toml", config->vision.calibration_file, 60.0);
  ASSERT_TRUE(world) << world.error().message;
  const core::sim::TrialSetup& s = world->setup;
  EXPECT_EQ(config->fbpf.lambda, s.field.lambda);
  EXPECT_EQ(config->fbpf.theta_cs_hat_rad, s.field.theta_cs_hat_rad);
  EXPECT_EQ(config->fbpf.r_px, s.field.r_px);
  EXPECT_EQ(config->fbpf.s_px, s.field.s_px);
  EXPECT_EQ(config->fbpf.repulsive_weight, s.field.repulsive_weight);
  const auto& fence = config->control.geofence;
  EXPECT_DOUBLE_EQ(fence.x_min_m, s.control.geofence.x_min_m);
  EXPECT_DOUBLE_EQ(fence.x_max_m, s.control.geofence.x_max_m);
  EXPECT_DOUBLE_EQ(fence.y_min_m, s.control.geofence.y_min_m);
  EXPECT_DOUBLE_EQ(fence.y_max_m, s.control.geofence.y_max_m);
  EXPECT_EQ(config->control.output_mode, core::control::OutputMode::kRpyt);
  EXPECT_DOUBLE_EQ(config->control.goal.goal_radius_m, world->arena->arena.goal_radius_m);
  EXPECT_DOUBLE_EQ(config->control.flight.takeoff_height_m, world->arena->arena.flight_height_m);
  EXPECT_EQ(config->localization.min_inliers, s.localization.min_inliers);
  EXPECT_EQ(config->localization.frames, s.localization.frames);
  EXPECT_EQ(config->vision.tracker.max_features, s.tracker.max_features);
  EXPECT_EQ(config->vision.tracker.model, s.tracker.model);
  EXPECT_EQ(config->vision.tracker.selection, s.tracker.selection);
}

// What `cmd` prints until it exits, and its wait status.
std::string output_of(const std::string& cmd, int& status) {
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) {
    ADD_FAILURE() << "popen " << cmd;
    return {};
  }
  std::string text;
  std::array<char, 4096> line{};
  while (std::fgets(line.data(), line.size(), pipe) != nullptr) {
    text += line.data();
  }
  status = pclose(pipe);
  return text;
}

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("fbpf_sim_cli_" + std::to_string(getpid()) + "_" + name);
}

TEST(SimCli, PrintsTheUrisFliesAndWritesTruthAndFigures) {
  const fs::path out = scratch("out");
  const fs::path lockstep = scratch("lockstep");
  fs::remove_all(out);
  fs::create_directories(lockstep);
  // What `fbpf experiment --out` writes for the mode shown beside (any picture will do here).
  ASSERT_TRUE(cv::imwrite((lockstep / "top_fbpf.png").string(),
                          cv::Mat(300, 400, CV_8UC3, cv::Scalar(40, 160, 40))));
  const std::uint16_t data_port = test::LoopbackUdpSocket().port();
  const std::string cmd = std::string(FBPF_BINARY_DIR) +
                          "/daemon/fbpf/fbpf sim --arena config/arenas/paper.toml "
                          "--crtp-port 0 --natnet-port 0 --natnet-data-port " +
                          std::to_string(data_port) + " --camera-socket " +
                          scratch("camera.sock").string() + " --duration 4 --out " + out.string() +
                          " --beside " + lockstep.string() + " 2>" + scratch("stderr").string();
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  std::array<char, 4096> line{};
  const std::regex radio("\\[radio\\]\\s+uri = \"udp://127\\.0\\.0\\.1:(\\d+)\"");
  std::smatch port;
  while (std::fgets(line.data(), line.size(), pipe) != nullptr) {
    text += line.data();
    if (text.find("[camera] uri") != std::string::npos) {
      break;
    }
  }
  ASSERT_TRUE(std::regex_search(text, port, radio)) << text;
  EXPECT_NE(text.find("[mocap]  uri = \"natnet://127.0.0.1:"), std::string::npos) << text;
  EXPECT_NE(text.find("[camera] uri = \"sim://" + scratch("camera.sock").string()),
            std::string::npos)
      << text;
  // Unlock, then climb for a second at 1.15 x hover thrust, at 100 Hz.
  auto link = drivers::radio::UdpLink::open(
      {.host = "127.0.0.1", .port = static_cast<std::uint16_t>(std::stoi(port[1].str()))});
  ASSERT_TRUE(link);
  auto vehicle = core::sim::Quadrotor::create({}, {});
  ASSERT_TRUE(vehicle);
  const auto climb = static_cast<std::uint16_t>(vehicle->hover_command() * 1.15);
  for (int i = 0; i < 130; ++i) {
    const std::int64_t t = drivers::platform::now_ns();
    (void)(*link)->exchange(
        core::proto::crtp::encode_legacy_setpoint({.thrust = i < 30 ? std::uint16_t{0} : climb}),
        t);
    drivers::platform::sleep_until_ns(t + 10 * kNsPerMs);
  }
  while (std::fgets(line.data(), line.size(), pipe) != nullptr) {
    text += line.data();
  }
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("setpoints"), std::string::npos) << "status lines: " << text;
  EXPECT_NE(text.find("flying, motors on"), std::string::npos) << text;

  auto csv = drivers::platform::read_file(out / "truth.csv", 1 << 20);
  ASSERT_TRUE(csv) << csv.error().message;
  EXPECT_EQ(csv->rfind("t_s,x,y,z,yaw,motors_on\n", 0), 0U);
  const auto rows = std::count(csv->begin(), csv->end(), '\n') - 1;
  EXPECT_GE(rows, 50 * 4 * 9 / 10) << "at least 50 Hz over 4 s";
  EXPECT_NE(csv->find(",1\n"), std::string::npos) << "motors on at some row";
  const cv::Mat live = cv::imread((out / "top_view_live.png").string());
  ASSERT_FALSE(live.empty());
  const cv::Mat both = cv::imread((out / "live_vs_lockstep.png").string());
  ASSERT_FALSE(both.empty());
  EXPECT_GT(both.cols, live.cols);
  EXPECT_EQ(both.rows, live.rows);
  fs::remove_all(out);
  fs::remove_all(lockstep);
}

// Two vehicles: the second's URIs (its own CRTP port and camera socket, body cf2 in the same
// NatNet stream), and its own truth file and top view beside the first's.
TEST(SimCli, TwoVehiclesEachHaveTheirUrisTruthAndFigure) {
  const fs::path out = scratch("two");
  fs::remove_all(out);
  const std::string cmd = std::string(FBPF_BINARY_DIR) +
                          "/daemon/fbpf/fbpf sim --arena config/arenas/paper.toml --vehicles 2 "
                          "--crtp-port 0 --natnet-port 0 --natnet-data-port " +
                          std::to_string(test::LoopbackUdpSocket().port()) + " --camera-socket " +
                          scratch("two.sock").string() + " --duration 1.5 --out " + out.string() +
                          " 2>&1";
  int status = -1;
  const std::string text = output_of(cmd, status);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << text;
  const std::regex radio("\\[radio\\]\\s+uri = \"udp://127\\.0\\.0\\.1:(\\d+)\"");
  std::vector<std::string> ports;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), radio);
       it != std::sregex_iterator(); ++it) {
    ports.push_back((*it)[1].str());
  }
  ASSERT_GE(ports.size(), 2U) << text;
  EXPECT_NE(ports.front(), ports.back()) << text;
  EXPECT_NE(text.find("vehicle cf2 on the floor"), std::string::npos) << text;
  EXPECT_NE(text.find("&body=cf2\""), std::string::npos) << text;
  const fs::path camera2 = scratch("two-cf2.sock");
  EXPECT_NE(text.find("[camera] uri = \"sim://" + camera2.string() + "\""), std::string::npos)
      << text;
  EXPECT_NE(text.find("cf2: x "), std::string::npos) << "a status line each: " << text;
  for (const char* file : {"truth.csv", "truth_cf2.csv"}) {
    auto csv = drivers::platform::read_file(out / file, 1 << 20);
    ASSERT_TRUE(csv) << csv.error().message;
    EXPECT_EQ(csv->rfind("t_s,x,y,z,yaw,motors_on\n", 0), 0U) << file;
  }
  // cf2 stands 0.3 m to the left of cf1 (+y in the paper arena), near (0.5, 1.8).
  auto csv2 = drivers::platform::read_file(out / "truth_cf2.csv", 1 << 20);
  ASSERT_TRUE(csv2);
  const std::string row = csv2->substr(csv2->find('\n') + 1);
  EXPECT_NEAR(std::stod(row.substr(row.find(',', row.find(',') + 1) + 1)), 1.8, 0.15) << row;
  EXPECT_FALSE(cv::imread((out / "top_view_live.png").string()).empty());
  EXPECT_FALSE(cv::imread((out / "top_view_live_cf2.png").string()).empty());
  fs::remove_all(out);
}

TEST(SimCli, AnUnreadableArenaIsNamed) {
  const std::string cmd = std::string(FBPF_BINARY_DIR) +
                          "/daemon/fbpf/fbpf sim --arena /nonexistent/arena.toml --crtp-port 0 "
                          "--natnet-port 0 --duration 1 2>&1";
  int status = -1;
  const std::string text = output_of(cmd, status);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(text.find("/nonexistent/arena.toml"), std::string::npos) << text;
}

}  // namespace
}  // namespace fbpf::world
