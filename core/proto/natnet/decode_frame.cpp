// NAT_FRAMEOFDATA, field by field, with the official major/minor gates (research note §4).
#include <cstddef>

#include "core/proto/natnet/cursor.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/decode_detail.hpp"

namespace fbpf::core::proto::natnet {

namespace {

constexpr std::size_t kVec3Bytes = 12;
constexpr std::size_t kQuatBytes = 16;

// The smallest rigid-body record of this version (no markers), for count sanity checks.
constexpr std::size_t rigid_body_min_bytes(const Version& v) {
  std::size_t bytes = 4 + kVec3Bytes + kQuatBytes;
  if (!v.at_least(3, 0)) {
    bytes += 4;  // marker count
  }
  if (v.at_least(2, 0)) {
    bytes += 4;  // mean error
  }
  if (v.at_least(2, 6)) {
    bytes += 2;  // params
  }
  return bytes;
}

constexpr std::size_t labeled_marker_bytes(const Version& v) {
  std::size_t bytes = 4 + kVec3Bytes + 4;
  if (v.at_least(2, 6)) {
    bytes += 2;
  }
  if (v.at_least(3, 0)) {
    bytes += 4;
  }
  return bytes;
}

// A list: its count and, in 4.1+, the byte count of its body that follows.
struct Section {
  std::uint32_t count = 0;
  bool sized = false;
  std::size_t end = 0;
};

Section open_section(Cursor& c, const Version& v, const char* count_field, const char* bytes_field,
                     std::size_t min_element_bytes) {
  Section s;
  s.count = c.count(count_field, min_element_bytes);
  if (v.at_least(4, 1)) {
    const std::size_t at = c.offset();
    const std::uint32_t bytes = c.byte_count(bytes_field);
    if (c.ok() && static_cast<std::size_t>(s.count) * min_element_bytes > bytes) {
      c.fail_at(DecodeErrorCode::kBadCount, count_field, at - 4);
    }
    s.sized = true;
    s.end = c.offset() + bytes;
  }
  return s;
}

bool close_section(Cursor& c, const Version& v, const Section& s, const char* bytes_field) {
  return !s.sized ? c.ok() : detail::close_sized(c, v, s.end, bytes_field);
}

// One rigid-body record (also skeleton bones and asset rigid bodies). `markers` receives the
// marker list of pre-3.0 streams; `frame` tracks truncation.
void read_rigid_body(Cursor& c, const Version& v, RigidBody& body,
                     BoundedVec<RigidBodyMarker>& markers, FrameOfData& frame) {
  body.id = c.i32("rigid_body.id");
  body.position_m = c.vec3("rigid_body.position");
  body.orientation = c.quat("rigid_body.orientation");
  if (!v.at_least(3, 0)) {
    std::size_t per_marker = kVec3Bytes;
    if (v.at_least(2, 0)) {
      per_marker += 8;  // id and size
    }
    const std::uint32_t n = c.count("rigid_body.marker_count", per_marker);
    body.first_marker = static_cast<std::uint32_t>(markers.size());
    std::uint32_t stored = 0;
    for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
      const Vec3 p = c.vec3("rigid_body.marker_position");
      if (detail::keep(c, markers, RigidBodyMarker{p, 0, 0.0F}, frame.truncated)) {
        ++stored;
      }
    }
    body.marker_count = stored;
    if (v.at_least(2, 0)) {
      for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
        const std::int32_t id = c.i32("rigid_body.marker_id");
        if (i < stored) {
          markers[body.first_marker + i].id = id;
        }
      }
      for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
        const float size = c.f32("rigid_body.marker_size");
        if (i < stored) {
          markers[body.first_marker + i].size_m = size;
        }
      }
    }
  }
  if (v.at_least(2, 0)) {
    body.mean_error_m = c.f32("rigid_body.mean_error");
  }
  if (v.at_least(2, 6)) {
    body.params = c.i16("rigid_body.params");
  }
}

// Reads `n` rigid-body records into `out`; returns how many were stored.
std::uint32_t read_rigid_bodies(Cursor& c, const Version& v, std::uint32_t n,
                                BoundedVec<RigidBody>& out, FrameOfData& frame) {
  std::uint32_t stored = 0;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    RigidBody body;
    read_rigid_body(c, v, body, frame.rigid_body_markers, frame);
    if (detail::keep(c, out, body, frame.truncated)) {
      ++stored;
    }
  }
  return stored;
}

