// encode → decode gives back every field, for every bitstream version the codec knows, and
// the 4.1 byte counts and 4.2 rotation offsets sit where the research note says.
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/encode.hpp"

namespace fbpf::core::proto::natnet {
namespace {

// A frame with every list populated, holding only what bitstream `v` carries.
FrameOfData make_frame(const Version& v) {
  FrameOfData f;
  f.frame_number = 4242;
  f.marker_set_markers.push_back(Vec3{1.0F, 2.0F, 3.0F});
  f.marker_set_markers.push_back(Vec3{4.0F, 5.0F, 6.0F});
  f.marker_sets.push_back(MarkerSet{"quad", 0, 2});
  f.marker_sets.push_back(MarkerSet{"all", 2, 0});
  f.legacy_markers.push_back(Vec3{-1.0F, 0.5F, 0.25F});
  const bool pre3 = !v.at_least(3, 0);
  for (int i = 0; i < 3; ++i) {
    RigidBody body;
    body.id = 10 + i;
    body.position_m = Vec3{0.1F * static_cast<float>(i), 1.5F, -0.7F};
    body.orientation = Quat{0.0F, 0.6F, 0.0F, -0.8F};
    body.mean_error_m = v.at_least(2, 0) ? 0.001F * static_cast<float>(i + 1) : 0.0F;
    body.params = static_cast<std::int16_t>(v.at_least(2, 6) ? i % 2 : 0);
    if (pre3) {
      body.first_marker = static_cast<std::uint32_t>(f.rigid_body_markers.size());
      body.marker_count = 2;
      for (int k = 0; k < 2; ++k) {
        RigidBodyMarker m;
        m.position_m = Vec3{static_cast<float>(k), 0.0F, 1.0F};
        m.id = v.at_least(2, 0) ? 100 + k : 0;
        m.size_m = v.at_least(2, 0) ? 0.014F : 0.0F;
        f.rigid_body_markers.push_back(m);
      }
    }
    f.rigid_bodies.push_back(body);
  }
  if (v.at_least(2, 1)) {
    f.skeletons.push_back(Skeleton{7, 0, 2});
    for (int b = 0; b < 2; ++b) {
      RigidBody bone;
      bone.id = (7 << 16) | (b + 1);
      bone.position_m = Vec3{0.0F, 1.0F + static_cast<float>(b), 0.0F};
      bone.mean_error_m = v.at_least(2, 0) ? 0.002F : 0.0F;
      bone.params = static_cast<std::int16_t>(v.at_least(2, 6) ? 1 : 0);
      if (pre3) {
        bone.first_marker = static_cast<std::uint32_t>(f.rigid_body_markers.size());
        bone.marker_count = 1;
        f.rigid_body_markers.push_back(RigidBodyMarker{Vec3{9.0F, 9.0F, 9.0F}, 5, 0.01F});
      }
      f.skeleton_bones.push_back(bone);
    }
  }
  if (v.at_least(4, 1)) {
    RigidBody asset_body;
    asset_body.id = 77;
    asset_body.mean_error_m = 0.003F;
    asset_body.params = 1;
    f.asset_rigid_bodies.push_back(asset_body);
    f.asset_markers.push_back(AssetMarker{0x00050001, Vec3{1.0F, 1.0F, 1.0F}, 0.02F, 3, 0.0001F});
    f.assets.push_back(Asset{5, 0, 1, 0, 1});
  }
  if (v.at_least(2, 3)) {
    for (int i = 0; i < 2; ++i) {
      LabeledMarker m;
      m.id = (2 << 16) | (i + 1);
      m.position_m = Vec3{0.3F, 0.2F, 0.1F * static_cast<float>(i)};
      m.size_m = 0.021F;
      m.params = static_cast<std::int16_t>(v.at_least(2, 6) ? 0x0A : 0);
      m.residual_m = v.at_least(3, 0) ? 0.0002F : 0.0F;
      f.labeled_markers.push_back(m);
    }
  }
  auto add_analog = [&](BoundedVec<AnalogDevice>& list, std::int32_t id) {
    AnalogDevice device{id, static_cast<std::uint32_t>(f.analog_channels.size()), 2};
    for (int ch = 0; ch < 2; ++ch) {
      f.analog_channels.push_back(
          AnalogChannel{static_cast<std::uint32_t>(f.analog_samples.size()), 3});
      for (int k = 0; k < 3; ++k) {
        f.analog_samples.push_back(static_cast<float>(id * 10 + ch * 3 + k));
      }
    }
    list.push_back(device);
  };
  if (v.at_least(2, 9)) {
    add_analog(f.force_plates, 1);
  }
  if (v.at_least(2, 11)) {
    add_analog(f.devices, 2);
  }
  f.legacy_latency = pre3 ? 3426.775F : 0.0F;
  f.timecode = (1U << 24) | (2U << 16) | (3U << 8) | 4U;
  f.timecode_subframe = 1;
  f.timestamp_s = v.at_least(2, 7) ? 1356.1166666666667 : (v.at_least(2, 6) ? 1356.125 : 0.0);
  if (v.at_least(3, 0)) {
    f.has_high_res_stamps = true;
    f.mid_exposure_ticks = 1416497730518;
    f.data_received_ticks = 1416497745808;
    f.transmit_ticks = 1416497748722;
  }
  if (v.at_least(4, 1)) {
    f.has_precision_stamp = true;
    f.precision_seconds = 1700000000;
    f.precision_fraction = 123456789;
  }
  f.params =
      static_cast<std::int16_t>(v.at_least(2, 6) ? (kFrameModelListChanged | kFrameRecording) : 0);
  return f;
}

template <class T>
void expect_list_equal(const BoundedVec<T>& a, const BoundedVec<T>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i] == b[i]) << what << "[" << i << "]";
  }
}

