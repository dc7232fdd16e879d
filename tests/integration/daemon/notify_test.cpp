// fbpfd's notify protocol without systemd: the test plays systemd's side (a NOTIFY_SOCKET
// datagram socket, WATCHDOG_USEC) and runs the fbpfd executable, its devices all absent, and the
// daemon in this process flying the live simulated world.
#include "daemon/fbpfd/notify.hpp"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/integration/daemon/daemon_support.hpp"
#include "tests/integration/daemon/flight_support.hpp"
#include "tests/support/sanitizers.hpp"

namespace fbpf::test {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kWatchdogUsec = 1'000'000;

// The datagram socket systemd would listen on.
class NotifySocket {
 public:
  explicit NotifySocket(std::filesystem::path path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path_.c_str(), sizeof a.sun_path - 1);
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0)
        << std::strerror(errno);
    const timeval timeout{.tv_sec = 0, .tv_usec = 100'000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~NotifySocket() { ::close(fd_); }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  // The next message, or "" after 100 ms without one.
  std::string receive() const {
    std::vector<char> buffer(4096);
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
    return n > 0 ? std::string(buffer.data(), static_cast<std::size_t>(n)) : std::string();
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

struct Message {
  Clock::time_point at;
  std::string text;
  [[nodiscard]] bool has(const std::string& line) const {
    return ("\n" + text + "\n").find("\n" + line) != std::string::npos;
  }
};

// fbpfd as systemd starts it: this environment plus NOTIFY_SOCKET and WATCHDOG_USEC.
pid_t spawn_fbpfd(const std::filesystem::path& config, const NotifySocket& notify) {
  std::vector<std::string> env = {"NOTIFY_SOCKET=" + notify.path().string(),
                                  "WATCHDOG_USEC=" + std::to_string(kWatchdogUsec)};
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view v(*e);
    if (!v.starts_with("NOTIFY_SOCKET=") && !v.starts_with("WATCHDOG_")) env.emplace_back(v);
  }
  std::vector<char*> envp;
  envp.reserve(env.size() + 1);
  for (std::string& e : env)
    envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string exe = kFbpfd, flag = "--config", file = config.string();
  std::vector<char*> argv = {exe.data(), flag.data(), file.data(), nullptr};
  const pid_t child = ::fork();
  if (child == 0) {
    ::execve(exe.c_str(), argv.data(), envp.data());
    ::_exit(127);
  }
  return child;
}

TEST(FbpfdNotify, ReadyStatusWatchdogWhileTheControlLoopStepsAndStoppingOnSigterm) {
  const SocketDir dir;
  const std::filesystem::path config = dir.path() / "fbpfd.toml";
  const std::string mocap_uri =
      "natnet://127.0.0.1:" + std::to_string(free_udp_port()) +
      "?local=127.0.0.1&multicast=239.255.42.78&data_port=" + std::to_string(free_udp_port());
  std::ofstream(config) << "[radio]\nuri = \"radio://0/80/2M/E7E7E7E7E7\"\n[mocap]\nuri = \""
                        << mocap_uri
                        << "\"\nserver_info_timeout_ms = 100\nserver_info_attempts = 1\n"
                           "[camera]\nuri = \"sim://"
                        << (dir.path() / "camera.sock").string() << "\"\n"
                        << test_daemon_table(dir.path() / "fbpfd.sock", "");
  const NotifySocket notify(dir.path() / "notify.sock");
  const pid_t child = spawn_fbpfd(config, notify);
  ASSERT_GT(child, 0);

  std::vector<Message> messages;
  const auto listen = [&](std::chrono::milliseconds span) {
    const auto until = Clock::now() + span;
    while (Clock::now() < until) {
      if (std::string m = notify.receive(); !m.empty()) {
        messages.push_back({Clock::now(), std::move(m)});
      }
    }
  };
  listen(std::chrono::milliseconds(4000));
  ASSERT_EQ(::kill(child, SIGTERM), 0);
  const std::size_t before_stop = messages.size();
  listen(std::chrono::milliseconds(1500));
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;

  std::string all;
  for (const Message& m : messages)
    all += "[" + m.text + "]\n";
  ASSERT_FALSE(messages.empty());
  // READY=1 with a status that says what is waited for.
  std::size_t ready = messages.size();
  for (std::size_t i = 0; i < messages.size(); ++i) {
    if (messages[i].has("READY=1")) {
      ready = i;
      break;
    }
  }
  ASSERT_LT(ready, before_stop) << all;
  EXPECT_TRUE(messages[ready].has("STATUS=")) << all;
  bool waiting_mocap = false;
  for (const Message& m : messages) {
    if (m.text.find("waiting for") != std::string::npos &&
        m.text.find("mocap " + mocap_uri) != std::string::npos) {
      waiting_mocap = true;
    }
  }
  EXPECT_TRUE(waiting_mocap) << all;
  // The control loop steps (idle) all along: fed at about a quarter of the interval.
  std::vector<Clock::time_point> feeds;
  for (std::size_t i = 0; i < before_stop; ++i) {
    if (messages[i].has("WATCHDOG=1")) feeds.push_back(messages[i].at);
  }
  ASSERT_GE(feeds.size(), 8U) << all;  // about 15 in 4 s
  for (std::size_t i = 1; i < feeds.size(); ++i) {
    const auto gap = std::chrono::duration_cast<std::chrono::milliseconds>(feeds[i] - feeds[i - 1]);
    EXPECT_LT(gap.count(), kWatchdogUsec / 1000) << "feeding " << i << " came late\n" << all;
    EXPECT_GE(gap.count(), kWatchdogUsec / 1000 / 4 - 20) << "feeding " << i << " too early";
  }
  bool stopping = false;
  for (std::size_t i = before_stop; i < messages.size(); ++i) {
    stopping = stopping || messages[i].has("STOPPING=1");
  }
  EXPECT_TRUE(stopping) << all;
}

TEST(FbpfdNotify, WithoutNotifySocketNothingIsSent) {
  ::unsetenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe): one thread
  const daemon::ServiceNotifier notifier;
  EXPECT_FALSE(notifier.active());
  EXPECT_EQ(notifier.watchdog_ns(), 0);
}

TEST(FbpfdNotify, TheWatchdogIsNotFedWhileTheControlCyclesStandStill) {
  const SocketDir dir;
  const NotifySocket notify(dir.path() / "notify.sock");
  // sd_notify reads NOTIFY_SOCKET at each call: set for the whole test.
  // NOLINTBEGIN(concurrency-mt-unsafe): the test's only thread
  ::setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "200000", 1);
  // NOLINTEND(concurrency-mt-unsafe)
  daemon::ServiceNotifier notifier;
  ASSERT_TRUE(notifier.active());
  ASSERT_EQ(notifier.watchdog_ns(), 200'000'000);
  const std::int64_t ms = 1'000'000;
  notifier.update(1000 * ms, 0, "starting");  // not stepped yet: status only
  EXPECT_EQ(notify.receive(), "STATUS=starting");
  EXPECT_EQ(notify.receive(), "");
  notifier.update(1050 * ms, 5, "");
  EXPECT_EQ(notify.receive(), "WATCHDOG=1");
  notifier.update(1080 * ms, 10, "");  // before a quarter of the interval
  EXPECT_EQ(notify.receive(), "");
  notifier.update(1100 * ms, 10, "");
  EXPECT_EQ(notify.receive(), "WATCHDOG=1");
  for (std::int64_t t = 1150; t < 2000; t += 50) {
    notifier.update(t * ms, 10, "");  // stuck: never fed again
  }
  EXPECT_EQ(notify.receive(), "");
  notifier.update(2000 * ms, 11, "");  // stepping again
  EXPECT_EQ(notify.receive(), "WATCHDOG=1");
  notifier.update(2010 * ms, 11, "starting");  // unchanged: not sent again
  EXPECT_EQ(notify.receive(), "");
  ::unsetenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe)
  ::unsetenv("WATCHDOG_USEC");  // NOLINT(concurrency-mt-unsafe)
}

