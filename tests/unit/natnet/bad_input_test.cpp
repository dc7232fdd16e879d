// Bad input of every kind gives an error naming a field and an offset, never a crash or a read
// outside the datagram (this suite also runs under ASan+UBSan).
#include <cstring>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/encode.hpp"
#include "tests/unit/natnet/fixture.hpp"

namespace fbpf::core::proto::natnet {
namespace {

constexpr Version kV30{3, 0, 0, 0};
constexpr Version kV41{4, 1, 0, 0};
constexpr Version kV42{4, 2, 0, 0};

// A frame with one of everything a 4.2 stream can carry; encoded for `v`.
Datagram rich_frame(const Version& v) {
  FrameOfData f;
  f.frame_number = 9;
  f.marker_set_markers.push_back(Vec3{1, 2, 3});
  f.marker_sets.push_back(MarkerSet{"set", 0, 1});
  f.legacy_markers.push_back(Vec3{4, 5, 6});
  f.rigid_bodies.push_back(RigidBody{});
  if (!v.at_least(3, 0)) {
    f.rigid_body_markers.push_back(RigidBodyMarker{});
    f.rigid_bodies[0].marker_count = 1;
  }
  f.skeleton_bones.push_back(RigidBody{});
  f.skeletons.push_back(Skeleton{1, 0, 1});
  f.asset_rigid_bodies.push_back(RigidBody{});
  f.asset_markers.push_back(AssetMarker{});
  f.assets.push_back(Asset{3, 0, 1, 0, 1});
  f.labeled_markers.push_back(LabeledMarker{});
  f.analog_channels.push_back(AnalogChannel{0, 2});
  f.analog_samples.push_back(1.0F);
  f.analog_samples.push_back(2.0F);
  f.force_plates.push_back(AnalogDevice{1, 0, 1});
  f.devices.push_back(AnalogDevice{2, 0, 1});
  Datagram d;
  EXPECT_TRUE(encode_frame(d, v, f));
  return d;
}

Datagram rich_models(const Version& v) {
  ModelDefinitions m;
  m.names.push_back("a");
  m.marker_sets.push_back(MarkerSetDescription{"set", 0, 1});
  m.order.push_back(DescriptionRef{DescriptionType::kMarkerSet, 0});
  m.rigid_body_markers.push_back(RigidBodyDescriptionMarker{Vec3{}, 1, "m"});
  RigidBodyDescription body;
  body.name = "body";
  body.id = 3;
  body.marker_count = 1;
  m.rigid_bodies.push_back(body);
  m.order.push_back(DescriptionRef{DescriptionType::kRigidBody, 0});
  m.bones.push_back(body);
  m.skeletons.push_back(SkeletonDescription{"skel", 1, 0, 1});
  m.order.push_back(DescriptionRef{DescriptionType::kSkeleton, 0});
  m.cameras.push_back(CameraDescription{"cam", Vec3{}, Quat{}});
  m.order.push_back(DescriptionRef{DescriptionType::kCamera, 0});
  if (v.at_least(3, 0)) {
    m.force_plates.push_back(ForcePlateDescription{1, "fp", 1, 1, Vec3{}, 0, 0, 0, 1});
    m.order.push_back(DescriptionRef{DescriptionType::kForcePlate, 0});
    m.devices.push_back(DeviceDescription{2, "dev", "sn", 0, 0, 0, 1});
    m.order.push_back(DescriptionRef{DescriptionType::kDevice, 0});
  }
  if (v.at_least(4, 1)) {
    m.asset_rigid_bodies.push_back(body);
    m.asset_markers.push_back(AssetDescriptionMarker{"am", 1, Vec3{}, 0.01F, 0});
    m.assets.push_back(AssetDescription{"asset", 1, 4, 0, 1, 0, 1});
    m.order.push_back(DescriptionRef{DescriptionType::kAsset, 0});
  }
  Datagram d;
  EXPECT_TRUE(encode_model_definitions(d, v, m));
  return d;
}

void set_payload_size(Datagram& d) {
  const auto n = static_cast<std::uint16_t>(d.size() - kHeaderBytes);
  d[2] = static_cast<std::uint8_t>(n & 0xFFU);
  d[3] = static_cast<std::uint8_t>(n >> 8);
}

void put_i32(Datagram& d, std::size_t at, std::int32_t v) {
  std::memcpy(d.data() + at, &v, 4);
}

// Runs every decoder that applies to the datagram's id; returns whether it was accepted.
bool decode_any(const Datagram& d, const Version& v) {
  FrameOfData frame;
  ModelDefinitions models;
  ServerInfo info;
  ConnectRequest connect;
  Response response;
  EchoResponse echo;
  std::string_view text;
  std::uint64_t stamp = 0;
  bool accepted = false;
  accepted |= static_cast<bool>(decode_frame(d, v, frame));
  accepted |= static_cast<bool>(decode_model_definitions(d, v, models));
  accepted |= static_cast<bool>(decode_server_info(d, info));
  accepted |= static_cast<bool>(decode_connect(d, connect));
  accepted |= static_cast<bool>(decode_response(d, response));
  accepted |= static_cast<bool>(decode_echo_response(d, echo));
  accepted |= static_cast<bool>(decode_echo_request(d, stamp));
  accepted |= static_cast<bool>(decode_request(d, text));
  accepted |= static_cast<bool>(decode_message_string(d, text));
  return accepted;
}

// Every prefix of a valid datagram, with the header's size fixed to match it (so the parse
// itself must notice) and unfixed (the header check must notice), is rejected.
void expect_every_truncation_rejected(const Datagram& full, const Version& v, const char* what) {
  for (std::size_t n = 0; n < full.size(); ++n) {
    Datagram cut(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    // A heap copy of exactly n bytes: ASan flags any read past it.
    EXPECT_FALSE(decode_any(cut, v)) << what << " cut to " << n << " bytes";
    // A 279-byte server info cut to 264 bytes is a valid pre-3.0 server info.
    const bool legacy_server_info = full[0] == static_cast<std::uint8_t>(MessageId::kServerInfo) &&
                                    n == kHeaderBytes + kServerInfoLegacyBytes;
    if (n >= kHeaderBytes && !legacy_server_info) {
      set_payload_size(cut);
      FrameOfData frame;
      ModelDefinitions models;
      ServerInfo info;
      const std::uint16_t id = static_cast<std::uint16_t>(full[0] | (full[1] << 8));
      if (id == static_cast<std::uint16_t>(MessageId::kFrameOfData)) {
        const auto r = decode_frame(cut, v, frame);
        ASSERT_FALSE(r) << what << " cut to " << n;
        EXPECT_LE(r.error().offset, n) << to_string(r.error());
        EXPECT_STRNE(r.error().field, "");
      } else if (id == static_cast<std::uint16_t>(MessageId::kModelDef)) {
        const auto r = decode_model_definitions(cut, v, models);
        ASSERT_FALSE(r) << what << " cut to " << n;
        EXPECT_LE(r.error().offset, n) << to_string(r.error());
      } else if (id == static_cast<std::uint16_t>(MessageId::kServerInfo)) {
        EXPECT_FALSE(decode_server_info(cut, info)) << what << " cut to " << n;
      }
    }
  }
}

TEST(NatNetBadInput, TruncatedAtEveryOffset) {
  for (const Version v : {Version{2, 5}, Version{2, 9}, kV30, Version{4, 0}, kV41, kV42}) {
    expect_every_truncation_rejected(rich_frame(v), v, "frame");
    expect_every_truncation_rejected(rich_models(v), v, "model def");
  }
  ServerInfo info;
  info.app_name = "Motive";
  info.connection_info_valid = true;
  Datagram d;
  ASSERT_TRUE(encode_server_info(d, info));
  expect_every_truncation_rejected(d, kV30, "server info");
}

TEST(NatNetBadInput, RealFixturesTruncatedAtEveryOffset) {
  const auto dir = test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "mocapframe_packet_v3.bin");
  for (const char* name : {"mocapframe_packet_v3.bin", "mocapframe_packet_occluded_v3.bin",
                           "modeldef_packet_v3.bin", "serverinfo_packet_v3.bin"}) {
    const auto bytes = test::read_bytes(dir / name);
    expect_every_truncation_rejected(Datagram(bytes.begin(), bytes.end()), kV30, name);
  }
}

TEST(NatNetBadInput, CountsMinusOneAndIntMax) {
  const auto dir = test::natnet_fixture_dir();
  FBPF_REQUIRE_FIXTURE(dir / "mocapframe_packet_v3.bin");
  const auto bytes = test::read_bytes(dir / "mocapframe_packet_v3.bin");
  // Offsets of the real frame's counts: marker sets, legacy markers, rigid bodies, skeletons,
  // labeled markers, force plates, devices.
  const struct {
    std::size_t offset;
    const char* field;
  } counts[] = {{8, "marker_sets.count"},       {12, "legacy_markers.count"},
                {76, "rigid_bodies.count"},     {118, "skeletons.count"},
                {122, "labeled_markers.count"}, {282, "force_plates.count"},
                {286, "devices.count"}};
  for (const auto& count : counts) {
    for (const std::int32_t bad : {-1, 0x7FFFFFFF}) {
      Datagram d(bytes.begin(), bytes.end());
      put_i32(d, count.offset, bad);
      FrameOfData f;
      const auto r = decode_frame(d, kV30, f);
      ASSERT_FALSE(r) << count.field << " = " << bad;
      EXPECT_EQ(r.error().code, DecodeErrorCode::kBadCount) << to_string(r.error());
      EXPECT_STREQ(r.error().field, count.field);
      EXPECT_EQ(r.error().offset, count.offset);
    }
  }
  // The model definition's counts: descriptions, the rigid body's markers, a set's names.
  const auto model = test::read_bytes(dir / "modeldef_packet_v3.bin");
  for (const std::size_t at : {std::size_t{4}, std::size_t{41}, std::size_t{138}}) {
    for (const std::int32_t bad : {-1, 0x7FFFFFFF}) {
      Datagram d(model.begin(), model.end());
      put_i32(d, at, bad);
      ModelDefinitions m;
      const auto r = decode_model_definitions(d, kV30, m);
      ASSERT_FALSE(r) << "offset " << at << " = " << bad;
      EXPECT_EQ(r.error().code, DecodeErrorCode::kBadCount) << to_string(r.error());
      EXPECT_EQ(r.error().offset, at);
    }
  }
}

TEST(NatNetBadInput, EveryFourByteWindowAsMinusOneOrIntMax) {
  for (const Version v : {kV30, kV41, kV42}) {
    for (const Datagram& good : {rich_frame(v), rich_models(v)}) {
      for (std::size_t at = kHeaderBytes; at + 4 <= good.size(); ++at) {
        for (const std::int32_t bad : {-1, 0x7FFFFFFF}) {
          Datagram d = good;
          put_i32(d, at, bad);
          (void)decode_any(d, v);  // no crash, no out-of-bounds read (ASan)
        }
      }
    }
  }
}

// `r` is a failure with `code`, reported at `field`.
::testing::AssertionResult fails_with(const DecodeResult& r, DecodeErrorCode code,
                                      const char* field) {
  if (r) {
    return ::testing::AssertionFailure() << "decoded";
  }
  if (r.error().code != code || std::string_view(r.error().field) != field) {
    return ::testing::AssertionFailure() << to_string(r.error());
  }
  return ::testing::AssertionSuccess();
}

TEST(NatNetBadInput, MissingNul) {
  // A frame whose marker-set name runs to the end of the datagram.
  Datagram d = {7, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 'a', 'b', 'c', 'd', 'e', 'f', 'g'};
  set_payload_size(d);
  FrameOfData f;
  auto r = decode_frame(d, kV30, f);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, DecodeErrorCode::kMissingNul);
  EXPECT_STREQ(r.error().field, "marker_set.name");
  EXPECT_EQ(r.error().offset, 12U);
  // A server info whose 256-byte name field has no NUL.
  ServerInfo info;
  info.connection_info_valid = true;
  Datagram s;
  ASSERT_TRUE(encode_server_info(s, info));
  std::memset(s.data() + 4, 'x', kNameFieldBytes);
  ServerInfo out;
  EXPECT_TRUE(
      fails_with(decode_server_info(s, out), DecodeErrorCode::kMissingNul, "server_info.app_name"));
  // A request without its NUL.
  Datagram q = {2, 0, 0, 0, 'F', 'r'};
  set_payload_size(q);
  std::string_view text;
  EXPECT_TRUE(fails_with(decode_request(q, text), DecodeErrorCode::kMissingNul, "request.command"));
  // A model definition's rigid-body name without NUL.
  Datagram m = {5, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 'R', 'a', 'c', 'e'};
  set_payload_size(m);
  ModelDefinitions models;
  EXPECT_TRUE(fails_with(decode_model_definitions(m, kV30, models), DecodeErrorCode::kMissingNul,
                         "rigid_body_description.name"));
}

TEST(NatNetBadInput, WrongSizeFields) {
  // Header size that disagrees with the datagram, both ways.
  Datagram d = rich_frame(kV30);
  d[2] = static_cast<std::uint8_t>(d[2] + 1);
  FrameOfData f;
  auto r = decode_frame(d, kV30, f);
  ASSERT_FALSE(r);
  EXPECT_STREQ(r.error().field, "header.payload_bytes");
  d = rich_frame(kV30);
  d.push_back(0);  // a trailing byte past the declared payload
  EXPECT_FALSE(decode_frame(d, kV30, f));
  // A frame with bytes left after the end-of-data tag: rejected at frame.end.
  d = rich_frame(kV30);
  d.push_back(0);
  set_payload_size(d);
  EXPECT_TRUE(fails_with(decode_frame(d, kV30, f), DecodeErrorCode::kSizeMismatch, "frame.end"));
  // 4.1 byte counts off by one either way: the legacy-marker section at offset 20.
  for (const std::int32_t delta : {-1, 1, 1000}) {
    d = rich_frame(kV41);
    std::int32_t bytes = 0;
    std::memcpy(&bytes, d.data() + 40, 4);  // after frame, sets (count, bytes, 20-byte body), count
    ASSERT_EQ(bytes, 12);
    put_i32(d, 40, bytes + delta);
    r = decode_frame(d, kV41, f);
    ASSERT_FALSE(r) << delta;
    EXPECT_TRUE(r.error().code == DecodeErrorCode::kSizeMismatch ||
                r.error().code == DecodeErrorCode::kBadCount)
        << to_string(r.error());
  }
  // A 4.1 description size too small: the body may not read into its neighbour.
  Datagram m = rich_models(kV41);
  std::int32_t size = 0;
  std::memcpy(&size, m.data() + 12, 4);
  put_i32(m, 12, size - 1);
  ModelDefinitions models;
  auto rm = decode_model_definitions(m, kV41, models);
  ASSERT_FALSE(rm);
  // A server info of a length neither 264 nor 279.
  ServerInfo info;
  info.connection_info_valid = true;
  Datagram s;
  ASSERT_TRUE(encode_server_info(s, info));
  s.push_back(0);
  set_payload_size(s);
  ServerInfo out;
  auto rs = decode_server_info(s, out);
  ASSERT_FALSE(rs);
  EXPECT_STREQ(rs.error().field, "server_info.size");
  // An echo response one byte short and one long.
  Datagram e;
  ASSERT_TRUE(encode_echo_response(e, EchoResponse{1, 2}));
  e.pop_back();
  set_payload_size(e);
  EchoResponse echo;
  EXPECT_FALSE(decode_echo_response(e, echo));
  e.push_back(0);
  e.push_back(0);
  set_payload_size(e);
  EXPECT_FALSE(decode_echo_response(e, echo));
}

TEST(NatNetBadInput, UnknownVersionRefused) {
  FrameOfData f;
  auto r = decode_frame(rich_frame(kV30), Version{}, f);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, DecodeErrorCode::kUnknownVersion);
  ModelDefinitions m;
  EXPECT_FALSE(decode_model_definitions(rich_models(kV30), Version{1, 9}, m));
}

TEST(NatNetBadInput, RandomBytes) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 600);
  for (int i = 0; i < 3000; ++i) {
    Datagram d(length(rng));
    for (auto& b : d) {
      b = static_cast<std::uint8_t>(byte(rng));
    }
    if (d.size() >= kHeaderBytes) {
      d[0] = static_cast<std::uint8_t>(i % 16);  // every message id, consistent size
      d[1] = 0;
      if (i % 3 != 0) {
        set_payload_size(d);
      }
    }
    for (const Version v : {Version{2, 7}, kV30, kV41, kV42}) {
      (void)decode_any(d, v);
    }
  }
  // Random mutations of valid datagrams reach deeper.
  for (const Version v : {Version{2, 7}, kV30, kV41, kV42}) {
    for (const Datagram& good : {rich_frame(v), rich_models(v)}) {
      for (int i = 0; i < 500; ++i) {
        Datagram d = good;
        std::uniform_int_distribution<std::size_t> where(kHeaderBytes, d.size() - 1);
        for (int k = 0; k < 3; ++k) {
          d[where(rng)] = static_cast<std::uint8_t>(byte(rng));
        }
        (void)decode_any(d, v);
      }
    }
  }
}

}  // namespace
}  // namespace fbpf::core::proto::natnet
