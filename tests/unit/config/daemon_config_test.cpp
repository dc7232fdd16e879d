// The [daemon] table: one sub-table per thread with its priority and CPU; defaults, the shipped
// file, range and unknown-key errors with file:line:key.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "daemon/common/config.hpp"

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
  const auto high = parse_config("[daemon.radio]\npriority = 100\n", "d.toml");
  ASSERT_FALSE(high);
  EXPECT_NE(high.error().message.find("d.toml:2: daemon.radio.priority"), std::string::npos)
      << high.error().message;
  const auto cpu = parse_config("[daemon.capture]\n\ncpu = -2\n", "d.toml");
  ASSERT_FALSE(cpu);
  EXPECT_NE(cpu.error().message.find("d.toml:3: daemon.capture.cpu"), std::string::npos)
      << cpu.error().message;
  const auto type = parse_config("[daemon.mocap]\ncpu = \"1\"\n", "d.toml");
  ASSERT_FALSE(type);
  EXPECT_NE(type.error().message.find("daemon.mocap.cpu"), std::string::npos)
      << type.error().message;
  const auto unknown_key = parse_config("[daemon.control]\nnice = 5\n", "d.toml");
  ASSERT_FALSE(unknown_key);
  EXPECT_NE(unknown_key.error().message.find("d.toml:2: daemon.control.nice"), std::string::npos)
      << unknown_key.error().message;
  const auto unknown_thread = parse_config("[daemon.gui]\npriority = 1\n", "d.toml");
  ASSERT_FALSE(unknown_thread);
  EXPECT_NE(unknown_thread.error().message.find("daemon.gui"), std::string::npos)
      << unknown_thread.error().message;
}

}  // namespace
}  // namespace fbpf::config
