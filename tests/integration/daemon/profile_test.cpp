// fbpfd's latency profile and live telemetry (docs/profiling.md), on a daemon flying the live
// simulated world: `profile start|report|stop` over the socket (and its bad requests), the
// files a session writes (the table with every stage counted, the Perfetto trace with frames
// followed by flows across the threads, the figure), `fbpfd --profile DIR` writing them on
// SIGTERM, and the PlotJuggler datagrams on loopback (shape, rate bound, none when off).
#include <array>
#include <csignal>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <thread>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include "daemon/world/live_world.hpp"
#include "tests/integration/daemon/daemon_support.hpp"
#include "tests/integration/daemon/flight_support.hpp"
#include "tests/support/sanitizers.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;
const std::string kFbpfd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpfd/fbpfd";

json profile(Client& c, const std::string& action, const std::string& dir = "") {
  json req = {{"cmd", "profile"}, {"action", action}};
  if (!dir.empty()) req["dir"] = dir;
  return command(c, req);
}

json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return json::parse(in, nullptr, false);
}

// The trace as ui.perfetto.dev reads it: JSON, one named track per thread, slices, and flows
// whose begin, steps and end share an id across threads.
void expect_trace_follows_frames(const std::filesystem::path& path) {
  const json trace = read_json(path);
  ASSERT_TRUE(trace.is_object()) << path;
  ASSERT_TRUE(trace.contains("traceEvents"));
  std::set<std::string> slices, threads;
  std::map<std::uint64_t, std::set<std::string>> flow_phases;
  std::map<std::uint64_t, std::set<int>> flow_tids;
  for (const json& e : trace["traceEvents"]) {
    const std::string ph = e.value("ph", "");
    if (ph == "M" && e.value("name", "") == "thread_name") threads.insert(e["args"]["name"]);
    if (ph == "X") slices.insert(e.value("name", ""));
    if (ph == "s" || ph == "t" || ph == "f") {
      flow_phases[e["id"].get<std::uint64_t>()].insert(ph);
      flow_tids[e["id"].get<std::uint64_t>()].insert(e["tid"].get<int>());
    }
  }
  EXPECT_EQ(threads, (std::set<std::string>{"capture", "vision", "control", "mocap", "radio"}));
  for (const char* name : {"frame", "vision", "track", "model", "detect", "control step",
                           "setpoint sent", "mocap frame"}) {
    EXPECT_TRUE(slices.count(name)) << name;
  }
  // Frames followed from the capture through vision and control to the radio send.
  int whole = 0;
  for (const auto& [id, phases] : flow_phases) {
    if (phases == std::set<std::string>{"s", "t", "f"} && flow_tids[id].size() == 4) ++whole;
  }
  EXPECT_GT(whole, 10) << "of " << flow_phases.size() << " flows";
}

void expect_every_stage_counted(const json& report) {
  ASSERT_TRUE(report.contains("stages")) << report.dump(2);
  EXPECT_EQ(report["stages"].size(), 16U);
  for (const json& s : report["stages"]) {
    EXPECT_GT(s.value("count", 0), 0) << s.dump();
    EXPECT_LE(s.value("p50_us", 0.0), s.value("p99_us", 0.0)) << s.dump();
    EXPECT_LE(s.value("p99_us", 0.0), s.value("max_us", 0.0) + 1e-6) << s.dump();
  }
}

struct ProfiledFlight : LiveDaemon {
  LoopbackUdpSocket plotjuggler;  // the telemetry's destination

  void SetUp() override {
    start("[telemetry]\nudp = \"127.0.0.1:" + std::to_string(plotjuggler.port()) +
          "\"\nrate_hz = 20.0\n");
  }
};

TEST_F(ProfiledFlight, StartReportStopOverTheSocketWriteTheTableTheTraceAndTheFigure) {
  // Bad requests first: nothing to stop, a relative directory, report without a session.
  json r = profile(*client, "stop");
  EXPECT_FALSE(r.value("ok", true));
  EXPECT_EQ(r["error"].value("code", ""), "unavailable") << r.dump();
  r = profile(*client, "start", "relative/dir");
  EXPECT_EQ(r["error"].value("code", ""), "bad_argument") << r.dump();
  r = profile(*client, "report");
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_FALSE(r.value("active", true));
  EXPECT_FALSE(r.contains("files"));  // the run so far: no session, no files

  const std::filesystem::path out = dir.path() / "profile";
  r = profile(*client, "start", out.string());
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  r = profile(*client, "start", out.string());
  EXPECT_EQ(r["error"].value("code", ""), "unavailable") << r.dump();  // one session at a time

  take_off(*client, *world);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  r = profile(*client, "report");
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_TRUE(r.value("active", false));
  EXPECT_TRUE(std::filesystem::exists(out / "trace.json"));
  std::this_thread::sleep_for(std::chrono::seconds(1));
  r = profile(*client, "stop");
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_FALSE(r.value("active", true));
  EXPECT_GT(r.value("duration_s", 0.0), 2.5);
  expect_every_stage_counted(r);
  EXPECT_EQ(read_json(out / "latency.json")["stages"], r["stages"]);
  EXPECT_GT(std::filesystem::file_size(out / "latency.png"), 1000U);
  expect_trace_follows_frames(out / "trace.json");
  land(*client, *world);
}