void read_marker_sets(Cursor& c, const Version& v, FrameOfData& f) {
  const Section s = open_section(c, v, "marker_sets.count", "marker_sets.bytes", 5);
  f.marker_sets_total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    MarkerSet set;
    set.name = c.cstr("marker_set.name");
    const std::uint32_t n = c.count("marker_set.marker_count", kVec3Bytes);
    set.first_marker = static_cast<std::uint32_t>(f.marker_set_markers.size());
    for (std::uint32_t m = 0; m < n && c.ok(); ++m) {
      const Vec3 p = c.vec3("marker_set.marker");
      if (detail::keep(c, f.marker_set_markers, p, f.truncated)) {
        ++set.marker_count;
      }
    }
    detail::keep(c, f.marker_sets, set, f.truncated);
  }
  close_section(c, v, s, "marker_sets.bytes");
}

void read_legacy_markers(Cursor& c, const Version& v, FrameOfData& f) {
  const Section s = open_section(c, v, "legacy_markers.count", "legacy_markers.bytes", kVec3Bytes);
  f.legacy_markers_total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    const Vec3 p = c.vec3("legacy_marker");
    detail::keep(c, f.legacy_markers, p, f.truncated);
  }
  close_section(c, v, s, "legacy_markers.bytes");
}

void read_skeletons(Cursor& c, const Version& v, FrameOfData& f) {
  const Section s = open_section(c, v, "skeletons.count", "skeletons.bytes", 8);
  f.skeletons_total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    Skeleton skeleton;
    skeleton.id = c.i32("skeleton.id");
    const std::uint32_t bones = c.count("skeleton.bone_count", rigid_body_min_bytes(v));
    skeleton.first_bone = static_cast<std::uint32_t>(f.skeleton_bones.size());
    skeleton.bone_count = read_rigid_bodies(c, v, bones, f.skeleton_bones, f);
    detail::keep(c, f.skeletons, skeleton, f.truncated);
  }
  close_section(c, v, s, "skeletons.bytes");
}

void read_assets(Cursor& c, const Version& v, FrameOfData& f) {
  constexpr std::size_t kAssetMarkerBytes = 4 + kVec3Bytes + 4 + 2 + 4;
  const Section s = open_section(c, v, "assets.count", "assets.bytes", 12);
  f.assets_total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    Asset asset;
    asset.id = c.i32("asset.id");
    const std::uint32_t bodies = c.count("asset.rigid_body_count", rigid_body_min_bytes(v));
    asset.first_rigid_body = static_cast<std::uint32_t>(f.asset_rigid_bodies.size());
    asset.rigid_body_count = read_rigid_bodies(c, v, bodies, f.asset_rigid_bodies, f);
    const std::uint32_t markers = c.count("asset.marker_count", kAssetMarkerBytes);
    asset.first_marker = static_cast<std::uint32_t>(f.asset_markers.size());
    for (std::uint32_t m = 0; m < markers && c.ok(); ++m) {
      AssetMarker marker;
      marker.id = c.i32("asset_marker.id");
      marker.position_m = c.vec3("asset_marker.position");
      marker.size_m = c.f32("asset_marker.size");
      marker.params = c.i16("asset_marker.params");
      marker.residual_m = c.f32("asset_marker.residual");
      if (detail::keep(c, f.asset_markers, marker, f.truncated)) {
        ++asset.marker_count;
      }
    }
    detail::keep(c, f.assets, asset, f.truncated);
  }
  close_section(c, v, s, "assets.bytes");
}

void read_labeled_markers(Cursor& c, const Version& v, FrameOfData& f) {
  const Section s =
      open_section(c, v, "labeled_markers.count", "labeled_markers.bytes", labeled_marker_bytes(v));
  f.labeled_markers_total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    LabeledMarker marker;
    marker.id = c.i32("labeled_marker.id");
    marker.position_m = c.vec3("labeled_marker.position");
    marker.size_m = c.f32("labeled_marker.size");
    if (v.at_least(2, 6)) {
      marker.params = c.i16("labeled_marker.params");
    }
    if (v.at_least(3, 0)) {
      marker.residual_m = c.f32("labeled_marker.residual");
    }
    detail::keep(c, f.labeled_markers, marker, f.truncated);
  }
  close_section(c, v, s, "labeled_markers.bytes");
}

