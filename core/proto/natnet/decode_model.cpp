// NAT_MODELDEF: the description list (research note §5), with the 4.1 sizes and the 4.2
// rigid-body rotation offset.
#include <cstddef>

#include "core/proto/natnet/cursor.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/decode_detail.hpp"

namespace fbpf::core::proto::natnet {

namespace {

constexpr std::size_t kVec3Bytes = 12;
constexpr std::size_t kForcePlateMatrixBytes = 12 * 12 * 4;
constexpr std::size_t kForcePlateCornerBytes = 4 * 3 * 4;

constexpr std::size_t rigid_body_description_min_bytes(const Version& v) {
  std::size_t bytes = 4 + 4 + kVec3Bytes;
  if (v.at_least(2, 0)) {
    bytes += 1;  // name
  }
  if (v.at_least(4, 2)) {
    bytes += 16;
  }
  if (v.at_least(3, 0)) {
    bytes += 4;
  }
  return bytes;
}

void read_name_list(Cursor& c, std::uint32_t n, const char* field, ModelDefinitions& m,
                    std::uint32_t& first, std::uint32_t& stored) {
  first = static_cast<std::uint32_t>(m.names.size());
  stored = 0;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const std::string_view name = c.cstr(field);
    if (detail::keep(c, m.names, name, m.truncated)) {
      ++stored;
    }
  }
}

void read_rigid_body_description(Cursor& c, const Version& v, RigidBodyDescription& body,
                                 ModelDefinitions& m) {
  if (v.at_least(2, 0)) {
    body.name = c.cstr("rigid_body_description.name");
  }
  body.id = c.i32("rigid_body_description.id");
  body.parent_id = c.i32("rigid_body_description.parent_id");
  body.offset_m = c.vec3("rigid_body_description.offset");
  if (v.at_least(4, 2)) {
    body.rotation_offset = c.quat("rigid_body_description.rotation_offset");
  }
  if (!v.at_least(3, 0)) {
    return;
  }
  std::size_t per_marker = kVec3Bytes + 4;
  if (v.at_least(4, 0)) {
    per_marker += 1;
  }
  const std::uint32_t n = c.count("rigid_body_description.marker_count", per_marker);
  body.first_marker = static_cast<std::uint32_t>(m.rigid_body_markers.size());
  std::uint32_t stored = 0;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const Vec3 p = c.vec3("rigid_body_description.marker_position");
    if (detail::keep(c, m.rigid_body_markers, RigidBodyDescriptionMarker{p, 0, {}}, m.truncated)) {
      ++stored;
    }
  }
  body.marker_count = stored;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const std::int32_t label = c.i32("rigid_body_description.marker_label");
    if (i < stored) {
      m.rigid_body_markers[body.first_marker + i].active_label = label;
    }
  }
  if (v.at_least(4, 0)) {
    for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
      const std::string_view name = c.cstr("rigid_body_description.marker_name");
      if (i < stored) {
        m.rigid_body_markers[body.first_marker + i].name = name;
      }
    }
  }
}

// Reads `n` rigid-body descriptions into `out`; returns how many were stored.
std::uint32_t read_rigid_body_descriptions(Cursor& c, const Version& v, std::uint32_t n,
                                           BoundedVec<RigidBodyDescription>& out,
                                           ModelDefinitions& m) {
  std::uint32_t stored = 0;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    RigidBodyDescription body;
    read_rigid_body_description(c, v, body, m);
    if (detail::keep(c, out, body, m.truncated)) {
      ++stored;
    }
  }
  return stored;
}

template <class T>
void store(Cursor& c, BoundedVec<T>& list, const T& item, DescriptionType type,
           ModelDefinitions& m) {
  if (detail::keep(c, list, item, m.truncated) &&
      !m.order.push_back(DescriptionRef{type, static_cast<std::uint32_t>(list.size() - 1)})) {
    m.truncated = true;
  }
}

void read_marker_set(Cursor& c, ModelDefinitions& m) {
  MarkerSetDescription set;
  set.name = c.cstr("marker_set_description.name");
  const std::uint32_t n = c.count("marker_set_description.marker_count", 1);
  read_name_list(c, n, "marker_set_description.marker_name", m, set.first_name, set.name_count);
  store(c, m.marker_sets, set, DescriptionType::kMarkerSet, m);
}

void read_skeleton(Cursor& c, const Version& v, ModelDefinitions& m) {
  SkeletonDescription skeleton;
  skeleton.name = c.cstr("skeleton_description.name");
  skeleton.id = c.i32("skeleton_description.id");
  const std::uint32_t n =
      c.count("skeleton_description.bone_count", rigid_body_description_min_bytes(v));
  skeleton.first_bone = static_cast<std::uint32_t>(m.bones.size());
  skeleton.bone_count = read_rigid_body_descriptions(c, v, n, m.bones, m);
  store(c, m.skeletons, skeleton, DescriptionType::kSkeleton, m);
}

void read_force_plate(Cursor& c, ModelDefinitions& m) {
  ForcePlateDescription plate;
  plate.id = c.i32("force_plate_description.id");
  plate.serial = c.cstr("force_plate_description.serial");
  plate.width = c.f32("force_plate_description.width");
  plate.length = c.f32("force_plate_description.length");
  plate.origin = c.vec3("force_plate_description.origin");
  (void)c.skip(kForcePlateMatrixBytes, "force_plate_description.calibration_matrix");
  (void)c.skip(kForcePlateCornerBytes, "force_plate_description.corners");
  plate.plate_type = c.i32("force_plate_description.plate_type");
  plate.channel_data_type = c.i32("force_plate_description.channel_data_type");
  const std::uint32_t n = c.count("force_plate_description.channel_count", 1);
  read_name_list(c, n, "force_plate_description.channel_name", m, plate.first_channel_name,
                 plate.channel_count);
  store(c, m.force_plates, plate, DescriptionType::kForcePlate, m);
}