TEST_F(ProfiledFlight, TelemetryDatagramsArePlotJugglerJsonAtMostTheConfiguredRate) {
  std::array<std::uint8_t, 65536> buffer{};
  sockaddr_in from{};
  // Drain what came before, then count for 2 s.
  while (plotjuggler.receive(buffer, 0, from) > 0) {
  }
  const auto start = std::chrono::steady_clock::now();
  int datagrams = 0;
  double last_timestamp = 0.0;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(2)) {
    const std::size_t n = plotjuggler.receive(buffer, 100, from);
    if (n == 0) continue;
    ++datagrams;
    const json d =
        json::parse(std::string(reinterpret_cast<const char*>(buffer.data()), n), nullptr, false);
    ASSERT_TRUE(d.is_object());
    ASSERT_TRUE(d["timestamp"].is_number()) << d.dump();
    EXPECT_GT(d["timestamp"].get<double>(), last_timestamp);
    last_timestamp = d["timestamp"].get<double>();
    EXPECT_TRUE(d["position"].is_array()) << d.dump();
    EXPECT_TRUE(d["state_id"].is_number()) << d.dump();
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(datagrams, 5);                       // it streams
  EXPECT_LE(datagrams, 20.0 * elapsed_s + 2.0);  // and no faster than rate_hz = 20
  EXPECT_GT(status(*client)["telemetry"].value("sent", 0), 5);
}

TEST(Telemetry, NothingIsSentWhenNotConfigured) {
  SocketDir dir;
  // The documented example port: a daemon without [telemetry] must not send there (or anywhere).
  LoopbackUdpSocket listener;
  InProcessDaemon d(test_daemon_table(dir.path() / "fbpfd.sock", ""));
  ASSERT_TRUE(d.daemon);
  Client c(d.daemon->socket_path());
  const json s = status(c);
  EXPECT_TRUE(s.contains("telemetry"));
  EXPECT_TRUE(s["telemetry"].is_null()) << s.dump(2);
  std::array<std::uint8_t, 2048> buffer{};
  sockaddr_in from{};
  EXPECT_EQ(listener.receive(buffer, 500, from), 0U);
}

TEST(Telemetry, ADestinationThatIsNotIpv4AndPortIsAConfigurationError) {
  for (const char* bad :
       {"localhost:9870", "127.0.0.1", "127.0.0.1:0", "127.0.0.1:70000", "127.0.0.1:98x"}) {
    auto c = config::parse_config(std::string("[telemetry]\nudp = \"") + bad + "\"\n", "t.toml");
    ASSERT_FALSE(c.has_value()) << bad;
    EXPECT_NE(c.error().message.find("udp"), std::string::npos) << c.error().message;
  }
  auto rate = config::parse_config("[telemetry]\nrate_hz = 500.0\n", "t.toml");
  EXPECT_FALSE(rate.has_value());
}

// `fbpfd --profile DIR`: a session for the whole run, written when SIGTERM stops it.
TEST(ProfileWholeRun, TheFilesAreWrittenOnSigterm) {
  SocketDir dir;
  auto started = world::LiveWorld::start(world_options(dir));
  ASSERT_TRUE(started) << started.error().message;
  const std::unique_ptr<world::LiveWorld> world = std::move(*started);
  const std::filesystem::path config = dir.path() / "fbpfd.toml";
  std::ofstream(config) << flight_config(world->radio_uri(), world->mocap_uri(),
                                         world->camera_uri(), dir);
  const std::filesystem::path out = dir.path() / "run-profile";
  const std::string log = (dir.path() / "fbpfd.log").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::execl(kFbpfd.c_str(), kFbpfd.c_str(), "--config", config.c_str(), "--profile", out.c_str(),
            nullptr);
    ::_exit(127);
  }
  ASSERT_GT(pid, 0);
  const std::filesystem::path socket = dir.path() / "fbpfd.sock";
  bool ready = wait_until([&] { return Client(socket).connected(); }, 15.0);
  if (ready) {
    Client client(socket);
    ready = wait_until([&] { return status(client)["vision"].value("frames", 0) > 30; }, 30.0);
    EXPECT_TRUE(profile(client, "report").value("active", false));
  }
  ::kill(pid, SIGTERM);
  int wstatus = 0;
  const bool exited = wait_until([&] { return ::waitpid(pid, &wstatus, WNOHANG) == pid; }, 30.0);
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &wstatus, 0);
  }
  const auto daemon_log = [&] {
    std::ifstream in(log);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  ASSERT_TRUE(ready) << daemon_log();
  ASSERT_TRUE(exited) << daemon_log();
  EXPECT_TRUE(WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
  const json table = read_json(out / "latency.json");
  ASSERT_TRUE(table.is_object()) << "no table in " << out;
  EXPECT_FALSE(table.value("active", true));
  for (const json& s : table["stages"]) {
    const std::string stage = s.value("stage", "");
    if (stage.rfind("capture", 0) == 0 || stage.rfind("vision", 0) == 0 ||
        stage.rfind("control", 0) == 0) {
      EXPECT_GT(s.value("count", 0), 0) << s.dump();
    }
  }
  EXPECT_TRUE(read_json(out / "trace.json").contains("traceEvents"));
  EXPECT_TRUE(std::filesystem::exists(out / "latency.png"));
}

}  // namespace
}  // namespace fbpf::test