void expect_same_frame(const FrameOfData& a, const FrameOfData& b) {
  EXPECT_EQ(a.frame_number, b.frame_number);
  expect_list_equal(a.marker_sets, b.marker_sets, "marker_sets");
  expect_list_equal(a.marker_set_markers, b.marker_set_markers, "marker_set_markers");
  expect_list_equal(a.legacy_markers, b.legacy_markers, "legacy_markers");
  expect_list_equal(a.rigid_bodies, b.rigid_bodies, "rigid_bodies");
  expect_list_equal(a.rigid_body_markers, b.rigid_body_markers, "rigid_body_markers");
  expect_list_equal(a.skeletons, b.skeletons, "skeletons");
  expect_list_equal(a.skeleton_bones, b.skeleton_bones, "skeleton_bones");
  expect_list_equal(a.assets, b.assets, "assets");
  expect_list_equal(a.asset_rigid_bodies, b.asset_rigid_bodies, "asset_rigid_bodies");
  expect_list_equal(a.asset_markers, b.asset_markers, "asset_markers");
  expect_list_equal(a.labeled_markers, b.labeled_markers, "labeled_markers");
  expect_list_equal(a.force_plates, b.force_plates, "force_plates");
  expect_list_equal(a.devices, b.devices, "devices");
  expect_list_equal(a.analog_channels, b.analog_channels, "analog_channels");
  expect_list_equal(a.analog_samples, b.analog_samples, "analog_samples");
  EXPECT_EQ(a.legacy_latency, b.legacy_latency);
  EXPECT_EQ(a.timecode, b.timecode);
  EXPECT_EQ(a.timecode_subframe, b.timecode_subframe);
  EXPECT_EQ(a.timestamp_s, b.timestamp_s);
  EXPECT_EQ(a.has_high_res_stamps, b.has_high_res_stamps);
  EXPECT_EQ(a.mid_exposure_ticks, b.mid_exposure_ticks);
  EXPECT_EQ(a.data_received_ticks, b.data_received_ticks);
  EXPECT_EQ(a.transmit_ticks, b.transmit_ticks);
  EXPECT_EQ(a.has_precision_stamp, b.has_precision_stamp);
  EXPECT_EQ(a.precision_seconds, b.precision_seconds);
  EXPECT_EQ(a.precision_fraction, b.precision_fraction);
  EXPECT_EQ(a.params, b.params);
  EXPECT_FALSE(b.truncated);
}

std::string version_name(const ::testing::TestParamInfo<Version>& param) {
  return "v" + std::to_string(param.param.major) + "_" + std::to_string(param.param.minor);
}

class FrameRoundTrip : public ::testing::TestWithParam<Version> {};

TEST_P(FrameRoundTrip, EncodeDecodeGivesBackEveryField) {
  const Version v = GetParam();
  const FrameOfData sent = make_frame(v);
  Datagram bytes;
  ASSERT_TRUE(encode_frame(bytes, v, sent));
  FrameOfData received;
  const auto ok = decode_frame(bytes, v, received);
  ASSERT_TRUE(ok) << to_string(v) << ": " << to_string(ok.error());
  expect_same_frame(sent, received);
  EXPECT_EQ(received.rigid_bodies_total, 3U);
  // Decoding with the wrong generation of layout must not silently succeed.
  const Version other = v.at_least(4, 1) ? Version{3, 0, 0, 0} : Version{4, 1, 0, 0};
  FrameOfData wrong;
  EXPECT_FALSE(decode_frame(bytes, other, wrong))
      << to_string(v) << " read as " << to_string(other);
}