// Everything the notify socket receives, stamped on arrival, from a thread of its own.
class NotifyRecorder {
 public:
  explicit NotifyRecorder(const NotifySocket& socket)
      : thread_([this, &socket](const std::stop_token& stop) {
          while (!stop.stop_requested()) {
            if (std::string m = socket.receive(); !m.empty()) {
              const std::lock_guard lock(mutex_);
              messages_.push_back({Clock::now(), std::move(m)});
            }
          }
        }) {}
  [[nodiscard]] std::vector<Message> messages() const {
    const std::lock_guard lock(mutex_);
    return messages_;
  }
  // Whether a message received in [from, to) holds `line` (or contains `text`, for STATUS=).
  [[nodiscard]] bool any(Clock::time_point from, Clock::time_point to,
                         const std::function<bool(const Message&)>& match) const {
    for (const Message& m : messages()) {
      if (m.at >= from && m.at < to && match(m)) return true;
    }
    return false;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Message> messages_;
  std::jthread thread_;  // last: stops (and joins) before the members it uses go
};

// fbpfd as systemd runs it, flying the live world (CRTP over UDP, NatNet on lo, the sim://
// camera): STATUS= in words while it navigates; the watchdog fed from the control thread's
// heartbeat only, so a control step that stalls (the test's fault hook) stops the feeding, and
// the vehicle's supervisor cuts the motors 2 s after the last setpoint (docs/daemon.md); fed again
// once the loop steps; STOPPING=1 at shutdown.
TEST(FbpfdNotify, FlyingTheStatusSaysWhereAndAStalledControlThreadStopsTheFeeding) {
  if (FBPF_THREAD_SANITIZER) GTEST_SKIP() << "real-time flight: not under TSan";
  const SocketDir dir;
  const NotifySocket notify(dir.path() / "notify.sock");
  constexpr int kWatchdogUsecFlight = 400'000;  // fed every 100 ms
  // NOLINTBEGIN(concurrency-mt-unsafe): set before any thread of the daemon starts
  ::setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  ::setenv("WATCHDOG_USEC", std::to_string(kWatchdogUsecFlight).c_str(), 1);
  // NOLINTEND(concurrency-mt-unsafe)
  auto started = world::LiveWorld::start(world_options(dir));
  ASSERT_TRUE(started) << started.error().message;
  const std::unique_ptr<world::LiveWorld> world = std::move(*started);
  std::atomic<bool> stall{false};
  std::atomic<bool> stalled{false};
  const NotifyRecorder recorder(notify);
  InProcessDaemon daemon(
      flight_config(world->radio_uri(), world->mocap_uri(), world->camera_uri(), dir), [&] {
        while (stall.load(std::memory_order_acquire)) {
          stalled.store(true, std::memory_order_release);
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
      });
  ASSERT_TRUE(daemon.daemon);
  Client client(daemon.socket());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(wait_until(
      [&] {
        const nlohmann::json s = status(client);
        return s["flight"].value("pose_valid", false) &&
               device(s, "camera").value("state", "") == "streaming" &&
               s["vision"].value("frames", 0) > 5;
      },
      30.0))
      << status(client).dump(2);
  take_off(client, *world);
  const Eigen::Vector2d goal = world->layout().goal_m;
  const nlohmann::json reply = command(
      client,
      {{"cmd", "goto"}, {"x", goal.x()}, {"y", goal.y()}, {"z", world->layout().flight_height_m}});
  ASSERT_TRUE(reply.value("ok", false)) << reply.dump();
  const auto says_navigating = [](const Message& m) {
    return m.text.find("STATUS=navigating to (") != std::string::npos &&
           m.text.find(" inliers") != std::string::npos;
  };
  EXPECT_TRUE(wait_until(
      [&] { return recorder.any(Clock::time_point::min(), Clock::now(), says_navigating); }, 10.0));
  const auto fed = [](const Message& m) { return m.has("WATCHDOG=1"); };
  const auto before = Clock::now();
  EXPECT_TRUE(wait_until([&] { return recorder.any(before, Clock::now(), fed); }, 2.0))
      << "not fed while flying";

  // The control thread stalls inside a step for 2.5 s.
  stall.store(true, std::memory_order_release);
  ASSERT_TRUE(wait_until([&] { return stalled.load(std::memory_order_acquire); }, 2.0));
  const auto stall_start = Clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const bool motors_cut = !world->truth(0).motors_on;
  const auto stall_end = Clock::now();
  stall.store(false, std::memory_order_release);
  // A feed already on its way when the step stalled may still arrive: a quarter interval's grace.
  const auto grace = std::chrono::microseconds(kWatchdogUsecFlight / 4 + 50'000);
  EXPECT_FALSE(recorder.any(stall_start + grace, stall_end, fed)) << "fed while the control "
                                                                     "thread stood still";
  EXPECT_TRUE(motors_cut) << "the simulated supervisor kept the motors on 2.5 s without a setpoint";
  EXPECT_TRUE(wait_until([&] { return recorder.any(stall_end, Clock::now(), fed); }, 2.0))
      << "not fed again once the control loop stepped";

  const nlohmann::json stopped = command(client, {{"cmd", "stop"}});
  EXPECT_TRUE(stopped.value("ok", false)) << stopped.dump();
  const auto shutdown = Clock::now();
  daemon.stop();
  EXPECT_TRUE(wait_until(
      [&] {
        return recorder.any(shutdown, Clock::now(),
                            [](const Message& m) { return m.has("STOPPING=1"); });
      },
      2.0));
  // NOLINTBEGIN(concurrency-mt-unsafe): the daemon's threads are joined
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  // NOLINTEND(concurrency-mt-unsafe)
}

TEST(FbpfdNotify, TheStatusNamesTheSummaryAndTheDevicesWaited) {
  const nlohmann::json status = {
      {"summary", "idle"},
      {"devices",
       {{{"kind", "radio"}, {"uri", "radio://0/80/2M"}, {"state", "streaming"}},
        {{"kind", "mocap"}, {"uri", "natnet://10.0.0.1:1510"}, {"state", "waiting"}},
        {{"kind", "camera"}, {"uri", "v4l2:///dev/video0"}, {"state", "waiting"}}}}};
  EXPECT_EQ(daemon::service_status(status),
            "idle; waiting for mocap natnet://10.0.0.1:1510, camera v4l2:///dev/video0");
  EXPECT_EQ(daemon::service_status({{"summary", "navigating to (3.50, 1.50), 94 inliers"}}),
            "navigating to (3.50, 1.50), 94 inliers");
}

}  // namespace
}  // namespace fbpf::test
