// The [daemon] table: one sub-table per thread with its priority and CPU; defaults, the shipped
// file, range and unknown-key errors with file:line:key.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "daemon/common/config.hpp"
#include "tests/support/config_errors.hpp"

namespace fbpf::config {
namespace {

TEST(DaemonConfig, DefaultsSuitAFourCoreLaptopAndMatchTheShippedFile) {
  const auto c = parse_config("", "empty.toml");
  ASSERT_TRUE(c) << c.error().message;
  const DaemonConfig& d = c->daemon;
  // Control highest; every RT thread below 99 (shared with the kernel's migration threads).
  for (const auto* t : {&d.capture, &d.vision, &d.radio, &d.mocap, &d.command, &d.log}) {
    EXPECT_LT(t->fifo_priority, d.control.fifo_priority) << t->name;
    EXPECT_LT(t->cpu, 4) << t->name;
  }
  EXPECT_LT(d.control.fifo_priority, 99);
  EXPECT_EQ(d.command.fifo_priority, 0);
  EXPECT_EQ(d.log.cpu, -1);
  EXPECT_EQ(d.radio.name, "radio");
  const auto shipped = load_config(std::filesystem::path(FBPF_SOURCE_DIR) / "config" / "fbpf.toml");
  ASSERT_TRUE(shipped) << shipped.error().message;
  const DaemonConfig& s = shipped->daemon;
  const std::pair<const drivers::platform::ThreadOptions*, const drivers::platform::ThreadOptions*>
      pairs[] = {{&s.capture, &d.capture}, {&s.vision, &d.vision}, {&s.control, &d.control},
                 {&s.radio, &d.radio},     {&s.mocap, &d.mocap},   {&s.command, &d.command},
                 {&s.log, &d.log}};
  for (const auto& [file, defaults] : pairs) {
    EXPECT_EQ(file->fifo_priority, defaults->fifo_priority) << defaults->name;
    EXPECT_EQ(file->cpu, defaults->cpu) << defaults->name;
  }
}

TEST(DaemonConfig, TheFlightLogDirectoryIsAutoByDefaultAndNeverEmpty) {
  EXPECT_EQ(DaemonConfig{}.log_dir, "auto");
  const auto shipped = load_config(std::filesystem::path(FBPF_SOURCE_DIR) / "config" / "fbpf.toml");
  ASSERT_TRUE(shipped) << shipped.error().message;
  EXPECT_EQ(shipped->daemon.log_dir, "auto");
  const auto set = parse_config("[daemon]\nlog_dir = \"/var/tmp/flights\"\n", "t.toml");
  ASSERT_TRUE(set) << set.error().message;
  EXPECT_EQ(set->daemon.log_dir, "/var/tmp/flights");
  const auto empty = parse_config("[daemon]\nlog_dir = \"\"\n", "t.toml");
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("log_dir"), std::string::npos) << empty.error().message;
}

TEST(DaemonConfig, ReadsEveryThreadsPriorityAndCpu) {
  const auto c = parse_config(R"([daemon.control]
priority = 90
cpu = 3
[daemon.vision]
priority = 0
[daemon.log]
cpu = 0
)",
                              "d.toml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->daemon.control.fifo_priority, 90);
  EXPECT_EQ(c->daemon.control.cpu, 3);
  EXPECT_EQ(c->daemon.vision.fifo_priority, 0);
  EXPECT_EQ(c->daemon.vision.cpu, DaemonConfig{}.vision.cpu) << "an absent key keeps its default";
  EXPECT_EQ(c->daemon.log.cpu, 0);
}

TEST(DaemonConfig, ErrorsNameTheFileLineAndKey) {
  using testing::expect_error_naming;
  expect_error_naming("[daemon.radio]\npriority = 100\n", "cfg.toml:2: daemon.radio.priority");
  expect_error_naming("[daemon.capture]\n\ncpu = -2\n", "cfg.toml:3: daemon.capture.cpu");
  expect_error_naming("[daemon.mocap]\ncpu = \"1\"\n", "daemon.mocap.cpu");
  // An unknown key, an unknown thread.
  expect_error_naming("[daemon.control]\nnice = 5\n", "cfg.toml:2: daemon.control.nice");
  expect_error_naming("[daemon.gui]\npriority = 1\n", "daemon.gui");
}

}  // namespace
}  // namespace fbpf::config