INSTANTIATE_TEST_SUITE_P(AllVersions, FrameRoundTrip,
                         ::testing::Values(Version{2, 0}, Version{2, 1}, Version{2, 3},
                                           Version{2, 5}, Version{2, 6}, Version{2, 7},
                                           Version{2, 9}, Version{2, 11}, Version{3, 0},
                                           Version{3, 1}, Version{4, 0}, Version{4, 1},
                                           Version{4, 2}, Version{4, 3}),
                         version_name);

std::int32_t read_i32(const Datagram& d, std::size_t at) {
  std::int32_t v = 0;
  std::memcpy(&v, d.data() + at, 4);
  return v;
}

TEST(NatNetFrame, ByteCountsFollowEachCountFrom41) {
  FrameOfData f;
  f.frame_number = 1;
  f.legacy_markers.push_back(Vec3{1, 2, 3});
  f.legacy_markers.push_back(Vec3{4, 5, 6});
  Datagram d41;
  ASSERT_TRUE(encode_frame(d41, Version{4, 1}, f));
  // header 4 | frame 4 | marker sets: count 0, bytes 0 | legacy: count 2, bytes 24 | ...
  EXPECT_EQ(read_i32(d41, 8), 0);
  EXPECT_EQ(read_i32(d41, 12), 0);
  EXPECT_EQ(read_i32(d41, 16), 2);
  EXPECT_EQ(read_i32(d41, 20), 24);
  Datagram d30;
  ASSERT_TRUE(encode_frame(d30, Version{3, 0}, f));
  EXPECT_EQ(read_i32(d30, 12), 2);  // no byte counts before 4.1
  // 4.1 adds 7 byte counts (sets, legacy, RBs, skeletons, labeled, plates, devices), the
  // asset section (count + bytes) and the two PTP words.
  EXPECT_EQ(d41.size(), d30.size() + 7 * 4 + 8 + 8);
}

TEST(NatNetFrame, ThreeZeroFrameSizeMatchesTheCapture) {
  // 0 marker sets, 5 legacy markers, 1 RB, 6 labeled markers: 336 bytes, as the real frame.
  FrameOfData f;
  for (int i = 0; i < 5; ++i) {
    f.legacy_markers.push_back(Vec3{});
  }
  f.rigid_bodies.push_back(RigidBody{});
  for (int i = 0; i < 6; ++i) {
    f.labeled_markers.push_back(LabeledMarker{});
  }
  Datagram d;
  ASSERT_TRUE(encode_frame(d, Version{3, 0}, f));
  EXPECT_EQ(d.size(), 336U);
}

TEST(NatNetServerInfo, RoundTripBothForms) {
  ServerInfo info;
  info.app_name = "Motive";
  info.app_version = Version{3, 1, 0, 0};
  info.natnet_version = Version{4, 1, 0, 0};
  info.connection_info_valid = true;
  info.clock_frequency_hz = 10'000'000;
  info.data_port = 1511;
  info.multicast = true;
  const std::uint8_t group[4] = {239, 255, 42, 99};
  std::memcpy(info.multicast_group, group, 4);
  Datagram d;
  ASSERT_TRUE(encode_server_info(d, info));
  EXPECT_EQ(d.size(), 4 + kServerInfoBytes);
  ServerInfo back;
  ASSERT_TRUE(decode_server_info(d, back));
  EXPECT_EQ(back.app_name, "Motive");
  EXPECT_EQ(back.natnet_version, info.natnet_version);
  EXPECT_EQ(back.clock_frequency_hz, info.clock_frequency_hz);
  EXPECT_EQ(back.data_port, 1511);
  EXPECT_TRUE(back.multicast);
  EXPECT_EQ(std::memcmp(back.multicast_group, group, 4), 0);

  info.connection_info_valid = false;
  info.natnet_version = Version{2, 9, 0, 0};
  ASSERT_TRUE(encode_server_info(d, info));
  EXPECT_EQ(d.size(), 4 + kServerInfoLegacyBytes);
  ASSERT_TRUE(decode_server_info(d, back));
  EXPECT_FALSE(back.connection_info_valid);
  EXPECT_EQ(back.clock_frequency_hz, 0U);
  EXPECT_EQ(back.natnet_version, info.natnet_version);
}

