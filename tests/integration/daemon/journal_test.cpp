// fbpfd's journal sink (daemon/fbpfd/journal_sink.hpp) with the journal played by the test: the
// fields each of the daemon's kinds of line sends, the priorities `journalctl -p` filters on, the
// flight state carried along, the fallback to stderr, and JOURNAL_STREAM's check of stderr; then
// the fbpfd executable itself sending to a journald socket the test binds (as root).
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sched.h>
#include <spdlog/logger.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "daemon/fbpfd/journal_sink.hpp"

namespace fbpf::daemon {
namespace {

using Entry = std::map<std::string, std::string>;

// A logger whose sink "sends" into `sent` (one map per entry); `result` is what the send returns.
struct Journal {
  std::vector<Entry> sent;
  int result = 0;
  std::shared_ptr<spdlog::logger> logger = std::make_shared<spdlog::logger>(
      "test", std::make_shared<JournalSink>([this](const std::vector<std::string>& fields) {
        Entry entry;
        for (const std::string& field : fields) {
          const auto eq = field.find('=');
          EXPECT_NE(eq, std::string::npos) << field;
          EXPECT_FALSE(entry.contains(field.substr(0, eq))) << "twice: " << field;
          entry[field.substr(0, eq)] = field.substr(eq + 1);
        }
        sent.push_back(entry);
        return result;
      }));
  Journal() { logger->set_level(spdlog::level::trace); }
};

// One native-protocol datagram ("KEY=value\n" per field; fbpfd's values have no newline).
Entry parse_datagram(const std::string& datagram) {
  Entry entry;
  std::size_t start = 0;
  while (start < datagram.size()) {
    std::size_t end = datagram.find('\n', start);
    end = end == std::string::npos ? datagram.size() : end;
    const std::string field = datagram.substr(start, end - start);
    const auto eq = field.find('=');
    if (eq != std::string::npos) {
      entry[field.substr(0, eq)] = field.substr(eq + 1);
    }
    start = end + 1;
  }
  return entry;
}

constexpr int kNoNamespace = 77;
constexpr char kSeparator = '\x1e';

// In the child, in a mount namespace of its own (a tmpfs over /run, so the host's /run is
// untouched): binds /run/systemd/journal/socket, runs fbpfd with stderr a file JOURNAL_STREAM
// names, stops it with SIGTERM once it runs, and writes every datagram to `out`.
[[noreturn]] void play_journald(int out) {
  if (::unshare(CLONE_NEWNS) != 0 ||
      ::mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0 ||
      ::mount("tmpfs", "/run", "tmpfs", 0, "mode=0755") != 0) {
    ::_exit(kNoNamespace);
  }
  ::mkdir("/run/systemd", 0755);
  ::mkdir("/run/systemd/journal", 0755);
  const int journal = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::snprintf(address.sun_path, sizeof(address.sun_path), "/run/systemd/journal/socket");
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  if (::bind(journal, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    ::_exit(2);
  }
  const int err = ::open("/run/fbpfd.err", O_CREAT | O_WRONLY | O_TRUNC | O_CLOEXEC, 0644);
  struct stat st {};
  if (err < 0 || ::fstat(err, &st) != 0) {
    ::_exit(3);
  }
  const std::string stream = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  const pid_t fbpfd = ::fork();
  if (fbpfd == 0) {
    ::dup2(err, STDERR_FILENO);
    ::setenv("JOURNAL_STREAM", stream.c_str(), 1);
    ::execl(FBPF_BINARY_DIR "/daemon/fbpfd/fbpfd", "fbpfd", "--config",
            FBPF_SOURCE_DIR "/config/fbpf.toml", "--socket", "/run/fbpfd.sock", nullptr);
    ::_exit(4);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  bool stopping = false;
  std::string all;
  std::string buffer(65536, '\0');
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{.fd = journal, .events = POLLIN, .revents = 0};
    if (::poll(&p, 1, 100) == 1) {
      const ssize_t n = ::recv(journal, buffer.data(), buffer.size(), 0);
      if (n > 0) {
        const std::string datagram = buffer.substr(0, static_cast<std::size_t>(n));
        all += datagram + kSeparator;
        if (!stopping && datagram.find(" running: ") != std::string::npos) {
          ::kill(fbpfd, SIGTERM);
          stopping = true;
        }
        if (datagram.find("MESSAGE=fbpfd stopped") != std::string::npos) {
          break;
        }
      }
    }
  }
  ::kill(fbpfd, SIGKILL);
  ::waitpid(fbpfd, nullptr, 0);
  // What fbpfd wrote to stderr, after the entries (it should have sent them all instead).
  const int errors = ::open("/run/fbpfd.err", O_RDONLY);
  std::string text(65536, '\0');
  const ssize_t got = errors >= 0 ? ::read(errors, text.data(), text.size()) : 0;
  all += "STDERR=" + text.substr(0, got > 0 ? static_cast<std::size_t>(got) : 0);
  (void)::write(out, all.data(), all.size());
  ::_exit(0);
}

}  // namespace

// fbpfd under a journal: the lines of its start and stop arrive as entries with their fields,
// and none goes to stderr.
TEST(JournalEndToEnd, FbpfdSendsItsLinesToTheJournal) {
  if (::geteuid() != 0) {
    GTEST_SKIP() << "needs root (a mount namespace to bind journald's socket in)";
  }
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    play_journald(fds[1]);
  }
  ::close(fds[1]);
  std::string all;
  std::string chunk(65536, '\0');
  ssize_t n = 0;
  while ((n = ::read(fds[0], chunk.data(), chunk.size())) > 0) {
    all += chunk.substr(0, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == kNoNamespace) {
    GTEST_SKIP() << "no mount namespace here";
  }
  ASSERT_EQ(WEXITSTATUS(status), 0);
  const auto stderr_at = all.rfind("STDERR=");
  ASSERT_NE(stderr_at, std::string::npos);
  const std::string stderr_text = all.substr(stderr_at + 7);
  std::vector<Entry> entries;
  std::size_t start = 0;
  for (std::size_t end = all.find(kSeparator); end != std::string::npos && end < stderr_at;
       end = all.find(kSeparator, start)) {
    entries.push_back(parse_datagram(all.substr(start, end - start)));
    start = end + 1;
  }
  std::map<std::string, int> events;
  bool running = false;
  bool stopped = false;
  std::string state = "idle";
  for (const Entry& e : entries) {
    ASSERT_TRUE(e.contains("MESSAGE") && e.contains("PRIORITY") && e.contains("FBPF_STATE"));
    EXPECT_EQ(e.at("SYSLOG_IDENTIFIER"), "fbpfd");
    // The state as of the line: idle until a transition's line (SIGTERM on the ground stops
    // the motors: "flight: idle -> emergency (command)"), the transition's target from it on.
    const std::string& message = e.at("MESSAGE");
    if (const auto arrow = message.find(" -> ");
        message.starts_with("flight: ") && arrow != std::string::npos) {
      state = message.substr(arrow + 4, message.find(' ', arrow + 4) - arrow - 4);
      EXPECT_EQ(e.at("FBPF_EVENT"), "state");
    }
    EXPECT_EQ(e.at("FBPF_STATE"), state) << message;
    if (e.contains("FBPF_EVENT")) {
      ++events[e.at("FBPF_EVENT")];
    }
    if (e.at("MESSAGE").find(" running: command socket /run/fbpfd.sock") != std::string::npos) {
      running = true;
      EXPECT_EQ(e.at("PRIORITY"), "6");
      EXPECT_EQ(e.at("FBPF_EVENT"), "lifecycle");
    }
    stopped = stopped || e.at("MESSAGE") == "fbpfd stopped";
    EXPECT_EQ(stderr_text.find(e.at("MESSAGE")), std::string::npos)
        << "also on stderr: " << e.at("MESSAGE");
  }
  EXPECT_TRUE(running);
  EXPECT_TRUE(stopped);
  EXPECT_GE(events["thread"], 1);  // the threads' scheduling reports
  EXPECT_GE(events["memory"], 1);
  EXPECT_GE(events["lifecycle"], 2);
}

TEST(JournalSink, SendsMessagePriorityIdentifierAndState) {
  Journal j;
  j.logger->warn("mocap natnet://127.0.0.1: 3 malformed datagram(s) (message 7), counted");
  ASSERT_EQ(j.sent.size(), 1U);
  const Entry& e = j.sent[0];
  EXPECT_EQ(e.at("MESSAGE"),
            "mocap natnet://127.0.0.1: 3 malformed datagram(s) (message 7), counted");
  EXPECT_EQ(e.at("PRIORITY"), "4");
  EXPECT_EQ(e.at("SYSLOG_IDENTIFIER"), "fbpfd");
  EXPECT_EQ(e.at("FBPF_STATE"), "idle");
  EXPECT_EQ(e.at("FBPF_EVENT"), "device");
  EXPECT_EQ(e.at("FBPF_DEVICE"), "mocap");
}

TEST(JournalSink, PrioritiesAreSyslogs) {
  Journal j;
  j.logger->trace("a");
  j.logger->debug("b");
  j.logger->info("c");
  j.logger->warn("d");
  j.logger->error("e");
  j.logger->critical("f");
  ASSERT_EQ(j.sent.size(), 6U);
  std::vector<std::string> priorities;
  for (const Entry& e : j.sent) {
    priorities.push_back(e.at("PRIORITY"));
    EXPECT_FALSE(e.contains("FBPF_EVENT")) << e.at("MESSAGE");
  }
  EXPECT_EQ(priorities, (std::vector<std::string>{"7", "7", "6", "4", "3", "2"}));
}

// The state of every entry is the one the last transition reached, the transition's own included.
TEST(JournalSink, CarriesTheFlightStateOfEachLine) {
  Journal j;
  j.logger->info("command takeoff from uid 1000 (pid 42)");
  j.logger->info("flight: takeoff accepted");
  j.logger->info("flight: idle -> taking_off (command)");
  j.logger->info("flight: taking_off -> hovering (altitude_reached)");
  j.logger->warn("failsafe pose_stale raised: pose_timeout");
  j.logger->info("flight: hovering -> landing (failsafe)");
  j.logger->warn("flight: goto rejected: not_airborne");
  j.logger->info("failsafe pose_stale cleared");
  ASSERT_EQ(j.sent.size(), 8U);
  const std::vector<std::pair<std::string, std::string>> want = {
      {"command", "idle"},    {"command", "idle"},      {"state", "taking_off"},
      {"state", "hovering"},  {"failsafe", "hovering"}, {"state", "landing"},
      {"command", "landing"}, {"failsafe", "landing"}};
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(j.sent[i].at("FBPF_EVENT"), want[i].first) << j.sent[i].at("MESSAGE");
    EXPECT_EQ(j.sent[i].at("FBPF_STATE"), want[i].second) << j.sent[i].at("MESSAGE");
  }
  EXPECT_EQ(j.sent[4].at("FBPF_FAILSAFE"), "pose_stale");
  EXPECT_EQ(j.sent[7].at("FBPF_FAILSAFE"), "pose_stale");
  EXPECT_EQ(j.sent[4].at("PRIORITY"), "4");
}

TEST(JournalSink, NamesTheDaemonsSubjects) {
  const std::vector<std::pair<std::string, std::string>> lines = {
      {"failsafe geofence raised: outside_geofence", "failsafe"},
      {"flight: goal reached", "state"},
      {"flight: landing -> idle (landed)", "state"},
      {"set fbpf.lambda = 0.5 by uid 0 (pid 1)", "command"},
      {"command socket: group \"x\" does not exist: only root may send", "socket"},
      {"command socket /run/fbpf/fbpfd.sock: cannot give it group", "socket"},
      {"radio waiting: cannot open Crazyradio (retrying)", "device"},
      {"camera v4l2:///dev/video0: open", "device"},
      {"thread control: SCHED_FIFO 80", "thread"},
      {"memory: locked 120 MiB", "memory"},
      {"control: a step came late (more than max_step_gap after the previous one)", "control"},
      {"fbpfd 0.1.0 running: command socket /run/fbpf/fbpfd.sock", "lifecycle"},
      {"stopping: landed", "lifecycle"},
      {"fbpfd stopped", "lifecycle"},
      {"flight:", ""},
      {"", ""},
      {"something else", ""},
  };
  for (const auto& [line, event] : lines) {
    EXPECT_EQ(event_of(line), event) << line;
  }
}

// A journal that refuses the entry (journald gone): the line still goes out, on stderr, which
// systemd connects to the journal as well.
TEST(JournalSink, FallsBackToStderrWhenTheJournalRefuses) {
  Journal j;
  j.result = -2;
  testing::internal::CaptureStderr();
  j.logger->warn("failsafe vision_lost raised: too_few_inliers");
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(j.sent.size(), 1U);
  EXPECT_NE(err.find("failsafe vision_lost raised: too_few_inliers"), std::string::npos) << err;
  EXPECT_NE(err.find("warn"), std::string::npos) << err;
}

TEST(JournalStream, MatchesOnlyTheFileItNames) {
  std::string path = "/tmp/fbpf-journal-XXXXXX";
  const int fd = ::mkstemp(path.data());
  ASSERT_GE(fd, 0);
  ::unlink(path.c_str());
  struct stat st {};
  ASSERT_EQ(::fstat(fd, &st), 0);
  const std::string dev = std::to_string(st.st_dev);
  const std::string ino = std::to_string(st.st_ino);
  EXPECT_TRUE(journal_stream_matches((dev + ":" + ino).c_str(), fd));
  EXPECT_FALSE(journal_stream_matches((dev + ":" + std::to_string(st.st_ino + 1)).c_str(), fd));
  EXPECT_FALSE(journal_stream_matches((std::to_string(st.st_dev + 1) + ":" + ino).c_str(), fd));
  EXPECT_FALSE(journal_stream_matches(nullptr, fd));
  const std::vector<std::string> malformed = {"",
                                              ":",
                                              dev,
                                              dev + ":",
                                              ":" + ino,
                                              dev + ":" + ino + "x",
                                              dev + ":-" + ino,
                                              "x" + dev + ":" + ino,
                                              dev + ";" + ino};
  for (const std::string& bad : malformed) {
    EXPECT_FALSE(journal_stream_matches(bad.c_str(), fd)) << bad;
  }
  ::close(fd);
}

}  // namespace fbpf::daemon
