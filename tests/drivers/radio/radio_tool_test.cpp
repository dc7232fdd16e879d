// `fbpf radio ...` as a user runs it: against a simulated Crazyflie over UDP on loopback, and
// against the fake Crazyradio (the child process inherits the umockdev testbed).
#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/packet.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"
#include "tests/support/loopback_udp.hpp"

namespace crtp = fbpf::core::proto::crtp;
using fbpf::tests::FakeCrazyradio;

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

// A minimal simulated Crazyflie over UDP: link source, version replies, echo.
class UdpCrazyflie {
 public:
  UdpCrazyflie() : thread_([this] { serve(); }) {}
  ~UdpCrazyflie() {
    running_.store(false, std::memory_order_release);
    thread_.join();
  }
  [[nodiscard]] std::uint16_t port() const { return socket_.port(); }
  [[nodiscard]] int setpoints() const { return setpoints_.load(std::memory_order_acquire); }
  [[nodiscard]] int stops() const { return stops_.load(std::memory_order_acquire); }
  // What the commander got, in order: U unlock (legacy, thrust 0), S legacy with thrust,
  // X stop setpoint, N notify-setpoints-stop (runs of U and S collapsed to one letter).
  [[nodiscard]] std::string commander_log() const {
    std::lock_guard lock(mutex_);
    return log_;
  }

 private:
  void serve() {
    while (running_.load(std::memory_order_acquire)) {
      std::array<std::uint8_t, 64> in{};
      sockaddr_in from{};
      const std::size_t got = socket_.receive(in, 20, from);
      if (got == 0) {
        continue;
      }
      auto packet = crtp::packet_from_frame({in.data(), got});
      if (!packet) {
        continue;
      }
      std::vector<std::uint8_t> reply;
      const crtp::Packet& q = *packet;
      if (q.is(crtp::Port::kLink, 0)) {
        reply.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(got));
      } else if (q.is(crtp::Port::kLink, 1)) {
        reply = {0xFD};
        const char banner[] = "Bitcraze Crazyflie";
        reply.insert(reply.end(), banner, banner + 18);
      } else if (q.is(crtp::Port::kPlatform, 1) && q.size == 1) {
        if (q.data[0] == 0) {
          reply = {0xDD, 0x00, 12, 0, 0, 0};
        } else if (q.data[0] == 1) {
          reply = {0xDD, 0x01, '2', '0', '2', '6', '.', '0', '4'};
        } else {
          reply = {0xDD, 0x02, 'C', 'F', '2', '.', '1'};
        }
      } else if (auto legacy = crtp::decode_legacy_setpoint(q)) {
        setpoints_.fetch_add(1, std::memory_order_acq_rel);
        note(legacy->thrust == 0 ? 'U' : 'S');
      } else if (q.is(crtp::Port::kGenericSetpoint, 0) && q.size == 1 && q.data[0] == 0) {
        stops_.fetch_add(1, std::memory_order_acq_rel);
        note('X');
      } else if (q.is(crtp::Port::kGenericSetpoint, 1)) {
        note('N');
      }
      if (!reply.empty()) {
        socket_.send_to(reply, from);
      }
    }
  }

  void note(char kind) {
    std::lock_guard lock(mutex_);
    if (log_.empty() || log_.back() != kind || (kind != 'U' && kind != 'S')) {
      log_ += kind;
    }
  }

  fbpf::test::LoopbackUdpSocket socket_;
  mutable std::mutex mutex_;
  std::string log_;
  std::atomic<bool> running_{true};
  std::atomic<int> setpoints_{0};
  std::atomic<int> stops_{0};
  std::thread thread_;
};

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