TEST(NatNetSmallMessages, RoundTrip) {
  Datagram d;
  ConnectRequest connect;
  connect.has_sender = true;
  connect.app_name = "fbpf";
  connect.app_version = Version{0, 1, 0, 0};
  connect.natnet_version = Version{4, 2, 0, 0};
  connect.has_options = true;
  connect.requested_bitstream = Version{4, 1, 0, 0};
  ASSERT_TRUE(encode_connect(d, connect, MessageId::kConnect));
  EXPECT_EQ(d.size(), 4U + 269U);
  ConnectRequest back;
  ASSERT_TRUE(decode_connect(d, back));
  EXPECT_EQ(back.app_name, "fbpf");
  EXPECT_TRUE(back.has_options);
  EXPECT_EQ(back.requested_bitstream, connect.requested_bitstream);
  ASSERT_TRUE(encode_connect(d, ConnectRequest{}, MessageId::kDiscovery));
  ASSERT_TRUE(decode_connect(d, back));
  EXPECT_FALSE(back.has_sender);

  std::string_view text;
  ASSERT_TRUE(encode_request(d, "FrameRate"));
  ASSERT_TRUE(decode_request(d, text));
  EXPECT_EQ(text, "FrameRate");
  ASSERT_TRUE(encode_message_string(d, "hello"));
  ASSERT_TRUE(decode_message_string(d, text));
  EXPECT_EQ(text, "hello");

  Response response;
  ASSERT_TRUE(encode_response_value(d, 0x42F00000U));
  ASSERT_TRUE(decode_response(d, response));
  EXPECT_EQ(response.form, Response::Form::kValue);
  EXPECT_FLOAT_EQ(response.as_float(), 120.0F);
  ASSERT_TRUE(encode_response_text(d, "Bitstream,4.1.0"));
  ASSERT_TRUE(decode_response(d, response));
  EXPECT_EQ(response.form, Response::Form::kText);
  EXPECT_EQ(response.text, "Bitstream,4.1.0");
  // Motive 2.1's answer to "service20": 9 bytes, the first a NUL.
  Datagram binary = {3, 0, 9, 0, 0, 0x3c, 0x7f, 0x5e, 0x2e, 0x9f, 0xae, 0x9f, 0x6b};
  ASSERT_TRUE(decode_response(binary, response));
  EXPECT_EQ(response.form, Response::Form::kBinary);
  EXPECT_EQ(response.raw.size(), 9U);

  std::uint64_t stamp = 0;
  ASSERT_TRUE(encode_echo_request(d, 0x0123456789ABCDEFULL));
  ASSERT_TRUE(decode_echo_request(d, stamp));
  EXPECT_EQ(stamp, 0x0123456789ABCDEFULL);
  EchoResponse echo;
  ASSERT_TRUE(encode_echo_response(d, EchoResponse{5, 6}));
  ASSERT_TRUE(decode_echo_response(d, echo));
  EXPECT_EQ(echo.client_stamp, 5U);
  EXPECT_EQ(echo.server_ticks, 6U);

  for (const MessageId id : {MessageId::kKeepAlive, MessageId::kDisconnect,
                             MessageId::kRequestModelDef, MessageId::kRequestFrameOfData}) {
    ASSERT_TRUE(encode_empty(d, id));
    EXPECT_EQ(d.size(), 4U);
    EXPECT_TRUE(decode_empty(d, id));
  }
}

