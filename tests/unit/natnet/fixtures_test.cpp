// Every single-message fixture of the real Motive 2.1 / NatNet 3.0 capture decodes to the
// values its README lists.
#include <gtest/gtest.h>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "tests/unit/natnet/fixture.hpp"

namespace fbpf::core::proto::natnet {
namespace {

using test::natnet_fixture_dir;
using test::read_bytes;

constexpr Version kV30{3, 0, 0, 0};

std::vector<std::uint8_t> fixture(const char* name) {
  return read_bytes(natnet_fixture_dir() / name);
}

// `bytes` decoded as NatNet 3.0 by `decode` into `out` (whose names point into `bytes`).
template <class Out>
::testing::AssertionResult decodes_v30(DecodeResult (*decode)(Bytes, const Version&, Out&),
                                       const std::vector<std::uint8_t>& bytes, Out& out) {
  const auto ok = decode(bytes, kV30, out);
  if (!ok) {
    return ::testing::AssertionFailure() << to_string(ok.error());
  }
  return ::testing::AssertionSuccess();
}

TEST(NatNetFixtures, ServerInfo) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "serverinfo_packet_v3.bin");
  const auto bytes = fixture("serverinfo_packet_v3.bin");
  ASSERT_EQ(bytes.size(), 283U);
  ServerInfo info;
  const auto ok = decode_server_info(bytes, info);
  ASSERT_TRUE(ok) << to_string(ok.error());
  EXPECT_EQ(info.app_name, "Motive");
  EXPECT_EQ(to_string(info.app_version), "2.1.0.0");
  EXPECT_EQ(to_string(info.natnet_version), "3.0.0.0");
  EXPECT_TRUE(info.connection_info_valid);
  EXPECT_EQ(info.clock_frequency_hz, 3312787U);
  EXPECT_EQ(info.data_port, 1511);
  EXPECT_TRUE(info.multicast);
  EXPECT_EQ(info.multicast_group[0], 239);
  EXPECT_EQ(info.multicast_group[1], 255);
  EXPECT_EQ(info.multicast_group[2], 42);
  EXPECT_EQ(info.multicast_group[3], 99);
  // The README: bytes after the name's NUL are garbage (and must not leak into the name).
  bool garbage = false;
  for (std::size_t i = 4 + 7; i < 4 + 256; ++i) {
    garbage = garbage || bytes[i] != 0;
  }
  EXPECT_TRUE(garbage) << "the fixture should carry junk after the name";
}

