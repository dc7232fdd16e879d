// `fbpf natnet decode` on the real capture and on datagram files: the JSON shapes of issue 7.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/unit/natnet/fixture.hpp"

namespace {

using json = nlohmann::ordered_json;

struct ToolRun {
  int status = -1;
  std::vector<json> lines;
};

ToolRun run_fbpf(const std::string& args) {
  const std::string command =
      std::string(FBPF_BINARY_DIR "/daemon/fbpf/fbpf ") + args + " 2>/dev/null";
  ToolRun run;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), &pclose);
  if (!pipe) {
    return run;
  }
  std::string line;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe.get()) != nullptr) {
    line += buffer;
    if (!line.empty() && line.back() == '\n') {
      run.lines.push_back(json::parse(line));
      line.clear();
    }
  }
  run.status = pclose(pipe.release());
  return run;
}

TEST(NatNetTool, DecodeCaptureAsJsonLines) {
  const auto dir = fbpf::test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "traffic.pcapng");
  const ToolRun run = run_fbpf("natnet decode --json " + (dir / "traffic.pcapng").string());
  EXPECT_EQ(run.status, 0);
  ASSERT_EQ(run.lines.size(), 550U);
  int frames = 0;
  int server_infos = 0;
  for (const json& j : run.lines) {
    ASSERT_TRUE(j.contains("type")) << j.dump();
    EXPECT_NE(j["type"], "error") << j.dump();
    if (j["type"] == "frame") {
      ++frames;
      ASSERT_TRUE(j["frame"].is_number_integer());
      ASSERT_EQ(j["bodies"].size(), 1U);
      const json& body = j["bodies"][0];
      EXPECT_EQ(body["id"], 2);
      EXPECT_EQ(body["pos"].size(), 3U);
      EXPECT_EQ(body["quat"].size(), 4U);
      EXPECT_EQ(body["valid"], true);
      EXPECT_TRUE(body["error"].is_number());
      EXPECT_TRUE(j["timestamp"].is_number());
      EXPECT_TRUE(j["latency_ms"]["system"].is_number());
      EXPECT_TRUE(j["latency_ms"]["software"].is_number());
      if (j["frame"] == 162734) {
        EXPECT_NEAR(j["latency_ms"]["system"].get<double>(), 5.50, 0.005);
        EXPECT_NEAR(j["latency_ms"]["software"].get<double>(), 0.88, 0.005);
        EXPECT_NEAR(body["pos"][0].get<double>(), 0.1744466, 1e-6);
      }
    } else if (j["type"] == "server_info") {
      ++server_infos;
      EXPECT_EQ(j["app"], "Motive");
      EXPECT_EQ(j["app_version"], "2.1.0.0");
      EXPECT_EQ(j["natnet_version"], "3.0.0.0");
    }
  }
  EXPECT_EQ(frames, 518);
  EXPECT_EQ(server_infos, 2);
  // The first key is the type, as the issue writes the shapes.
  EXPECT_EQ(run.lines.front().begin().key(), "type");
}

TEST(NatNetTool, DatagramFilesAndForcedVersion) {
  const auto dir = fbpf::test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "mocapframe_packet_v3.bin");
  const std::string frame = (dir / "mocapframe_packet_v3.bin").string();
  // Without a server info or --natnet-version a frame cannot be parsed: an error, exit 1.
  ToolRun run = run_fbpf("natnet decode --json " + frame);
  EXPECT_NE(run.status, 0);
  ASSERT_EQ(run.lines.size(), 1U);
  EXPECT_EQ(run.lines[0]["type"], "error");
  run = run_fbpf("natnet decode --json --natnet-version 3.0 " + frame);
  EXPECT_EQ(run.status, 0);
  ASSERT_EQ(run.lines.size(), 1U);
  EXPECT_EQ(run.lines[0]["frame"], 162734);
  // The server info first teaches the version (and the clock, for latencies).
  run =
      run_fbpf("natnet decode --json " + (dir / "serverinfo_packet_v3.bin").string() + " " + frame);
  EXPECT_EQ(run.status, 0);
  ASSERT_EQ(run.lines.size(), 2U);
  EXPECT_EQ(run.lines[0]["type"], "server_info");
  EXPECT_EQ(run.lines[0]["clock_hz"], 3312787);
  EXPECT_NEAR(run.lines[1]["latency_ms"]["system"].get<double>(), 5.50, 0.005);
}

}  // namespace
