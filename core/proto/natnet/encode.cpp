#include "core/proto/natnet/encode.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <limits>
#include <string>

namespace fbpf::core::proto::natnet {

namespace {

// Appends little-endian fields to a datagram.
class Writer {
 public:
  Writer(Datagram& out, MessageId id) : out_(out) {
    out_.clear();
    u16(static_cast<std::uint16_t>(id));
    u16(0);  // payload size, filled by finish()
  }

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void i16(std::int16_t v) { le(static_cast<std::uint16_t>(v), 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void i32(std::int32_t v) { le(static_cast<std::uint32_t>(v), 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void f32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  void vec3(const Vec3& v) {
    f32(v.x);
    f32(v.y);
    f32(v.z);
  }
  void quat(const Quat& q) {
    f32(q.x);
    f32(q.y);
    f32(q.z);
    f32(q.w);
  }
  void version(const Version& v) {
    u8(v.major);
    u8(v.minor);
    u8(v.build);
    u8(v.revision);
  }
  // The string and its NUL; a NUL inside `text` would end it early on the wire: cut there.
  void cstr(std::string_view text) {
    const std::size_t nul = text.find('\0');
    if (nul != std::string_view::npos) {
      text = text.substr(0, nul);
    }
    out_.insert(out_.end(), text.begin(), text.end());
    out_.push_back(0);
  }
  // `text` NUL-padded to `width` bytes (cut to width − 1 so that the NUL fits).
  void fixed_cstr(std::string_view text, std::size_t width) {
    const std::size_t n = std::min(text.size(), width - 1);
    out_.insert(out_.end(), text.begin(), text.begin() + static_cast<std::ptrdiff_t>(n));
    out_.insert(out_.end(), width - n, 0);
  }
  void count(std::size_t n) { i32(static_cast<std::int32_t>(n)); }

  // Each of items[first, first + n) in order, written by `write_one` (a list stored as a slice
  // of one of the message's flat arrays).
  template <class List, class WriteOne>
  void each(const List& items, std::uint32_t first, std::uint32_t n, WriteOne&& write_one) {
    for (std::uint32_t i = 0; i < n; ++i) {
      write_one(items[first + i]);
    }
  }
  // The count n, then each of items[first, first + n).
  template <class List, class WriteOne>
  void counted(const List& items, std::uint32_t first, std::uint32_t n, WriteOne&& write_one) {
    count(n);
    each(items, first, n, write_one);
  }

  // A 4.1+ byte count: reserve it now, fill it with end_sized() after the body.
  std::size_t begin_sized() {
    const std::size_t at = out_.size();
    u32(0);
    return at;
  }
  void end_sized(std::size_t at) {
    const auto bytes = static_cast<std::uint32_t>(out_.size() - at - 4);
    for (std::size_t i = 0; i < 4; ++i) {
      out_[at + i] = static_cast<std::uint8_t>(bytes >> (8 * i));
    }
  }

  Expected<void> finish() {
    const std::size_t payload = out_.size() - kHeaderBytes;
    if (payload > std::numeric_limits<std::uint16_t>::max()) {
      return make_error("NatNet payload of " + std::to_string(payload) +
                        " bytes exceeds the 16-bit size field");
    }
    out_[2] = static_cast<std::uint8_t>(payload & 0xFFU);
    out_[3] = static_cast<std::uint8_t>(payload >> 8);
    return {};
  }

 private:
  void le(std::uint64_t v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }
  }
  Datagram& out_;
};

// A list count, followed in 4.1+ by the byte count of its body.
class SizedList {
 public:
  SizedList(Writer& w, const Version& v, std::size_t n) : w_(w) {
    w_.count(n);
    if (v.at_least(4, 1)) {
      at_ = w_.begin_sized();
      sized_ = true;
    }
  }
  ~SizedList() {
    if (sized_) {
      w_.end_sized(at_);
    }
  }
  SizedList(const SizedList&) = delete;
  SizedList& operator=(const SizedList&) = delete;

 private:
  Writer& w_;
  std::size_t at_ = 0;
  bool sized_ = false;
};

void write_rigid_body(Writer& w, const Version& v, const RigidBody& body,
                      const FrameOfData& frame) {
  w.i32(body.id);
  w.vec3(body.position_m);
  w.quat(body.orientation);
  if (!v.at_least(3, 0)) {
    const auto& markers = frame.rigid_body_markers;
    w.counted(markers, body.first_marker, body.marker_count,
              [&](const RigidBodyMarker& m) { w.vec3(m.position_m); });
    if (v.at_least(2, 0)) {
      w.each(markers, body.first_marker, body.marker_count,
             [&](const RigidBodyMarker& m) { w.i32(m.id); });
      w.each(markers, body.first_marker, body.marker_count,
             [&](const RigidBodyMarker& m) { w.f32(m.size_m); });
    }
  }
  if (v.at_least(2, 0)) {
    w.f32(body.mean_error_m);
  }
  if (v.at_least(2, 6)) {
    w.i16(body.params);
  }
}

void write_analog(Writer& w, const Version& v, const BoundedVec<AnalogDevice>& devices,
                  const FrameOfData& f) {
  const SizedList list(w, v, devices.size());
  for (const AnalogDevice& device : devices) {
    w.i32(device.id);
    w.counted(f.analog_channels, device.first_channel, device.channel_count,
              [&](const AnalogChannel& channel) {
                w.counted(f.analog_samples, channel.first_sample, channel.sample_count,
                          [&](float sample) { w.f32(sample); });
              });
  }
}

void write_frame_body(Writer& w, const Version& v, const FrameOfData& f) {
  w.i32(f.frame_number);
  {
    const SizedList list(w, v, f.marker_sets.size());
    for (const MarkerSet& set : f.marker_sets) {
      w.cstr(set.name);
      w.counted(f.marker_set_markers, set.first_marker, set.marker_count,
                [&](const Vec3& p) { w.vec3(p); });
    }
  }
  {
    const SizedList list(w, v, f.legacy_markers.size());
    for (const Vec3& p : f.legacy_markers) {
      w.vec3(p);
    }
  }
  {
    const SizedList list(w, v, f.rigid_bodies.size());
    for (const RigidBody& body : f.rigid_bodies) {
      write_rigid_body(w, v, body, f);
    }
  }
  if (v.at_least(2, 1)) {
    const SizedList list(w, v, f.skeletons.size());
    for (const Skeleton& skeleton : f.skeletons) {
      w.i32(skeleton.id);
      w.counted(f.skeleton_bones, skeleton.first_bone, skeleton.bone_count,
                [&](const RigidBody& bone) { write_rigid_body(w, v, bone, f); });
    }
  }
  if (v.at_least(4, 1)) {
    const SizedList list(w, v, f.assets.size());
    for (const Asset& asset : f.assets) {
      w.i32(asset.id);
      w.counted(f.asset_rigid_bodies, asset.first_rigid_body, asset.rigid_body_count,
                [&](const RigidBody& body) { write_rigid_body(w, v, body, f); });
      w.counted(f.asset_markers, asset.first_marker, asset.marker_count, [&](const AssetMarker& m) {
        w.i32(m.id);
        w.vec3(m.position_m);
        w.f32(m.size_m);
        w.i16(m.params);
        w.f32(m.residual_m);
      });
    }
  }
  if (v.at_least(2, 3)) {
    const SizedList list(w, v, f.labeled_markers.size());
    for (const LabeledMarker& m : f.labeled_markers) {
      w.i32(m.id);
      w.vec3(m.position_m);
      w.f32(m.size_m);
      if (v.at_least(2, 6)) {
        w.i16(m.params);
      }
      if (v.at_least(3, 0)) {
        w.f32(m.residual_m);
      }
    }
  }
  if (v.at_least(2, 9)) {
    write_analog(w, v, f.force_plates, f);
  }
  if (v.at_least(2, 11)) {
    write_analog(w, v, f.devices, f);
  }
  if (!v.at_least(3, 0)) {
    w.f32(f.legacy_latency);
  }
  w.u32(f.timecode);
  w.u32(f.timecode_subframe);
  if (v.at_least(2, 7)) {
    w.f64(f.timestamp_s);
  } else if (v.at_least(2, 6)) {
    w.f32(static_cast<float>(f.timestamp_s));
  }
  if (v.at_least(3, 0)) {
    w.u64(f.mid_exposure_ticks);
    w.u64(f.data_received_ticks);
    w.u64(f.transmit_ticks);
  }
  if (v.at_least(4, 1)) {
    w.u32(f.precision_seconds);
    w.u32(f.precision_fraction);
  }
  if (v.at_least(2, 6)) {
    w.i16(f.params);
  }
  w.i32(0);  // end of data
}

void write_rigid_body_description(Writer& w, const Version& v, const RigidBodyDescription& body,
                                  const ModelDefinitions& m) {
  if (v.at_least(2, 0)) {
    w.cstr(body.name);
  }
  w.i32(body.id);
  w.i32(body.parent_id);
  w.vec3(body.offset_m);
  if (v.at_least(4, 2)) {
    w.quat(body.rotation_offset);
  }
  if (!v.at_least(3, 0)) {
    return;
  }
  const auto& markers = m.rigid_body_markers;
  w.counted(markers, body.first_marker, body.marker_count,
            [&](const RigidBodyDescriptionMarker& marker) { w.vec3(marker.position_m); });
  w.each(markers, body.first_marker, body.marker_count,
         [&](const RigidBodyDescriptionMarker& marker) { w.i32(marker.active_label); });
  if (v.at_least(4, 0)) {
    w.each(markers, body.first_marker, body.marker_count,
           [&](const RigidBodyDescriptionMarker& marker) { w.cstr(marker.name); });
  }
}

void write_names(Writer& w, const ModelDefinitions& m, std::uint32_t first, std::uint32_t n) {
  w.counted(m.names, first, n, [&](std::string_view name) { w.cstr(name); });
}

void write_description(Writer& w, const Version& v, const DescriptionRef& ref,
                       const ModelDefinitions& m) {
  switch (ref.type) {
    case DescriptionType::kMarkerSet: {
      const MarkerSetDescription& set = m.marker_sets[ref.index];
      w.cstr(set.name);
      write_names(w, m, set.first_name, set.name_count);
      return;
    }
    case DescriptionType::kRigidBody:
      write_rigid_body_description(w, v, m.rigid_bodies[ref.index], m);
      return;
    case DescriptionType::kSkeleton: {
      const SkeletonDescription& skeleton = m.skeletons[ref.index];
      w.cstr(skeleton.name);
      w.i32(skeleton.id);
      w.counted(
          m.bones, skeleton.first_bone, skeleton.bone_count,
          [&](const RigidBodyDescription& bone) { write_rigid_body_description(w, v, bone, m); });
      return;
    }
    case DescriptionType::kForcePlate: {
      const ForcePlateDescription& plate = m.force_plates[ref.index];
      w.i32(plate.id);
      w.cstr(plate.serial);
      w.f32(plate.width);
      w.f32(plate.length);
      w.vec3(plate.origin);
      for (int i = 0; i < 12 * 12 + 4 * 3; ++i) {
        w.f32(0.0F);  // calibration matrix and corners: not kept by the decoder
      }
      w.i32(plate.plate_type);
      w.i32(plate.channel_data_type);
      write_names(w, m, plate.first_channel_name, plate.channel_count);
      return;
    }
    case DescriptionType::kDevice: {
      const DeviceDescription& device = m.devices[ref.index];
      w.i32(device.id);
      w.cstr(device.name);
      w.cstr(device.serial);
      w.i32(device.device_type);
      w.i32(device.channel_data_type);
      write_names(w, m, device.first_channel_name, device.channel_count);
      return;
    }
    case DescriptionType::kCamera: {
      const CameraDescription& camera = m.cameras[ref.index];
      w.cstr(camera.name);
      w.vec3(camera.position_m);
      w.quat(camera.orientation);
      return;
    }
    case DescriptionType::kAsset: {
      const AssetDescription& asset = m.assets[ref.index];
      w.cstr(asset.name);
      w.i32(asset.asset_type);
      w.i32(asset.id);
      w.counted(
          m.asset_rigid_bodies, asset.first_rigid_body, asset.rigid_body_count,
          [&](const RigidBodyDescription& body) { write_rigid_body_description(w, v, body, m); });
      w.counted(m.asset_markers, asset.first_marker, asset.marker_count,
                [&](const AssetDescriptionMarker& marker) {
                  w.cstr(marker.name);
                  w.i32(marker.id);
                  w.vec3(marker.position_m);
                  w.f32(marker.size_m);
                  w.i16(marker.params);
                });
      return;
    }
  }
}

// A message whose payload is one NUL-terminated string.
Expected<void> encode_text(Datagram& out, MessageId id, std::string_view text) {
  Writer w(out, id);
  w.cstr(text);
  return w.finish();
}

}  // namespace

Expected<void> encode_connect(Datagram& out, const ConnectRequest& request, MessageId id) {
  Writer w(out, id);
  if (request.has_sender) {
    w.fixed_cstr(request.app_name, kNameFieldBytes);
    w.version(request.app_version);
    w.version(request.natnet_version);
    if (request.has_options) {
      w.u8(request.subscribed_data_only ? 1 : 0);
      w.version(request.requested_bitstream);
    }
  }
  return w.finish();
}

Expected<void> encode_server_info(Datagram& out, const ServerInfo& info) {
  Writer w(out, MessageId::kServerInfo);
  w.fixed_cstr(info.app_name, kNameFieldBytes);
  w.version(info.app_version);
  w.version(info.natnet_version);
  if (info.connection_info_valid) {
    w.u64(info.clock_frequency_hz);
    w.u16(info.data_port);
    w.u8(info.multicast ? 1 : 0);
    for (const std::uint8_t octet : info.multicast_group) {
      w.u8(octet);
    }
  }
  return w.finish();
}

Expected<void> encode_request(Datagram& out, std::string_view command) {
  return encode_text(out, MessageId::kRequest, command);
}

Expected<void> encode_response_value(Datagram& out, std::uint32_t value_bits) {
  Writer w(out, MessageId::kResponse);
  w.u32(value_bits);
  return w.finish();
}

Expected<void> encode_response_text(Datagram& out, std::string_view text) {
  return encode_text(out, MessageId::kResponse, text);
}

Expected<void> encode_message_string(Datagram& out, std::string_view text) {
  return encode_text(out, MessageId::kMessageString, text);
}

Expected<void> encode_echo_request(Datagram& out, std::uint64_t client_stamp) {
  Writer w(out, MessageId::kEchoRequest);
  w.u64(client_stamp);
  return w.finish();
}

Expected<void> encode_echo_response(Datagram& out, const EchoResponse& echo) {
  Writer w(out, MessageId::kEchoResponse);
  w.u64(echo.client_stamp);
  w.u64(echo.server_ticks);
  return w.finish();
}

Expected<void> encode_empty(Datagram& out, MessageId id) {
  Writer w(out, id);
  return w.finish();
}

Expected<void> encode_frame(Datagram& out, const Version& version, const FrameOfData& frame) {
  if (!version.known() || !version.at_least(2, 0)) {
    return make_error("cannot encode a frame for NatNet " + to_string(version), "version");
  }
  Writer w(out, MessageId::kFrameOfData);
  write_frame_body(w, version, frame);
  return w.finish();
}

Expected<void> encode_model_definitions(Datagram& out, const Version& version,
                                        const ModelDefinitions& models) {
  if (!version.known() || !version.at_least(2, 0)) {
    return make_error("cannot encode model definitions for NatNet " + to_string(version),
                      "version");
  }
  Writer w(out, MessageId::kModelDef);
  w.count(models.order.size());
  for (const DescriptionRef& ref : models.order) {
    w.i32(static_cast<std::int32_t>(ref.type));
    std::size_t at = 0;
    if (version.at_least(4, 1)) {
      at = w.begin_sized();
    }
    write_description(w, version, ref, models);
    if (version.at_least(4, 1)) {
      w.end_sized(at);
    }
  }
  return w.finish();
}

}  // namespace fbpf::core::proto::natnet
