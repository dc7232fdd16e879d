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

// One list of the frame: a section whose items `read_one` reads and `list` keeps; `total` gets
// the count the wire gave.
template <class T, class ReadOne>
void read_section(Cursor& c, const Version& v, const char* count_field, const char* bytes_field,
                  std::size_t min_element_bytes, BoundedVec<T>& list, std::uint32_t& total,
                  FrameOfData& f, ReadOne&& read_one) {
  const Section s = open_section(c, v, count_field, bytes_field, min_element_bytes);
  total = s.count;
  detail::read_kept(c, s.count, list, f.truncated, read_one);
  close_section(c, v, s, bytes_field);
}

// One rigid-body record (also skeleton bones and asset rigid bodies). `markers` receives the
// marker list of pre-3.0 streams; `frame` tracks truncation.
RigidBody read_rigid_body(Cursor& c, const Version& v, BoundedVec<RigidBodyMarker>& markers,
                          FrameOfData& frame) {
  RigidBody body;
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
    body.marker_count = detail::read_kept(c, n, markers, frame.truncated, [&] {
      return RigidBodyMarker{c.vec3("rigid_body.marker_position"), 0, 0.0F};
    });
    if (v.at_least(2, 0)) {
      detail::read_column(c, n, markers, body.first_marker, body.marker_count, &RigidBodyMarker::id,
                          [&] { return c.i32("rigid_body.marker_id"); });
      detail::read_column(c, n, markers, body.first_marker, body.marker_count,
                          &RigidBodyMarker::size_m,
                          [&] { return c.f32("rigid_body.marker_size"); });
    }
  }
  if (v.at_least(2, 0)) {
    body.mean_error_m = c.f32("rigid_body.mean_error");
  }
  if (v.at_least(2, 6)) {
    body.params = c.i16("rigid_body.params");
  }
  return body;
}

// Reads `n` rigid-body records into `out` (its first stored one at `first`); returns how many
// were stored.
std::uint32_t read_rigid_bodies(Cursor& c, const Version& v, std::uint32_t n,
                                BoundedVec<RigidBody>& out, std::uint32_t& first,
                                FrameOfData& frame) {
  first = static_cast<std::uint32_t>(out.size());
  return detail::read_kept(c, n, out, frame.truncated,
                           [&] { return read_rigid_body(c, v, frame.rigid_body_markers, frame); });
}

void read_marker_sets(Cursor& c, const Version& v, FrameOfData& f) {
  read_section(c, v, "marker_sets.count", "marker_sets.bytes", 5, f.marker_sets,
               f.marker_sets_total, f, [&] {
                 MarkerSet set;
                 set.name = c.cstr("marker_set.name");
                 const std::uint32_t n = c.count("marker_set.marker_count", kVec3Bytes);
                 set.first_marker = static_cast<std::uint32_t>(f.marker_set_markers.size());
                 set.marker_count = detail::read_kept(c, n, f.marker_set_markers, f.truncated,
                                                      [&] { return c.vec3("marker_set.marker"); });
                 return set;
               });
}

void read_skeletons(Cursor& c, const Version& v, FrameOfData& f) {
  read_section(
      c, v, "skeletons.count", "skeletons.bytes", 8, f.skeletons, f.skeletons_total, f, [&] {
        Skeleton skeleton;
        skeleton.id = c.i32("skeleton.id");
        const std::uint32_t bones = c.count("skeleton.bone_count", rigid_body_min_bytes(v));
        skeleton.bone_count =
            read_rigid_bodies(c, v, bones, f.skeleton_bones, skeleton.first_bone, f);
        return skeleton;
      });
}

AssetMarker read_asset_marker(Cursor& c) {
  AssetMarker marker;
  detail::read_marker_run(
      c, {"asset_marker.id", "asset_marker.position", "asset_marker.size", "asset_marker.params"},
      marker);
  marker.residual_m = c.f32("asset_marker.residual");
  return marker;
}

void read_assets(Cursor& c, const Version& v, FrameOfData& f) {
  constexpr std::size_t kAssetMarkerBytes = 4 + kVec3Bytes + 4 + 2 + 4;
  read_section(c, v, "assets.count", "assets.bytes", 12, f.assets, f.assets_total, f, [&] {
    Asset asset;
    asset.id = c.i32("asset.id");
    const std::uint32_t bodies = c.count("asset.rigid_body_count", rigid_body_min_bytes(v));
    asset.rigid_body_count =
        read_rigid_bodies(c, v, bodies, f.asset_rigid_bodies, asset.first_rigid_body, f);
    const std::uint32_t markers = c.count("asset.marker_count", kAssetMarkerBytes);
    asset.first_marker = static_cast<std::uint32_t>(f.asset_markers.size());
    asset.marker_count = detail::read_kept(c, markers, f.asset_markers, f.truncated,
                                           [&] { return read_asset_marker(c); });
    return asset;
  });
}

void read_labeled_markers(Cursor& c, const Version& v, FrameOfData& f) {
  read_section(c, v, "labeled_markers.count", "labeled_markers.bytes", labeled_marker_bytes(v),
               f.labeled_markers, f.labeled_markers_total, f, [&] {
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
                 return marker;
               });
}

// Force plates and devices share one shape: id, channels, samples per channel.
void read_analog(Cursor& c, const Version& v, const char* count_field, const char* bytes_field,
                 BoundedVec<AnalogDevice>& out, std::uint32_t& total, FrameOfData& f) {
  read_section(c, v, count_field, bytes_field, 8, out, total, f, [&] {
    AnalogDevice device;
    device.id = c.i32("analog.id");
    const std::uint32_t channels = c.count("analog.channel_count", 4);
    device.first_channel = static_cast<std::uint32_t>(f.analog_channels.size());
    device.channel_count = detail::read_kept(c, channels, f.analog_channels, f.truncated, [&] {
      AnalogChannel channel;
      const std::uint32_t samples = c.count("analog.sample_count", 4);
      channel.first_sample = static_cast<std::uint32_t>(f.analog_samples.size());
      channel.sample_count = detail::read_kept(c, samples, f.analog_samples, f.truncated,
                                               [&] { return c.f32("analog.sample"); });
      return channel;
    });
    return device;
  });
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

DecodeResult decode_frame(Bytes datagram, const Version& v, FrameOfData& out) {
  auto cursor = detail::open_versioned(datagram, v, MessageId::kFrameOfData, out);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  Cursor& c = *cursor;
  out.frame_number = c.i32("frame.number");
  read_marker_sets(c, v, out);
  read_section(c, v, "legacy_markers.count", "legacy_markers.bytes", kVec3Bytes, out.legacy_markers,
               out.legacy_markers_total, out, [&] { return c.vec3("legacy_marker"); });
  read_section(c, v, "rigid_bodies.count", "rigid_bodies.bytes", rigid_body_min_bytes(v),
               out.rigid_bodies, out.rigid_bodies_total, out,
               [&] { return read_rigid_body(c, v, out.rigid_body_markers, out); });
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