// Several rigid bodies with markers, a marker set, a skeleton, a camera, a device.
ModelDefinitions make_models(const Version& v, std::vector<std::string>& storage) {
  ModelDefinitions m;
  storage = {"RaceQuad", "Crazyflie", "Wand", "m0",  "m1",     "m2",
             "set",      "skel",      "cam",  "dev", "serial", "ch0"};
  const std::string* s = storage.data();
  for (int i = 0; i < 3; ++i) {
    RigidBodyDescription body;
    body.name = s[i];
    body.id = 2 + i;
    body.parent_id = -1;
    body.offset_m = Vec3{0.01F * static_cast<float>(i), 0.0F, 0.0F};
    if (v.at_least(4, 2)) {
      body.rotation_offset = Quat{0.0F, 0.0F, 0.7071068F, 0.7071068F};
    }
    if (v.at_least(3, 0)) {
      body.first_marker = static_cast<std::uint32_t>(m.rigid_body_markers.size());
      body.marker_count = static_cast<std::uint32_t>(i + 1);
      for (int k = 0; k <= i; ++k) {
        RigidBodyDescriptionMarker marker;
        marker.position_m = Vec3{0.1F, static_cast<float>(k), 0.0F};
        marker.active_label = k;
        marker.name = v.at_least(4, 0) ? std::string_view(s[3 + k]) : std::string_view();
        m.rigid_body_markers.push_back(marker);
      }
    }
    m.rigid_bodies.push_back(body);
    m.order.push_back(DescriptionRef{DescriptionType::kRigidBody, static_cast<std::uint32_t>(i)});
  }
  m.names.push_back(s[3]);
  m.names.push_back(s[4]);
  m.marker_sets.push_back(MarkerSetDescription{s[6], 0, 2});
  m.order.push_back(DescriptionRef{DescriptionType::kMarkerSet, 0});
  RigidBodyDescription bone;
  bone.name = s[7];
  bone.id = 1;
  m.bones.push_back(bone);
  m.skeletons.push_back(SkeletonDescription{s[7], 9, 0, 1});
  m.order.push_back(DescriptionRef{DescriptionType::kSkeleton, 0});
  m.cameras.push_back(CameraDescription{s[8], Vec3{1, 2, 3}, Quat{}});
  m.order.push_back(DescriptionRef{DescriptionType::kCamera, 0});
  if (v.at_least(3, 0)) {
    m.names.push_back(s[11]);
    m.devices.push_back(DeviceDescription{4, s[9], s[10], 1, 2, 2, 1});
    m.order.push_back(DescriptionRef{DescriptionType::kDevice, 0});
  }
  return m;
}

class ModelRoundTrip : public ::testing::TestWithParam<Version> {};

TEST_P(ModelRoundTrip, NamesIdsAndMarkersMapRight) {
  const Version v = GetParam();
  std::vector<std::string> storage;
  const ModelDefinitions sent = make_models(v, storage);
  Datagram bytes;
  ASSERT_TRUE(encode_model_definitions(bytes, v, sent));
  ModelDefinitions m;
  const auto ok = decode_model_definitions(bytes, v, m);
  ASSERT_TRUE(ok) << to_string(v) << ": " << to_string(ok.error());
  ASSERT_EQ(m.order.size(), sent.order.size());
  ASSERT_EQ(m.rigid_bodies.size(), 3U);
  const char* names[] = {"RaceQuad", "Crazyflie", "Wand"};
  for (int i = 0; i < 3; ++i) {
    const RigidBodyDescription* body = m.rigid_body_by_name(names[i]);
    ASSERT_NE(body, nullptr) << names[i];
    EXPECT_EQ(body->id, 2 + i) << names[i];
    EXPECT_EQ(m.rigid_body_by_id(2 + i), body);
    EXPECT_EQ(body->parent_id, -1);
    EXPECT_FLOAT_EQ(body->offset_m.x, 0.01F * static_cast<float>(i));
    if (v.at_least(4, 2)) {
      EXPECT_FLOAT_EQ(body->rotation_offset.z, 0.7071068F);
    } else {
      EXPECT_EQ(body->rotation_offset, Quat{});
    }
    const std::uint32_t markers = v.at_least(3, 0) ? static_cast<std::uint32_t>(i + 1) : 0;
    ASSERT_EQ(body->marker_count, markers);
    for (std::uint32_t k = 0; k < markers; ++k) {
      const RigidBodyDescriptionMarker& marker = m.rigid_body_markers[body->first_marker + k];
      EXPECT_FLOAT_EQ(marker.position_m.y, static_cast<float>(k));
      EXPECT_EQ(marker.active_label, static_cast<std::int32_t>(k));
      if (v.at_least(4, 0)) {
        EXPECT_EQ(marker.name, "m" + std::to_string(k));
      }
    }
  }
  ASSERT_EQ(m.marker_sets.size(), 1U);
  EXPECT_EQ(m.marker_sets[0].name, "set");
  EXPECT_EQ(m.names[m.marker_sets[0].first_name + 1], "m1");
  ASSERT_EQ(m.skeletons.size(), 1U);
  EXPECT_EQ(m.skeletons[0].id, 9);
  EXPECT_EQ(m.bones[m.skeletons[0].first_bone].name, "skel");
  ASSERT_EQ(m.cameras.size(), 1U);
  EXPECT_EQ(m.cameras[0].name, "cam");
  if (v.at_least(3, 0)) {
    ASSERT_EQ(m.devices.size(), 1U);
    EXPECT_EQ(m.devices[0].serial, "serial");
    EXPECT_EQ(m.names[m.devices[0].first_channel_name], "ch0");
  }
}

