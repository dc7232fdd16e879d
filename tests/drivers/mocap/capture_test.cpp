// The real capture: every frame of traffic.pcapng decodes, with the version from the capture's
// own server info, and the latencies match what the vendor's SampleClient printed.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "drivers/mocap/natnet/capture_file.hpp"
#include "tests/support/pcap_writer.hpp"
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

// The datagrams of a capture written by the test, with the reader's counts.
struct Read {
  std::vector<test::Bytes> payloads;
  std::vector<std::uint16_t> ports;
  CaptureStats stats;
};

Read read_frames(const std::vector<test::Bytes>& frames, const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("fbpf_capture_test_" + name + std::to_string(::getpid()) + ".pcap");
  EXPECT_TRUE(test::write_pcap(path.string(), frames));
  Read read;
  auto stats = read_udp_capture(path.string(), [&](const UdpDatagram& d) {
    read.payloads.emplace_back(d.payload.begin(), d.payload.end());
    read.ports.push_back(d.destination_port);
  });
  std::filesystem::remove(path);
  EXPECT_TRUE(stats) << stats.error().message;
  if (stats) {
    read.stats = *stats;
  }
  return read;
}

test::Bytes pattern(std::size_t bytes, std::uint8_t salt) {
  test::Bytes out(bytes);
  for (std::size_t i = 0; i < bytes; ++i) {
    out[i] = static_cast<std::uint8_t>(i * 7 + salt);
  }
  return out;
}

// Frames and model definitions above the MTU arrive as IPv4 fragments (issue 19, point 4): they
// are reassembled whatever their order, interleaved with other datagrams, and delivered when
// the last missing piece arrives.
TEST(NatNetCapture, FragmentedDatagramsAreReassembledInAnyOrder) {
  const test::Bytes a = pattern(4000, 1);
  const test::Bytes b = pattern(100, 2);
  const test::Bytes c = pattern(3000, 3);
  const auto fa = test::fragment(1, test::udp_datagram(1510, 1511, a));
  const auto fb = test::fragment(2, test::udp_datagram(1510, 1512, b));
  const auto fc = test::fragment(3, test::udp_datagram(1510, 1513, c));
  ASSERT_EQ(fa.size(), 3U);
  ASSERT_EQ(fb.size(), 1U);
  ASSERT_EQ(fc.size(), 3U);
  const Read read = read_frames({fa[2], fc[0], fb[0], fa[0], fc[1], fa[1], fc[2]}, "order");
  ASSERT_EQ(read.payloads.size(), 3U);
  EXPECT_EQ(read.payloads[0], b);
  EXPECT_EQ(read.payloads[1], a);
  EXPECT_EQ(read.payloads[2], c);
  EXPECT_EQ(read.ports, (std::vector<std::uint16_t>{1512, 1511, 1513}));
  EXPECT_EQ(read.stats.packets, 7U);
  EXPECT_EQ(read.stats.udp, 3U);
  EXPECT_EQ(read.stats.fragments, 6U);
  EXPECT_EQ(read.stats.reassembled, 2U);
  EXPECT_EQ(read.stats.skipped, 0U);
  EXPECT_EQ(read.stats.malformed, 0U);
  EXPECT_EQ(read.stats.incomplete, 0U);
}

// Bad fragments drop their datagram and are counted; the capture goes on.
TEST(NatNetCapture, MalformedFragmentsAreCountedNotDelivered) {
  const test::Bytes big = test::udp_datagram(1510, 1511, pattern(4000, 4));
  const std::uint8_t* p = big.data();
  const test::Bytes good = pattern(64, 5);
  const Read read = read_frames(
      {
          // Overlap: 0..1480 then 8..1488; the last fragment after it is ignored.
          test::ipv4_frame(10, 0, true, p, 1480),
          test::ipv4_frame(10, 8, true, p, 1480),
          test::ipv4_frame(10, 2960, false, p, 100),
          // Past 65535 bytes.
          test::ipv4_frame(11, 8191 * 8, false, p, 100),
          // A fragment before the last whose length is not a multiple of 8.
          test::ipv4_frame(12, 0, true, p, 1001),
          // A last fragment ending before bytes already received.
          test::ipv4_frame(14, 1480, true, p, 1480),
          test::ipv4_frame(14, 8, false, p, 8),
          // An empty fragment that says more follow.
          test::ipv4_frame(15, 0, true, p, 0),
          // A first fragment whose others never come.
          test::ipv4_frame(13, 0, true, p, 1480),
          // Reassembled, but its UDP length says more than arrived.
          test::ipv4_frame(16, 0, true, p, 8),
          test::ipv4_frame(16, 8, false, p + 8, 8),
          test::fragment(20, test::udp_datagram(1510, 1511, good))[0],
      },
      "malformed");
  ASSERT_EQ(read.payloads.size(), 1U);
  EXPECT_EQ(read.payloads[0], good);
  EXPECT_EQ(read.stats.malformed, 5U);
  EXPECT_EQ(read.stats.incomplete, 1U);
  EXPECT_EQ(read.stats.reassembled, 1U);
  EXPECT_EQ(read.stats.skipped, 1U) << "the reassembled datagram with a bad UDP length";
  EXPECT_EQ(read.stats.udp, 1U);
}

// Fragments whose datagrams never complete hold at most kMaxPendingDatagrams buffers.
TEST(NatNetCapture, PendingDatagramsAreBounded) {
  const test::Bytes big = test::udp_datagram(1510, 1511, pattern(1480, 6));
  std::vector<test::Bytes> frames;
  const std::size_t lone = kMaxPendingDatagrams + 6;
  for (std::size_t id = 0; id < lone; ++id) {
    frames.push_back(test::ipv4_frame(static_cast<std::uint16_t>(id), 0, true, big.data(), 1480));
  }
  // The first datagram's second half: its first half was pushed out, so it never completes.
  frames.push_back(test::ipv4_frame(0, 1480, false, big.data(), 8));
  const Read read = read_frames(frames, "bounded");
  EXPECT_TRUE(read.payloads.empty());
  EXPECT_EQ(read.stats.incomplete, lone + 1);
  EXPECT_EQ(read.stats.malformed, 0U);
}

}  // namespace
}  // namespace fbpf::drivers::mocap::natnet