// Force plates and devices share one shape: id, channels, samples per channel.
void read_analog(Cursor& c, const Version& v, const char* count_field, const char* bytes_field,
                 BoundedVec<AnalogDevice>& out, std::uint32_t& total, FrameOfData& f) {
  const Section s = open_section(c, v, count_field, bytes_field, 8);
  total = s.count;
  for (std::uint32_t i = 0; i < s.count && c.ok(); ++i) {
    AnalogDevice device;
    device.id = c.i32("analog.id");
    const std::uint32_t channels = c.count("analog.channel_count", 4);
    device.first_channel = static_cast<std::uint32_t>(f.analog_channels.size());
    for (std::uint32_t ch = 0; ch < channels && c.ok(); ++ch) {
      AnalogChannel channel;
      const std::uint32_t samples = c.count("analog.sample_count", 4);
      channel.first_sample = static_cast<std::uint32_t>(f.analog_samples.size());
      for (std::uint32_t k = 0; k < samples && c.ok(); ++k) {
        const float value = c.f32("analog.sample");
        if (detail::keep(c, f.analog_samples, value, f.truncated)) {
          ++channel.sample_count;
        }
      }
      if (detail::keep(c, f.analog_channels, channel, f.truncated)) {
        ++device.channel_count;
      }
    }
    detail::keep(c, out, device, f.truncated);
  }
  close_section(c, v, s, bytes_field);
}

void read_suffix(Cursor& c, const Version& v, FrameOfData& f) {
  if (!v.at_least(3, 0)) {
    f.legacy_latency = c.f32("frame.legacy_latency");
  }
  f.timecode = c.u32("frame.timecode");
  f.timecode_subframe = c.u32("frame.timecode_subframe");
  if (v.at_least(2, 7)) {
    f.timestamp_s = c.f64("frame.timestamp");
  } else if (v.at_least(2, 6)) {
    f.timestamp_s = static_cast<double>(c.f32("frame.timestamp"));
  }
  if (v.at_least(3, 0)) {
    f.has_high_res_stamps = true;
    f.mid_exposure_ticks = c.u64("frame.mid_exposure_stamp");
    f.data_received_ticks = c.u64("frame.data_received_stamp");
    f.transmit_ticks = c.u64("frame.transmit_stamp");
  }
  if (v.at_least(4, 1)) {
    f.has_precision_stamp = true;
    f.precision_seconds = c.u32("frame.precision_seconds");
    f.precision_fraction = c.u32("frame.precision_fraction");
  }
  if (v.at_least(2, 6)) {
    f.params = c.i16("frame.params");
  }
  (void)c.i32("frame.end_of_data");
}

}  // namespace

DecodeResult decode_frame(Bytes datagram, const Version& version, FrameOfData& out) {
  out.clear();
  if (!version.known()) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnknownVersion, "version", 0});
  }
  if (!version.at_least(2, 0)) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnsupported, "version", 0});
  }
  auto cursor = detail::open(datagram, MessageId::kFrameOfData);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  Cursor& c = *cursor;
  const Version& v = version;
  out.frame_number = c.i32("frame.number");
  read_marker_sets(c, v, out);
  read_legacy_markers(c, v, out);
  {
    const Section s =
        open_section(c, v, "rigid_bodies.count", "rigid_bodies.bytes", rigid_body_min_bytes(v));
    out.rigid_bodies_total = s.count;
    read_rigid_bodies(c, v, s.count, out.rigid_bodies, out);
    close_section(c, v, s, "rigid_bodies.bytes");
  }
  if (v.at_least(2, 1)) {
    read_skeletons(c, v, out);
  }
  if (v.at_least(4, 1)) {
    read_assets(c, v, out);
  }
  if (v.at_least(2, 3)) {
    read_labeled_markers(c, v, out);
  }
  if (v.at_least(2, 9)) {
    read_analog(c, v, "force_plates.count", "force_plates.bytes", out.force_plates,
                out.force_plates_total, out);
  }
  if (v.at_least(2, 11)) {
    read_analog(c, v, "devices.count", "devices.bytes", out.devices, out.devices_total, out);
  }
  read_suffix(c, v, out);
  return detail::finish(c, "frame.end");
}

}  // namespace fbpf::core::proto::natnet