INSTANTIATE_TEST_SUITE_P(AllVersions, ModelRoundTrip,
                         ::testing::Values(Version{2, 0}, Version{2, 9}, Version{3, 0},
                                           Version{4, 0}, Version{4, 1}, Version{4, 2}),
                         version_name);

TEST(NatNetModelDef, FourTwoRotationOffsetsShiftEveryLaterName) {
  // A 4.2 definition read as 4.1 misreads (the pitfall of TimSchneider42 PR #5): the decoder
  // must not report the names right with the wrong version.
  std::vector<std::string> storage;
  const ModelDefinitions sent = make_models(Version{4, 2}, storage);
  Datagram bytes;
  ASSERT_TRUE(encode_model_definitions(bytes, Version{4, 2}, sent));
  ModelDefinitions m;
  EXPECT_FALSE(decode_model_definitions(bytes, Version{4, 1}, m));
}

TEST(NatNetModelDef, UnknownTypeSkippedBySizeFrom41) {
  std::vector<std::string> storage;
  const ModelDefinitions sent = make_models(Version{4, 1}, storage);
  Datagram bytes;
  ASSERT_TRUE(encode_model_definitions(bytes, Version{4, 1}, sent));
  // Append a description of type 99 with 5 bytes of body and bump the count.
  const std::uint8_t extra[] = {99, 0, 0, 0, 5, 0, 0, 0, 1, 2, 3, 4, 5};
  bytes.insert(bytes.end(), std::begin(extra), std::end(extra));
  bytes[4] = static_cast<std::uint8_t>(bytes[4] + 1);
  const auto payload = static_cast<std::uint16_t>(bytes.size() - 4);
  bytes[2] = static_cast<std::uint8_t>(payload & 0xFF);
  bytes[3] = static_cast<std::uint8_t>(payload >> 8);
  ModelDefinitions m;
  const auto ok = decode_model_definitions(bytes, Version{4, 1}, m);
  ASSERT_TRUE(ok) << to_string(ok.error());
  EXPECT_EQ(m.skipped_unknown, 1U);
  EXPECT_EQ(m.rigid_bodies.size(), 3U);
  // Before 4.1 an unknown type cannot be skipped.
  const auto bad = decode_model_definitions(bytes, Version{3, 0}, m);
  EXPECT_FALSE(bad);
}

TEST(NatNetCapacity, ExtraEntriesAreCountedNotStored) {
  FrameOfData sent;
  for (int i = 0; i < 5; ++i) {
    RigidBody body;
    body.id = i;
    sent.rigid_bodies.push_back(body);
  }
  Datagram bytes;
  ASSERT_TRUE(encode_frame(bytes, Version{3, 0}, sent));
  FrameCapacity small;
  small.rigid_bodies = 2;
  FrameOfData f(small);
  ASSERT_TRUE(decode_frame(bytes, Version{3, 0}, f));
  EXPECT_EQ(f.rigid_bodies.size(), 2U);
  EXPECT_EQ(f.rigid_bodies_total, 5U);
  EXPECT_TRUE(f.truncated);
  EXPECT_EQ(f.rigid_bodies.capacity(), 2U);
}

TEST(NatNetVersion, ParseAndGates) {
  Version v;
  ASSERT_TRUE(parse_version("4.2", v));
  EXPECT_EQ(v, (Version{4, 2, 0, 0}));
  ASSERT_TRUE(parse_version("3.0.1.2", v));
  EXPECT_EQ(to_string(v), "3.0.1.2");
  EXPECT_FALSE(parse_version("", v));
  EXPECT_FALSE(parse_version("4.", v));
  EXPECT_FALSE(parse_version("4.2.0.0.1", v));
  EXPECT_FALSE(parse_version("256.0", v));
  EXPECT_FALSE(parse_version("a.b", v));
  EXPECT_TRUE((Version{3, 0}).at_least(2, 11));
  EXPECT_FALSE((Version{2, 9}).at_least(2, 11));
  EXPECT_TRUE((Version{4, 1}).at_least(4, 1));
  EXPECT_FALSE((Version{4, 0}).at_least(4, 1));
}

}  // namespace
}  // namespace fbpf::core::proto::natnet
