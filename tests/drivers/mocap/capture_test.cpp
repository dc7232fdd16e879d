// The real capture: every frame of traffic.pcapng decodes, with the version from the capture's
// own server info, and the latencies match what the vendor's SampleClient printed.
#include <fstream>
#include <map>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "drivers/mocap/natnet/capture_file.hpp"
#include "tests/unit/natnet/fixture.hpp"

namespace fbpf::drivers::mocap::natnet {
namespace {

namespace proto = core::proto::natnet;

struct Printed {
  double software_ms = 0.0;
  double system_ms = 0.0;
};

// FrameID → the latencies the SampleClient printed for it.
std::map<int, Printed> read_sample_client_output(const std::filesystem::path& path) {
  std::ifstream file(path);
  std::map<int, Printed> out;
  std::string line;
  int frame = -1;
  // "FrameID : 162734", "Software latency : 0.88 milliseconds", "System latency : 5.50 ...".
  const auto value_after = [&](std::string_view prefix) {
    return std::stod(line.substr(prefix.size()));
  };
  while (std::getline(file, line)) {
    if (line.rfind("FrameID : ", 0) == 0) {
      frame = static_cast<int>(value_after("FrameID : "));
    } else if (frame >= 0 && line.rfind("Software latency : ", 0) == 0) {
      out[frame].software_ms = value_after("Software latency : ");
    } else if (frame >= 0 && line.rfind("System latency : ", 0) == 0) {
      out[frame].system_ms = value_after("System latency : ");
    }
  }
  return out;
}

TEST(NatNetCapture, EveryDatagramOfThePcapngDecodes) {
  const auto dir = test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "traffic.pcapng");
  FBPF_REQUIRE_FIXTURE(dir / "SampleClient_output.txt");
  const auto printed = read_sample_client_output(dir / "SampleClient_output.txt");
  ASSERT_EQ(printed.size(), 251U);

  proto::Version version;
  std::uint64_t frequency_hz = 0;
  std::map<std::string, int> kinds;
  int frames = 0;
  int matched = 0;
  int previous = -1;
  int gaps = 0;
  proto::FrameOfData frame;
  proto::ModelDefinitions models;
  auto stats = read_udp_capture((dir / "traffic.pcapng").string(), [&](const UdpDatagram& d) {
    const auto header = proto::decode_header(d.payload);
    ASSERT_TRUE(header) << proto::to_string(header.error());
    const std::string kind = proto::message_name(header->id);
    ++kinds[kind];
    if (kind == "server_info") {
      proto::ServerInfo info;
      ASSERT_TRUE(proto::decode_server_info(d.payload, info));
      version = info.natnet_version;
      frequency_hz = info.clock_frequency_hz;
    } else if (kind == "model_def") {
      ASSERT_TRUE(version.known());
      const auto ok = proto::decode_model_definitions(d.payload, version, models);
      ASSERT_TRUE(ok) << proto::to_string(ok.error());
      EXPECT_NE(models.rigid_body_by_name("RaceQuad"), nullptr);
    } else if (kind == "frame") {
      ASSERT_TRUE(version.known()) << "a frame before any server info";
      EXPECT_EQ(d.destination_port, 1511);
      EXPECT_EQ(ipv4_to_string(d.destination_ip), "239.255.42.99");
      const auto ok = proto::decode_frame(d.payload, version, frame);
      ASSERT_TRUE(ok) << "frame " << frames << ": " << proto::to_string(ok.error());
      ++frames;
      ASSERT_EQ(frame.rigid_bodies.size(), 1U);
      EXPECT_EQ(frame.rigid_bodies[0].id, 2);
      EXPECT_TRUE(frame.rigid_bodies[0].tracking_valid());
      if (previous >= 0 && frame.frame_number != previous + 1) {
        ++gaps;
      }
      previous = frame.frame_number;
      const auto it = printed.find(frame.frame_number);
      if (it != printed.end()) {
        ++matched;
        const proto::FrameLatency latency = proto::frame_latency(frame, frequency_hz);
        ASSERT_TRUE(latency.system_valid && latency.software_valid);
        // The SampleClient printed with %.2f.
        EXPECT_NEAR(latency.software_s * 1e3, it->second.software_ms, 0.005 + 1e-9)
            << "frame " << frame.frame_number;
        EXPECT_NEAR(latency.system_s * 1e3, it->second.system_ms, 0.005 + 1e-9)
            << "frame " << frame.frame_number;
      }
    } else if (kind == "echo_response") {
      proto::EchoResponse echo;
      EXPECT_TRUE(proto::decode_echo_response(d.payload, echo));
    } else if (kind == "echo_request") {
      std::uint64_t stamp = 0;
      EXPECT_TRUE(proto::decode_echo_request(d.payload, stamp));
    } else if (kind == "connect" || kind == "discovery") {
      proto::ConnectRequest request;
      EXPECT_TRUE(proto::decode_connect(d.payload, request));
    } else if (kind == "request") {
      std::string_view command;
      EXPECT_TRUE(proto::decode_request(d.payload, command));
    } else if (kind == "response") {
      proto::Response response;
      EXPECT_TRUE(proto::decode_response(d.payload, response));
    }
  });
  ASSERT_TRUE(stats) << stats.error().message;
  EXPECT_EQ(stats->udp, 550U);
  EXPECT_EQ(frames, 518);
  EXPECT_EQ(matched, 251) << "every frame the SampleClient printed is in the capture";
  EXPECT_EQ(gaps, 0);
  EXPECT_EQ(version, (proto::Version{3, 0, 0, 0}));
  EXPECT_EQ(frequency_hz, 3312787U);
  EXPECT_EQ(kinds["discovery"], 1);
  EXPECT_EQ(kinds["connect"], 1);
  EXPECT_EQ(kinds["server_info"], 2);
  EXPECT_EQ(kinds["request"], 4);
  EXPECT_EQ(kinds["unrecognized_request"], 1);
  EXPECT_EQ(kinds["echo_request"], 9);
  EXPECT_EQ(kinds["echo_response"], 9);
  EXPECT_EQ(kinds["request_model_def"], 1);
  EXPECT_EQ(kinds["model_def"], 1);
}

TEST(NatNetCapture, MissingFileIsAnError) {
  auto stats = read_udp_capture("/nonexistent/capture.pcapng", [](const UdpDatagram&) {});
  ASSERT_FALSE(stats);
  EXPECT_NE(stats.error().message.find("/nonexistent/capture.pcapng"), std::string::npos);
}

}  // namespace
}  // namespace fbpf::drivers::mocap::natnet