TEST(NatNetFixtures, Frame) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "mocapframe_packet_v3.bin");
  const auto bytes = fixture("mocapframe_packet_v3.bin");
  FrameOfData f;
  ASSERT_TRUE(decodes_v30(decode_frame, bytes, f));
  EXPECT_EQ(f.frame_number, 162734);
  EXPECT_EQ(f.marker_sets.size(), 0U);
  EXPECT_EQ(f.legacy_markers.size(), 5U);
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  const RigidBody& rb = f.rigid_bodies[0];
  EXPECT_EQ(rb.id, 2);
  EXPECT_FLOAT_EQ(rb.position_m.x, 0.1744466F);
  EXPECT_FLOAT_EQ(rb.position_m.y, 1.4471314F);
  EXPECT_FLOAT_EQ(rb.position_m.z, -0.7343040F);
  EXPECT_FLOAT_EQ(rb.orientation.x, -0.05459423F);
  EXPECT_FLOAT_EQ(rb.orientation.y, 0.5099482F);
  EXPECT_FLOAT_EQ(rb.orientation.z, 0.04370357F);
  EXPECT_FLOAT_EQ(rb.orientation.w, -0.8573577F);
  EXPECT_FLOAT_EQ(rb.mean_error_m, 0.0005152203F);
  EXPECT_TRUE(rb.tracking_valid());
  EXPECT_EQ(f.skeletons.size(), 0U);
  ASSERT_EQ(f.labeled_markers.size(), 6U);
  const LabeledMarker& first = f.labeled_markers[0];
  EXPECT_EQ(first.model_id(), 2);
  EXPECT_EQ(first.marker_index(), 1);
  EXPECT_FLOAT_EQ(first.position_m.x, 0.1272162F);
  EXPECT_FLOAT_EQ(first.position_m.y, 1.5050275F);
  EXPECT_FLOAT_EQ(first.position_m.z, -0.8858284F);
  EXPECT_FLOAT_EQ(first.size_m, 0.02143982F);
  EXPECT_EQ(first.params, 10);
  EXPECT_TRUE(first.point_cloud_solved());
  EXPECT_TRUE(first.has_model());
  EXPECT_FALSE(first.occluded());
  EXPECT_FLOAT_EQ(first.residual_m, 0.0002074828F);
  const LabeledMarker& last = f.labeled_markers[5];
  EXPECT_EQ(last.model_id(), 0);
  EXPECT_EQ(last.marker_index(), 50007);
  EXPECT_EQ(last.params, 18);
  EXPECT_TRUE(last.unlabeled());
  EXPECT_EQ(f.force_plates.size(), 0U);
  EXPECT_EQ(f.devices.size(), 0U);
  EXPECT_EQ(f.timecode, 0U);
  EXPECT_EQ(f.timecode_subframe, 0U);
  EXPECT_NEAR(f.timestamp_s, 1356.1167, 1e-4);
  EXPECT_EQ(f.mid_exposure_ticks, 1416497730518U);
  EXPECT_EQ(f.data_received_ticks, 1416497745808U);
  EXPECT_EQ(f.transmit_ticks, 1416497748722U);
  EXPECT_EQ(f.params, 0);
  EXPECT_FALSE(f.truncated);
  const FrameLatency latency = frame_latency(f, 3312787);
  ASSERT_TRUE(latency.system_valid);
  ASSERT_TRUE(latency.software_valid);
  EXPECT_NEAR(latency.system_s * 1e3, 5.50, 0.005);
  EXPECT_NEAR(latency.software_s * 1e3, 0.88, 0.005);
}

TEST(NatNetFixtures, OccludedFrame) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "mocapframe_packet_occluded_v3.bin");
  const auto bytes = fixture("mocapframe_packet_occluded_v3.bin");
  FrameOfData f;
  ASSERT_TRUE(decodes_v30(decode_frame, bytes, f));
  ASSERT_EQ(f.marker_sets.size(), 2U);
  EXPECT_EQ(f.marker_sets[0].name, "FakeTree");
  EXPECT_EQ(f.marker_sets[1].name, "all");
  ASSERT_EQ(f.rigid_bodies.size(), 1U);
  EXPECT_EQ(f.rigid_bodies[0].id, 7);
  bool occluded = false;
  for (const LabeledMarker& m : f.labeled_markers) {
    if (m.params == 11) {
      occluded = m.occluded();
    }
  }
  EXPECT_TRUE(occluded) << "a labeled marker with params 11 (occluded)";
}

