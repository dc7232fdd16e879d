// Writes the fuzz target's seed corpus: frames and model definitions from the project's own
// encoder, for several bitstream versions (first byte = index into fuzz_natnet.cpp's version
// table). Run: make_seed_corpus DIR. The committed corpus/ came from this program.
#include <cstdio>
#include <fstream>
#include <string>

#include "core/proto/natnet/encode.hpp"

namespace proto = fbpf::core::proto::natnet;

namespace {

void write(const std::string& path, std::uint8_t version_index, const proto::Datagram& d) {
  std::ofstream out(path, std::ios::binary);
  out.put(static_cast<char>(version_index));
  out.write(reinterpret_cast<const char*>(d.data()), static_cast<std::streamsize>(d.size()));
}

proto::FrameOfData frame(const proto::Version& v) {
  proto::FrameOfData f;
  f.frame_number = 1234;
  f.marker_set_markers.push_back(proto::Vec3{1, 2, 3});
  f.marker_sets.push_back(proto::MarkerSet{"all", 0, 1});
  f.legacy_markers.push_back(proto::Vec3{4, 5, 6});
  proto::RigidBody body;
  body.id = 2;
  body.position_m = proto::Vec3{0.17F, 1.44F, -0.73F};
  body.orientation = proto::Quat{-0.05F, 0.51F, 0.04F, -0.86F};
  body.mean_error_m = 0.0005F;
  body.params = 1;
  if (!v.at_least(3, 0)) {
    f.rigid_body_markers.push_back(proto::RigidBodyMarker{proto::Vec3{1, 1, 1}, 7, 0.01F});
    body.marker_count = 1;
  }
  f.rigid_bodies.push_back(body);
  f.skeleton_bones.push_back(body);
  f.skeletons.push_back(proto::Skeleton{1, 0, 1});
  f.asset_rigid_bodies.push_back(body);
  f.asset_markers.push_back(proto::AssetMarker{0x00020001, proto::Vec3{}, 0.02F, 10, 0.0002F});
  f.assets.push_back(proto::Asset{3, 0, 1, 0, 1});
  f.labeled_markers.push_back(proto::LabeledMarker{0x00020001, proto::Vec3{}, 0.02F, 10, 0.0002F});
  f.analog_channels.push_back(proto::AnalogChannel{0, 2});
  f.analog_samples.push_back(1.0F);
  f.analog_samples.push_back(2.0F);
  f.force_plates.push_back(proto::AnalogDevice{1, 0, 1});
  f.devices.push_back(proto::AnalogDevice{2, 0, 1});
  f.timestamp_s = 10.25;
  f.mid_exposure_ticks = 1000;
  f.data_received_ticks = 2000;
  f.transmit_ticks = 3000;
  f.params = 2;
  return f;
}

proto::ModelDefinitions models(const proto::Version& v) {
  proto::ModelDefinitions m;
  m.names.push_back("Marker1");
  m.marker_sets.push_back(proto::MarkerSetDescription{"RaceQuad", 0, 1});
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kMarkerSet, 0});
  m.rigid_body_markers.push_back(
      proto::RigidBodyDescriptionMarker{proto::Vec3{0.16F, 0.03F, -0.03F}, 0, "Marker1"});
  proto::RigidBodyDescription body;
  body.name = "RaceQuad";
  body.id = 2;
  body.marker_count = v.at_least(3, 0) ? 1 : 0;
  m.rigid_bodies.push_back(body);
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kRigidBody, 0});
  m.bones.push_back(body);
  m.skeletons.push_back(proto::SkeletonDescription{"Skeleton", 1, 0, 1});
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kSkeleton, 0});
  m.cameras.push_back(proto::CameraDescription{"Camera", proto::Vec3{}, proto::Quat{}});
  m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kCamera, 0});
  if (v.at_least(3, 0)) {
    m.devices.push_back(proto::DeviceDescription{3, "Device", "SN1", 0, 0, 0, 1});
    m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kDevice, 0});
    m.force_plates.push_back(proto::ForcePlateDescription{4, "FP1", 0.5F, 0.6F, {}, 1, 1, 0, 1});
    m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kForcePlate, 0});
  }
  if (v.at_least(4, 1)) {
    m.asset_rigid_bodies.push_back(body);
    m.asset_markers.push_back(proto::AssetDescriptionMarker{"am", 1, {}, 0.01F, 0});
    m.assets.push_back(proto::AssetDescription{"Asset", 1, 5, 0, 1, 0, 1});
    m.order.push_back(proto::DescriptionRef{proto::DescriptionType::kAsset, 0});
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seed_corpus DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  // Indices into fuzz_natnet.cpp's kVersions.
  const struct {
    std::uint8_t index;
    proto::Version version;
  } versions[] = {{1, {2, 5}}, {3, {2, 7}}, {6, {3, 0}}, {9, {4, 1}}, {10, {4, 2}}};
  for (const auto& [index, v] : versions) {
    const std::string tag = std::to_string(v.major) + "_" + std::to_string(v.minor);
    proto::Datagram d;
    if (!proto::encode_frame(d, v, frame(v))) {
      return 1;
    }
    write(dir + "/frame_" + tag, index, d);
    if (!proto::encode_model_definitions(d, v, models(v))) {
      return 1;
    }
    write(dir + "/modeldef_" + tag, index, d);
  }
  proto::ServerInfo info;
  info.app_name = "Motive";
  info.natnet_version = proto::Version{4, 2};
  info.connection_info_valid = true;
  info.clock_frequency_hz = 10'000'000;
  info.data_port = 1511;
  proto::Datagram d;
  if (!proto::encode_server_info(d, info)) {
    return 1;
  }
  write(dir + "/server_info", 10, d);
  return 0;
}
