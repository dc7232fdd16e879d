// `fbpf natnet decode` on the real capture, on datagram files and on captures of datagrams above
// the MTU: the JSON shapes of issue 7, the IPv4 fragments of issue 19.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "core/proto/natnet/encode.hpp"
#include "tests/support/pcap_writer.hpp"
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

// issue 18: a server info whose name is not UTF-8 (any byte may come from the wire) is printed
// with the name filtered, and the datagrams after it are still decoded.
TEST(NatNetTool, ANameThatIsNotUtf8IsFilteredNotFatal) {
  const auto dir = fbpf::test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "serverinfo_packet_v3.bin");
  std::vector<std::uint8_t> info = fbpf::test::read_bytes(dir / "serverinfo_packet_v3.bin");
  ASSERT_GT(info.size(), 10U);
  // The app name starts after the 4-byte header ("Motive"): make it invalid UTF-8.
  ASSERT_EQ(info[4], 'M');
  info[4] = 0xFF;
  info[5] = 0xC3;
  const auto path = std::filesystem::temp_directory_path() /
                    ("fbpf-natnet-badname-" + std::to_string(::getpid()) + ".bin");
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(std::fwrite(info.data(), 1, info.size(), f), info.size());
    std::fclose(f);
  }
  const ToolRun run = run_fbpf("natnet decode --json " + path.string() + " " +
                               (dir / "mocapframe_packet_v3.bin").string());
  std::filesystem::remove(path);
  EXPECT_EQ(run.status, 0);
  ASSERT_EQ(run.lines.size(), 2U);
  EXPECT_EQ(run.lines[0]["type"], "server_info");
  EXPECT_EQ(run.lines[0]["app"], "??tive");
  EXPECT_EQ(run.lines[1]["frame"], 162734);
}

// Model definitions and a frame above the MTU, as Motive sends them on a 1500-byte link: IPv4
// fragments, here out of order. Each is decoded once whole (issue 19, point 4).
TEST(NatNetTool, DecodeReassemblesFragmentedDatagrams) {
  namespace proto = fbpf::core::proto::natnet;
  const proto::Version version{4, 2, 0, 0};
  constexpr int kBodies = 40;
  std::vector<std::string> names;
  for (int i = 0; i < kBodies; ++i) {
    names.push_back("Crazyflie_" + std::to_string(i) + std::string(40, 'x'));
  }
  proto::ModelDefinitions models;
  for (int i = 0; i < kBodies; ++i) {
    proto::RigidBodyDescription body;
    body.name = names[static_cast<std::size_t>(i)];
    body.id = i + 1;
    models.rigid_bodies.push_back(body);
    models.order.push_back({proto::DescriptionType::kRigidBody, static_cast<std::uint32_t>(i)});
  }
  proto::Datagram definitions;
  ASSERT_TRUE(proto::encode_model_definitions(definitions, version, models));
  proto::FrameOfData frame;
  frame.frame_number = 4242;
  for (int i = 0; i < 30; ++i) {
    proto::RigidBody body;
    body.id = i + 1;
    frame.rigid_bodies.push_back(body);
  }
  for (int i = 0; i < 150; ++i) {
    frame.labeled_markers.push_back(proto::LabeledMarker{});
  }
  proto::Datagram frame_bytes;
  ASSERT_TRUE(proto::encode_frame(frame_bytes, version, frame));
  ASSERT_GT(definitions.size(), 1500U);
  ASSERT_GT(frame_bytes.size(), 1500U);
  auto d = fbpf::test::fragment(7, fbpf::test::udp_datagram(1510, 50000, definitions));
  auto f = fbpf::test::fragment(8, fbpf::test::udp_datagram(1510, 1511, frame_bytes));
  ASSERT_GE(d.size(), 2U);
  ASSERT_GE(f.size(), 2U);
  std::vector<fbpf::test::Bytes> packets(d.rbegin(), d.rend());  // last fragment first
  packets.insert(packets.end(), f.begin(), f.end());
  std::swap(packets[packets.size() - 1], packets[packets.size() - 2]);
  const auto path = std::filesystem::temp_directory_path() /
                    ("fbpf-natnet-fragments-" + std::to_string(::getpid()) + ".pcap");
  ASSERT_TRUE(fbpf::test::write_pcap(path.string(), packets));
  const ToolRun run = run_fbpf("natnet decode --json --natnet-version 4.2 " + path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(run.status, 0);
  ASSERT_EQ(run.lines.size(), 2U);
  EXPECT_EQ(run.lines[0]["type"], "model_def");
  ASSERT_EQ(run.lines[0]["rigid_bodies"].size(), static_cast<std::size_t>(kBodies));
  EXPECT_EQ(run.lines[0]["rigid_bodies"][39]["name"], names[39]);
  EXPECT_EQ(run.lines[1]["type"], "frame");
  EXPECT_EQ(run.lines[1]["frame"], 4242);
  EXPECT_EQ(run.lines[1]["bodies"].size(), 30U);
  EXPECT_EQ(run.lines[1]["labeled_markers"], 150);
}

// `natnet listen --config` takes the [mocap] URI and timings (issue 19, point 4); with no server
// the error names the flag that runs without one.
TEST(NatNetTool, ListenTakesTheConfigsMocapAndNamesTheFlag) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("fbpf-natnet-listen-" + std::to_string(::getpid()) + ".toml");
  // Port 9 (discard) on loopback: nobody answers.
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs(
      "[mocap]\nuri = \"natnet://localhost:9?local=127.0.0.1\"\nserver_info_timeout_ms = 20\n"
      "server_info_attempts = 1\n",
      f);
  std::fclose(f);
  const std::string command = std::string(FBPF_BINARY_DIR "/daemon/fbpf/fbpf") +
                              " natnet listen --count 1 --config " + path.string() + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), &pclose);
  ASSERT_TRUE(pipe);
  std::string out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe.get()) != nullptr) {
    out += buffer;
  }
  const int status = pclose(pipe.release());
  std::filesystem::remove(path);
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;
  EXPECT_NE(out.find("no server info from localhost:9 after 1 attempts"), std::string::npos) << out;
  EXPECT_NE(out.find("--natnet-version"), std::string::npos) << out;
  EXPECT_EQ(out.find("set natnet_version"), std::string::npos) << out;
}

}  // namespace
