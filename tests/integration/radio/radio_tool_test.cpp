// `fbpf radio ...` as a user runs it: against a simulated Crazyflie over UDP on loopback, and
// against the fake Crazyradio (the child process inherits the umockdev testbed), alone or
// bridged to the simulated Crazyflie.
#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/drivers/radio/udp_crazyflie.hpp"
#include "tests/support/loopback_udp.hpp"
#include "tests/support/run_command.hpp"

using fbpf::tests::FakeCrazyradio;
using fbpf::tests::UdpCrazyflie;

namespace {

std::string fbpf_tool() {
  return std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf";
}

std::string run(const std::string& command, int& status) {
  return fbpf::test::run_command(command, status);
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
  EXPECT_NE(ping.find("UDP has no acks"), std::string::npos) << ping;
}

// Over UDP nothing is acked: with nobody listening, ping reports every echo lost and fails, and
// claims no ack or link quality.
TEST(RadioTool, PingOverUdpWithNoPeerSaysSo) {
  std::uint16_t port = 0;
  {
    const fbpf::test::LoopbackUdpSocket taken;  // a port nobody answers on once it is freed
    port = taken.port();
  }
  int status = 0;
  const std::string ping = run(fbpf_tool() + " radio ping udp://127.0.0.1:" + std::to_string(port) +
                                   " --count 2 --timeout-ms 100",
                               status);
  EXPECT_EQ(status, 1) << ping;
  EXPECT_NE(ping.find("sent=2 received=0 loss_pct=100.0"), std::string::npos) << ping;
  EXPECT_NE(ping.find("UDP has no acks"), std::string::npos) << ping;
  EXPECT_EQ(ping.find("link_quality_pct"), std::string::npos) << ping;
  EXPECT_EQ(ping.find("acked="), std::string::npos) << ping;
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

// Ctrl-C while streaming: the tool still sends the stop and its notification (issue 19, point 5).
TEST(RadioTool, SetpointInterruptedStillSendsTheStop) {
  UdpCrazyflie cf;
  const std::string uri = "udp://127.0.0.1:" + std::to_string(cf.port());
  const std::string tool = fbpf_tool();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(tool.c_str(), tool.c_str(), "radio", "setpoint", uri.c_str(), "--thrust", "20000",
            "--duration", "600", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Well into the commanded thrust (the unlock is 10 setpoints at 100 Hz), then Ctrl-C.
  for (int i = 0; i < 20000 && cf.setpoints() < 30; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_GE(cf.setpoints(), 30);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "ended by the signal, without the stop";
  EXPECT_EQ(WEXITSTATUS(status), 0);
  for (int i = 0; i < 5000 && cf.stops() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(cf.stops(), 1);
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
  // --json: one object per device, the dongle then the Crazyflie it hears (issue 19, point 5).
  const std::string json = run(fbpf_tool() + " radio scan --no-udp --json", status);
  EXPECT_EQ(status, 0) << json;
  EXPECT_EQ(json.rfind("{\"type\":\"dongle\",\"index\":0,\"kind\":\"Crazyradio 2.0\",\"serial\":"
                       "\"FBPF0007\",\"firmware\":\"5.04\"",
                       0),
            0U)
      << json;
  EXPECT_NE(
      json.find("\n{\"type\":\"crazyflie\",\"uri\":\"radio://0/80/2M/E7E7E7E7E7\",\"dongle\":0}\n"),
      std::string::npos)
      << json;
  const std::string version =
      run(fbpf_tool() + " radio version radio://0/80/2M/E7E7E7E7E7", status);
  EXPECT_EQ(status, 0) << version;
  EXPECT_NE(version.find("protocol_version=12"), std::string::npos) << version;
}

// Issue 15 point 8 for the radio tool: `fbpf radio setpoint` on a radio:// link through the fake
// Crazyradio bridged to the UDP Crazyflie. The dongle's air log shows the commanded setpoints at
// 100 Hz, each with the legacy commander's bytes as the firmware reads them (port 3 channel 0;
// f32 roll, f32 pitch sent negated, f32 yaw rate, u16 thrust, little-endian; docs/crtp.md
// §3.1), and the UDP peer counts as many setpoints as the vehicle accepted.
TEST(RadioTool, SetpointsThroughTheBridgedFakeArriveAt100Hz) {
  if (!FakeCrazyradio::available()) {
    GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
  }
  UdpCrazyflie cf;
  FakeCrazyradio fake({.bridge_udp_port = cf.port()});
  int status = 0;
  const std::string out = run(fbpf_tool() +
                                  " radio setpoint radio://0/80/2M/E7E7E7E7E7 --roll 1 --pitch 2 "
                                  "--yawrate 3 --thrust 20000 --rate 100 --duration 1",
                              status);
  ASSERT_EQ(status, 0) << out;
  namespace crtp = fbpf::core::proto::crtp;
  // roll 1.0, pitch -2.0, yaw rate 3.0 (IEEE 754 single, little-endian), thrust 20000.
  const std::vector<std::uint8_t> payload{0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00,
                                          0xC0, 0x00, 0x00, 0x40, 0x40, 0x20, 0x4E};
  std::vector<std::int64_t> commanded_ns;
  for (const fbpf::tests::AirFrame& f : fake.air_log()) {
    if (f.bytes.size() == 1 + payload.size() && (f.bytes[0] & 0xF3) == 0x30 &&
        std::equal(payload.begin(), payload.end(), f.bytes.begin() + 1)) {
      commanded_ns.push_back(f.t_ns);
    }
  }
  // The count is bounded above by the rate (a stalled tool skips deadlines, it never bursts);
  // the rate itself is the machine's to keep and is printed, not asserted (a shared machine can
  // stall the tool for tens of milliseconds).
  ASSERT_GE(commanded_ns.size(), 10U) << "it streamed";
  EXPECT_LE(commanded_ns.size(), 101U) << "at most 1 s at 100 Hz";
  const double span_s = static_cast<double>(commanded_ns.back() - commanded_ns.front()) /
                        static_cast<double>(fbpf::core::kNsPerS);
  std::cout << "setpoints on the air: " << commanded_ns.size() << " in " << span_s << " s ("
            << static_cast<double>(commanded_ns.size() - 1) / span_s << " Hz)\n";
  int accepted = 0;
  for (const crtp::Packet& p : fake.accepted()) {
    accepted += crtp::decode_legacy_setpoint(p) ? 1 : 0;
  }
  for (int i = 0; i < 5000 && cf.setpoints() < accepted; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(cf.setpoints(), accepted);
  EXPECT_EQ(cf.commander_log(), "USXN");
}

// ---- log and param (docs/crtp.md §8)

namespace {

// A fresh TOC cache directory for one test, removed after it.
class CacheDir {
 public:
  CacheDir()
      : path_(std::string("/tmp/fbpf_tool_toc_") + std::to_string(getpid()) + "_" +
              std::to_string(next_++)) {
    std::filesystem::remove_all(path_);
  }
  ~CacheDir() { std::filesystem::remove_all(path_); }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  static inline int next_ = 0;
  std::string path_;
};

int count_lines(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + 1)) {
    ++n;
  }
  return n;
}

}  // namespace

TEST(RadioTool, LogStreamsVariablesOverUdpAndCachesTheToc) {
  UdpCrazyflie cf;
  cf.set_log("pm.vbat", 3.75);
  cf.set_log("pm.state", 3);
  const CacheDir cache;
  const std::string uri = "udp://127.0.0.1:" + std::to_string(cf.port());
  int status = 0;
  const std::string out =
      run(fbpf_tool() + " radio log " + uri +
              " pm.vbat pm.state --period-ms 20 --count 3 --cache-dir " + cache.path(),
          status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_EQ(count_lines(out, " pm.vbat=3.75 pm.state=3\n"), 3) << out;
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08X", cf.log_crc());
  EXPECT_TRUE(std::filesystem::exists(cache.path() + "/log/" + crc + ".json"));
  // Again, as JSON lines, with the TOC from the cache.
  const std::string json = run(fbpf_tool() + " radio log " + uri +
                                   " stateEstimate.z supervisor.info --json --count 2 "
                                   "--period-ms 10 --cache-dir " +
                                   cache.path(),
                               status);
  EXPECT_EQ(status, 0) << json;
  EXPECT_EQ(count_lines(json, ",\"stateEstimate.z\":0,\"supervisor.info\":0}\n"), 2) << json;
  EXPECT_EQ(json.rfind("{\"t_ms\":", 0), 0u) << json;
  // An unknown variable, too many bytes for one block.
  (void)run(fbpf_tool() + " radio log " + uri + " pm.nope --count 1 --cache-dir " + cache.path(),
            status);
  EXPECT_NE(status, 0);
  (void)run(fbpf_tool() + " radio log " + uri +
                " stateEstimate.x stateEstimate.y stateEstimate.z stateEstimate.vx "
                "stateEstimate.vy stateEstimate.vz stateEstimate.yaw --count 1 --cache-dir " +
                cache.path(),
            status);
  EXPECT_NE(status, 0);
}

TEST(RadioTool, ParamListGetAndSetOverUdp) {
  UdpCrazyflie cf;
  const CacheDir cache;
  const std::string tool = fbpf_tool() + " radio param ";
  const std::string uri = " udp://127.0.0.1:" + std::to_string(cf.port());
  const std::string cache_arg = " --cache-dir " + cache.path();
  int status = 0;
  const std::string list = run(tool + "list" + uri + cache_arg, status);
  EXPECT_EQ(status, 0) << list;
  EXPECT_NE(list.find("locSrv.extPosStdDev float\n"), std::string::npos) << list;
  EXPECT_NE(list.find("stabilizer.estimator uint8_t\n"), std::string::npos) << list;
  EXPECT_NE(list.find("firmware.revision0 uint32_t ro\n"), std::string::npos) << list;
  EXPECT_EQ(run(tool + "get" + uri + " stabilizer.estimator" + cache_arg, status),
            "stabilizer.estimator=0\n");
  EXPECT_EQ(status, 0);
  EXPECT_EQ(run(tool + "set" + uri + " stabilizer.estimator 2" + cache_arg, status),
            "stabilizer.estimator=2\n");
  EXPECT_EQ(status, 0);
  EXPECT_EQ(cf.param("stabilizer.estimator"), 2.0);
  // --json (issue 19, point 5): one object per parameter, the value read or written.
  const std::string listed = run(tool + "list" + uri + cache_arg + " --json", status);
  EXPECT_EQ(status, 0);
  EXPECT_NE(
      listed.find("{\"name\":\"firmware.revision0\",\"type\":\"uint32_t\",\"read_only\":true}\n"),
      std::string::npos)
      << listed;
  EXPECT_EQ(run(tool + "get" + uri + " stabilizer.estimator --json" + cache_arg, status),
            "{\"name\":\"stabilizer.estimator\",\"value\":2.0}\n");
  // The URI left off: --config's [radio] uri names the link (issue 19, point 5).
  std::filesystem::create_directories(cache.path());
  const std::string config = cache.path() + "/radio.toml";
  std::FILE* file = std::fopen(config.c_str(), "w");
  ASSERT_NE(file, nullptr);
  std::fprintf(file, "[radio]\nuri = \"%s\"\n", uri.substr(1).c_str());
  std::fclose(file);
  EXPECT_EQ(run(tool + "get stabilizer.estimator --config " + config + cache_arg, status),
            "stabilizer.estimator=2\n");
  EXPECT_EQ(status, 0);
  (void)run(tool + "get" + cache_arg, status);
  EXPECT_EQ(status, 2) << "neither a URI nor --config: a usage error";
  EXPECT_EQ(run(tool + "set" + uri + " locSrv.extPosStdDev 0.005" + cache_arg, status),
            "locSrv.extPosStdDev=0.00499999989\n");  // the float it became
  EXPECT_EQ(status, 0);
  // Read-only, out of range, not a number, unknown: refused, nothing written.
  for (const char* bad : {" firmware.revision0 1", " stabilizer.estimator 300",
                          " stabilizer.estimator two", " stabilizer.nope 1"}) {
    (void)run(tool + "set" + uri + bad + cache_arg, status);
    EXPECT_NE(status, 0) << bad;
  }
  EXPECT_EQ(cf.param("stabilizer.estimator"), 2.0);
  EXPECT_EQ(cf.param("firmware.revision0"), 0.0);
}

TEST(RadioTool, LogAndParamThroughTheBridgedFakeCrazyradio) {
  if (!FakeCrazyradio::available()) {
    GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
  }
  UdpCrazyflie cf;
  cf.set_log("pm.vbat", 3.5);
  FakeCrazyradio fake({.bridge_udp_port = cf.port()});
  const CacheDir cache;
  const std::string uri = " radio://0/80/2M/E7E7E7E7E7";
  int status = 0;
  const std::string log = run(fbpf_tool() + " radio log" + uri +
                                  " pm.vbat --period-ms 50 --count 2 --cache-dir " + cache.path(),
                              status);
  EXPECT_EQ(status, 0) << log;
  EXPECT_EQ(count_lines(log, " pm.vbat=3.5\n"), 2) << log;
  EXPECT_EQ(run(fbpf_tool() + " radio param set" + uri + " stabilizer.estimator 2 --cache-dir " +
                    cache.path(),
                status),
            "stabilizer.estimator=2\n");
  EXPECT_EQ(status, 0);
  EXPECT_EQ(cf.param("stabilizer.estimator"), 2.0);
}
