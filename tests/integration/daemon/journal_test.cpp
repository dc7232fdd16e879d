// fbpfd's journal sink (daemon/fbpfd/journal_sink.hpp) with the journal played by the test: the
// fields each of the daemon's kinds of line sends, the priorities `journalctl -p` filters on, the
// flight state carried along, the fallback to stderr, and JOURNAL_STREAM's check of stderr.
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/logger.h>
#include <sys/stat.h>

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

}  // namespace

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
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  const int fd = ::fileno(file);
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
  std::fclose(file);
}

}  // namespace fbpf::daemon
