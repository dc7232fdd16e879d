// fbpfctl against a command server run by the test (on a thread of its own): what a person
// types, what they see, and the documented exit codes.
#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "daemon/fbpfd/command_server.hpp"
#include "tests/integration/command/socket_client.hpp"

namespace fbpf::daemon {
namespace {

namespace cmd = core::proto::command;
using nlohmann::json;
using test::SocketDir;

struct Result {
  int exit_code = -1;
  std::string out;
};

// Runs fbpfctl with `args` (stderr folded into the output), returning its exit code.
Result fbpfctl(const std::string& args) {
  const std::string binary = std::string(FBPF_BINARY_DIR) + "/daemon/fbpfctl/fbpfctl";
  const std::string line = binary + " " + args + " 2>&1";
  Result result;
  FILE* pipe = ::popen(line.c_str(), "r");
  if (pipe == nullptr) {
    return result;
  }
  std::array<char, 4096> chunk{};
  std::size_t n = 0;
  while ((n = std::fread(chunk.data(), 1, chunk.size(), pipe)) > 0) {
    result.out.append(chunk.data(), n);
  }
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// A daemon stand-in: answers status/version/get/set, refuses takeoff, streams 5 telemetry samples.
class FakeDaemon {
 public:
  explicit FakeDaemon(const SocketDir& dir) {
    CommandServerOptions options;
    options.socket_path = dir.path() / "fbpfd.sock";
    auto server = CommandServer::open(
        options,
        [this](const cmd::Request& request, const Peer&, ClientId) -> std::optional<std::string> {
          return answer(request);
        });
    EXPECT_TRUE(server.has_value()) << (server ? "" : server.error().message);
    if (!server) {
      return;
    }
    server_ = std::move(*server);
    thread_ = std::thread([this] {
      std::int64_t t_ns = 0;
      while (!stop_.load(std::memory_order_acquire)) {
        server_->poll(5, t_ns);
        server_->publish(json{{"state", "hover"}, {"x", 1.25}, {"inliers", 94}}, t_ns);
        t_ns += 10'000'000;
      }
    });
  }
  ~FakeDaemon() { stop(); }
  // Stops serving; `seen` may be read after this.
  void stop() {
    stop_.store(true, std::memory_order_release);
    if (thread_.joinable()) {
      thread_.join();
    }
  }
  FakeDaemon(const FakeDaemon&) = delete;
  FakeDaemon& operator=(const FakeDaemon&) = delete;
  [[nodiscard]] std::string socket() const { return server_->options().socket_path.string(); }
  // Requests seen, as JSON lines (the server thread writes, the test reads after joining).
  std::vector<std::string> seen;

 private:
  std::optional<std::string> answer(const cmd::Request& request) {
    seen.push_back(cmd::encode_request(request));
    switch (request.kind) {
      case cmd::CommandKind::kStatus:
        return cmd::encode_ok(
            request.id,
            json{{"state", "hover"}, {"devices", {{"radio", "open"}, {"mocap", "waiting"}}}});
      case cmd::CommandKind::kTakeOff:
        return cmd::encode_error(request.id, cmd::ErrorCode::kRejected, "already airborne");
      case cmd::CommandKind::kGoTo:
        return cmd::encode_ok(request.id, json{{"accepted", true}});
      default:
        return cmd::encode_ok(request.id);
    }
  }
  std::unique_ptr<CommandServer> server_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace

TEST(Fbpfctl, PrintsRepliesForPeopleAndAsJson) {
  SocketDir dir;
  FakeDaemon daemon(dir);
  const Result status = fbpfctl("--socket " + daemon.socket() + " status");
  EXPECT_EQ(status.exit_code, 0) << status.out;
  EXPECT_NE(status.out.find("state: hover"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("devices.mocap: waiting"), std::string::npos) << status.out;
  const Result raw = fbpfctl("--socket " + daemon.socket() + " --json status");
  EXPECT_EQ(raw.exit_code, 0);
  const json parsed = json::parse(raw.out);
  EXPECT_EQ(parsed["ok"], true);
  EXPECT_EQ(parsed["devices"]["radio"], "open");
}

TEST(Fbpfctl, SendsTheRequestTheCommandLineSays) {
  SocketDir dir;
  FakeDaemon daemon(dir);
  const std::string socket = "--socket " + daemon.socket();
  EXPECT_EQ(fbpfctl(socket + " goto 3.5 1.5").exit_code, 0);
  EXPECT_EQ(fbpfctl(socket + " goto 3.5 1.5 0.7").exit_code, 0);
  EXPECT_EQ(fbpfctl(socket + " takeoff 0.8").exit_code, 1);
  EXPECT_EQ(fbpfctl(socket + " set fbpf.lambda 0.3").exit_code, 0);
  EXPECT_EQ(fbpfctl(socket + " set fbpf.mode grid").exit_code, 0);
  EXPECT_EQ(fbpfctl(socket + " get").exit_code, 0);
  EXPECT_EQ(fbpfctl(socket + " profile start").exit_code, 0);
  daemon.stop();
  // Each request as fbpfctl sends it: one JSON line.
  const auto line = [](const char* json) { return std::string(json) + "\n"; };
  const std::vector<std::string> expected = {
      line(R"({"cmd":"goto","id":1,"x":3.5,"y":1.5})"),
      line(R"({"cmd":"goto","id":1,"x":3.5,"y":1.5,"z":0.7})"),
      line(R"({"cmd":"takeoff","height":0.8,"id":1})"),
      line(R"({"cmd":"set","id":1,"key":"fbpf.lambda","value":0.3})"),
      line(R"({"cmd":"set","id":1,"key":"fbpf.mode","value":"grid"})"),
      line(R"({"cmd":"get","id":1})"),
      line(R"({"action":"start","cmd":"profile","id":1})"),
  };
  EXPECT_EQ(daemon.seen, expected);
}

TEST(Fbpfctl, ExitCodesSayRefusedUsageAndNoDaemon) {
  SocketDir dir;
  FakeDaemon daemon(dir);
  const Result refused = fbpfctl("--socket " + daemon.socket() + " takeoff");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.out.find("takeoff refused (rejected): already airborne"), std::string::npos)
      << refused.out;
  EXPECT_EQ(fbpfctl("--socket " + daemon.socket() + " goto 1").exit_code, 2);
  EXPECT_EQ(fbpfctl("--socket " + daemon.socket() + " fly").exit_code, 2);
  EXPECT_EQ(fbpfctl("--socket " + daemon.socket() + " watch --rate 500").exit_code, 2);
  EXPECT_EQ(fbpfctl("--help").exit_code, 0);
  const Result none = fbpfctl("--socket " + (dir.path() / "nobody.sock").string() + " status");
  EXPECT_EQ(none.exit_code, 3);
  EXPECT_NE(none.out.find("is fbpfd running?"), std::string::npos) << none.out;
}

TEST(Fbpfctl, WatchPrintsOneLinePerSampleWhenNotOnATerminal) {
  SocketDir dir;
  FakeDaemon daemon(dir);
  const Result watch = fbpfctl("--socket " + daemon.socket() + " watch --rate 50 --count 5");
  EXPECT_EQ(watch.exit_code, 0) << watch.out;
  int lines = 0;
  for (const char c : watch.out) {
    lines += c == '\n' ? 1 : 0;
  }
  EXPECT_EQ(lines, 5) << watch.out;
  EXPECT_NE(watch.out.find("state=hover"), std::string::npos) << watch.out;
  EXPECT_NE(watch.out.find("x=1.250"), std::string::npos) << watch.out;
  EXPECT_NE(watch.out.find("inliers=94"), std::string::npos) << watch.out;
  const Result raw = fbpfctl("--socket " + daemon.socket() + " --json watch --count 2");
  EXPECT_EQ(raw.exit_code, 0);
  EXPECT_NE(raw.out.find(R"("event":"telemetry")"), std::string::npos) << raw.out;
}

}  // namespace fbpf::daemon
