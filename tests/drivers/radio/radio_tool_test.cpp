// `fbpf radio ...` as a user runs it: against a simulated Crazyflie over UDP on loopback, and
// against the fake Crazyradio (the child process inherits the umockdev testbed).
#include <array>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/udp_crazyflie.hpp"

using fbpf::tests::FakeCrazyradio;
using fbpf::tests::UdpCrazyflie;

namespace {

std::string fbpf_tool() {
  return std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf";
}

// Runs a command; returns its stdout and sets `status` to its exit code.
std::string run(const std::string& command, int& status) {
  std::string out;
  FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) {
    status = -1;
    return out;
  }
  std::array<char, 256> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) {
    out += buffer.data();
  }
  const int rc = pclose(pipe);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

}  // namespace

TEST(RadioTool, VersionAndPingOverUdp) {
  UdpCrazyflie cf;
  const std::string uri = "udp://127.0.0.1:" + std::to_string(cf.port());
  int status = 0;
  const std::string version = run(fbpf_tool() + " radio version " + uri, status);
  EXPECT_EQ(status, 0) << version;
  EXPECT_NE(version.find("protocol_version=12"), std::string::npos) << version;
  EXPECT_NE(version.find("firmware=2026.04"), std::string::npos) << version;
  EXPECT_NE(version.find("device_type=CF2.1"), std::string::npos) << version;
  const std::string ping = run(fbpf_tool() + " radio ping " + uri + " --count 3", status);
  EXPECT_EQ(status, 0) << ping;
  EXPECT_NE(ping.find("sent=3 received=3"), std::string::npos) << ping;
}

TEST(RadioTool, SetpointStreamsUnlockThenStops) {
  UdpCrazyflie cf;
  const std::string uri = "udp://127.0.0.1:" + std::to_string(cf.port());
  int status = 0;
  const std::string out = run(fbpf_tool() + " radio setpoint " + uri +
                                  " --roll 1 --pitch 2 --yawrate 3 --thrust 20000 --rate 100 "
                                  "--duration 0.2",
                              status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_GT(cf.setpoints(), 0);
  EXPECT_EQ(cf.stops(), 1);
  // The zero-thrust unlock first, the commanded thrust, then the stop and its notification.
  EXPECT_EQ(cf.commander_log(), "USXN");
}

TEST(RadioTool, BadUriIsAnError) {
  int status = 0;
  (void)run(fbpf_tool() + " radio version radio://0/300", status);
  EXPECT_NE(status, 0);
}

TEST(RadioTool, ScanFindsTheFakeDongleAndItsCrazyflie) {
  if (!FakeCrazyradio::available()) {
    GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
  }
  FakeCrazyradio fake({.bcd_device = 0x0504, .serial = "FBPF0007"});
  int status = 0;
  const std::string out = run(fbpf_tool() + " radio scan --no-udp", status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("dongle 0: Crazyradio 2.0 serial=FBPF0007 firmware=5.04"), std::string::npos)
      << out;
  EXPECT_NE(out.find("radio://0/80/2M/E7E7E7E7E7"), std::string::npos) << out;
  const std::string version =
      run(fbpf_tool() + " radio version radio://0/80/2M/E7E7E7E7E7", status);
  EXPECT_EQ(status, 0) << version;
  EXPECT_NE(version.find("protocol_version=12"), std::string::npos) << version;
}