void read_device(Cursor& c, ModelDefinitions& m) {
  DeviceDescription device;
  device.id = c.i32("device_description.id");
  device.name = c.cstr("device_description.name");
  device.serial = c.cstr("device_description.serial");
  device.device_type = c.i32("device_description.device_type");
  device.channel_data_type = c.i32("device_description.channel_data_type");
  const std::uint32_t n = c.count("device_description.channel_count", 1);
  read_name_list(c, n, "device_description.channel_name", m, device.first_channel_name,
                 device.channel_count);
  store(c, m.devices, device, DescriptionType::kDevice, m);
}

void read_camera(Cursor& c, ModelDefinitions& m) {
  CameraDescription camera;
  camera.name = c.cstr("camera_description.name");
  camera.position_m = c.vec3("camera_description.position");
  camera.orientation = c.quat("camera_description.orientation");
  store(c, m.cameras, camera, DescriptionType::kCamera, m);
}

void read_asset(Cursor& c, const Version& v, ModelDefinitions& m) {
  constexpr std::size_t kAssetMarkerMinBytes = 1 + 4 + kVec3Bytes + 4 + 2;
  AssetDescription asset;
  asset.name = c.cstr("asset_description.name");
  asset.asset_type = c.i32("asset_description.type");
  asset.id = c.i32("asset_description.id");
  const std::uint32_t bodies =
      c.count("asset_description.rigid_body_count", rigid_body_description_min_bytes(v));
  asset.first_rigid_body = static_cast<std::uint32_t>(m.asset_rigid_bodies.size());
  asset.rigid_body_count = read_rigid_body_descriptions(c, v, bodies, m.asset_rigid_bodies, m);
  const std::uint32_t markers = c.count("asset_description.marker_count", kAssetMarkerMinBytes);
  asset.first_marker = static_cast<std::uint32_t>(m.asset_markers.size());
  for (std::uint32_t i = 0; i < markers && c.ok(); ++i) {
    AssetDescriptionMarker marker;
    marker.name = c.cstr("asset_description.marker_name");
    marker.id = c.i32("asset_description.marker_id");
    marker.position_m = c.vec3("asset_description.marker_position");
    marker.size_m = c.f32("asset_description.marker_size");
    marker.params = c.i16("asset_description.marker_params");
    if (detail::keep(c, m.asset_markers, marker, m.truncated)) {
      ++asset.marker_count;
    }
  }
  store(c, m.assets, asset, DescriptionType::kAsset, m);
}

// One description's body; false (with an error or a skip) for types this version lacks.
void read_description(Cursor& c, const Version& v, std::int32_t type, std::size_t type_offset,
                      ModelDefinitions& m) {
  switch (static_cast<DescriptionType>(type)) {
    case DescriptionType::kMarkerSet:
      read_marker_set(c, m);
      return;
    case DescriptionType::kRigidBody: {
      RigidBodyDescription body;
      read_rigid_body_description(c, v, body, m);
      store(c, m.rigid_bodies, body, DescriptionType::kRigidBody, m);
      return;
    }
    case DescriptionType::kSkeleton:
      read_skeleton(c, v, m);
      return;
    case DescriptionType::kForcePlate:
      if (v.at_least(3, 0)) {
        read_force_plate(c, m);
        return;
      }
      break;
    case DescriptionType::kDevice:
      if (v.at_least(3, 0)) {
        read_device(c, m);
        return;
      }
      break;
    case DescriptionType::kCamera:
      read_camera(c, m);
      return;
    case DescriptionType::kAsset:
      if (v.at_least(4, 1)) {
        read_asset(c, v, m);
        return;
      }
      break;
  }
  c.fail_at(DecodeErrorCode::kUnsupported, "description.type", type_offset);
}

}  // namespace

DecodeResult decode_model_definitions(Bytes datagram, const Version& version,
                                      ModelDefinitions& out) {
  out.clear();
  if (!version.known()) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnknownVersion, "version", 0});
  }
  if (!version.at_least(2, 0)) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnsupported, "version", 0});
  }
  auto cursor = detail::open(datagram, MessageId::kModelDef);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  Cursor& c = *cursor;
  const Version& v = version;
  const bool sized = v.at_least(4, 1);
  const std::uint32_t n = c.count("descriptions.count", sized ? 8 : 4);
  out.descriptions_total = n;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const std::size_t type_offset = c.offset();
    const std::int32_t type = c.i32("description.type");
    if (!sized) {
      read_description(c, v, type, type_offset, out);
      continue;
    }
    const std::uint32_t bytes = c.byte_count("description.size");
    const std::size_t end = c.offset() + bytes;
    if (!c.ok()) {
      break;
    }
    if (type < 0 || type > static_cast<std::int32_t>(DescriptionType::kAsset)) {
      (void)c.skip(bytes, "description.body");
      ++out.skipped_unknown;
      continue;
    }
    // Parse the body inside its declared size only, so that a wrong size cannot make the
    // description read into its neighbour.
    Cursor body(datagram.data(), end);
    (void)body.skip(c.offset(), "description.body");
    read_description(body, v, type, type_offset, out);
    if (!detail::close_sized(body, v, end, "description.size")) {
      return Unexpected(body.error());
    }
    (void)c.skip(bytes, "description.body");
  }
  return detail::finish(c, "model_def.end");
}

}  // namespace fbpf::core::proto::natnet