TEST(NatNetFixtures, ModelDefinitions) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "modeldef_packet_v3.bin");
  const auto bytes = fixture("modeldef_packet_v3.bin");
  ModelDefinitions m;
  ASSERT_TRUE(decodes_v30(decode_model_definitions, bytes, m));
  ASSERT_EQ(m.order.size(), 3U);
  EXPECT_EQ(m.order[0].type, DescriptionType::kRigidBody);
  EXPECT_EQ(m.order[1].type, DescriptionType::kMarkerSet);
  EXPECT_EQ(m.order[2].type, DescriptionType::kMarkerSet);
  ASSERT_EQ(m.rigid_bodies.size(), 1U);
  const RigidBodyDescription& rb = m.rigid_bodies[0];
  EXPECT_EQ(rb.name, "RaceQuad");
  EXPECT_EQ(rb.id, 2);
  EXPECT_EQ(rb.parent_id, -1);
  EXPECT_EQ(rb.offset_m, (Vec3{0.0F, 0.0F, 0.0F}));
  ASSERT_EQ(rb.marker_count, 5U);
  const RigidBodyDescriptionMarker& marker = m.rigid_body_markers[rb.first_marker];
  EXPECT_FLOAT_EQ(marker.position_m.x, 0.16115899F);
  EXPECT_FLOAT_EQ(marker.position_m.y, 0.0350516F);
  EXPECT_FLOAT_EQ(marker.position_m.z, -0.0321813F);
  for (std::uint32_t i = 0; i < rb.marker_count; ++i) {
    EXPECT_EQ(m.rigid_body_markers[rb.first_marker + i].active_label, 0);
  }
  ASSERT_EQ(m.marker_sets.size(), 2U);
  const MarkerSetDescription& quad = m.marker_sets[0];
  EXPECT_EQ(quad.name, "RaceQuad");
  ASSERT_EQ(quad.name_count, 5U);
  const MarkerSetDescription& all = m.marker_sets[1];
  EXPECT_EQ(all.name, "all");
  ASSERT_EQ(all.name_count, 5U);
  for (std::uint32_t i = 0; i < 5; ++i) {
    EXPECT_EQ(m.names[quad.first_name + i], "Marker" + std::to_string(i + 1));
    EXPECT_EQ(m.names[all.first_name + i], "RaceQuad_" + std::to_string(i + 1));
  }
  EXPECT_EQ(m.rigid_body_by_name("RaceQuad"), &m.rigid_bodies[0]);
  EXPECT_EQ(m.rigid_body_by_id(2), &m.rigid_bodies[0]);
}

void expect_natnetlib_sender(const char* file, MessageId id) {
  const auto bytes = fixture(file);
  auto header = decode_header(bytes);
  ASSERT_TRUE(header);
  EXPECT_EQ(header->id, static_cast<std::uint16_t>(id));
  EXPECT_EQ(header->payload_bytes, kSenderPayloadBytes);
  ConnectRequest request;
  const auto ok = decode_connect(bytes, request);
  ASSERT_TRUE(ok) << to_string(ok.error());
  EXPECT_TRUE(request.has_sender);
  EXPECT_FALSE(request.has_options);
  EXPECT_EQ(request.app_name, "NatNetLib");
  EXPECT_EQ(to_string(request.app_version), "3.0.0.0");
  EXPECT_EQ(to_string(request.natnet_version), "3.0.0.0");
}

TEST(NatNetFixtures, ConnectAndDiscovery) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "connect_packet_v3.bin");
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "discovery_packet_v3.bin");
  expect_natnetlib_sender("connect_packet_v3.bin", MessageId::kConnect);
  expect_natnetlib_sender("discovery_packet_v3.bin", MessageId::kDiscovery);
}

TEST(NatNetFixtures, EchoPair) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "echorequest_packet_v3.bin");
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "echoresponse_packet_v3.bin");
  std::uint64_t stamp = 0;
  const auto request = decode_echo_request(fixture("echorequest_packet_v3.bin"), stamp);
  ASSERT_TRUE(request) << to_string(request.error());
  EchoResponse response;
  const auto reply = decode_echo_response(fixture("echoresponse_packet_v3.bin"), response);
  ASSERT_TRUE(reply) << to_string(reply.error());
  EXPECT_EQ(response.client_stamp, 0x109a664eU);
  EXPECT_EQ(response.server_ticks, 0x149cde48504U);
}

TEST(NatNetFixtures, RequestModelDef) {
  FBPF_REQUIRE_FIXTURE(natnet_fixture_dir() / "requestmodeldef_packet_v3.bin");
  const auto bytes = fixture("requestmodeldef_packet_v3.bin");
  EXPECT_EQ(bytes, (std::vector<std::uint8_t>{4, 0, 0, 0}));
  EXPECT_TRUE(decode_empty(bytes, MessageId::kRequestModelDef));
  EXPECT_FALSE(decode_empty(bytes, MessageId::kKeepAlive));
}

}  // namespace
}  // namespace fbpf::core::proto::natnet
