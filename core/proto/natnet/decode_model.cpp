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

// A counted list of names (`count_field`, then one `name_field` each) kept in m.names.
void read_name_list(Cursor& c, const char* count_field, const char* name_field, ModelDefinitions& m,
                    std::uint32_t& first, std::uint32_t& stored) {
  const std::uint32_t n = c.count(count_field, 1);
  first = static_cast<std::uint32_t>(m.names.size());
  stored = detail::read_kept(c, n, m.names, m.truncated, [&] { return c.cstr(name_field); });
}

RigidBodyDescription read_rigid_body_description(Cursor& c, const Version& v, ModelDefinitions& m) {
  RigidBodyDescription body;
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
    return body;
  }
  std::size_t per_marker = kVec3Bytes + 4;
  if (v.at_least(4, 0)) {
    per_marker += 1;
  }
  const std::uint32_t n = c.count("rigid_body_description.marker_count", per_marker);
  auto& markers = m.rigid_body_markers;
  body.first_marker = static_cast<std::uint32_t>(markers.size());
  body.marker_count = detail::read_kept(c, n, markers, m.truncated, [&] {
    return RigidBodyDescriptionMarker{c.vec3("rigid_body_description.marker_position"), 0, {}};
  });
  detail::read_column(c, n, markers, body.first_marker, body.marker_count,
                      &RigidBodyDescriptionMarker::active_label,
                      [&] { return c.i32("rigid_body_description.marker_label"); });
  if (v.at_least(4, 0)) {
    detail::read_column(c, n, markers, body.first_marker, body.marker_count,
                        &RigidBodyDescriptionMarker::name,
                        [&] { return c.cstr("rigid_body_description.marker_name"); });
  }
  return body;
}

// Reads a count (`count_field`) and that many rigid-body descriptions into `out`, the first
// stored one at `first`; returns how many were stored.
std::uint32_t read_rigid_body_descriptions(Cursor& c, const Version& v, const char* count_field,
                                           BoundedVec<RigidBodyDescription>& out,
                                           std::uint32_t& first, ModelDefinitions& m) {
  const std::uint32_t n = c.count(count_field, rigid_body_description_min_bytes(v));
  first = static_cast<std::uint32_t>(out.size());
  return detail::read_kept(c, n, out, m.truncated,
                           [&] { return read_rigid_body_description(c, v, m); });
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
  read_name_list(c, "marker_set_description.marker_count", "marker_set_description.marker_name", m,
                 set.first_name, set.name_count);
  store(c, m.marker_sets, set, DescriptionType::kMarkerSet, m);
}

void read_skeleton(Cursor& c, const Version& v, ModelDefinitions& m) {
  SkeletonDescription skeleton;
  skeleton.name = c.cstr("skeleton_description.name");
  skeleton.id = c.i32("skeleton_description.id");
  skeleton.bone_count = read_rigid_body_descriptions(c, v, "skeleton_description.bone_count",
                                                     m.bones, skeleton.first_bone, m);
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
  read_name_list(c, "force_plate_description.channel_count", "force_plate_description.channel_name",
                 m, plate.first_channel_name, plate.channel_count);
  store(c, m.force_plates, plate, DescriptionType::kForcePlate, m);
}

void read_device(Cursor& c, ModelDefinitions& m) {
  DeviceDescription device;
  device.id = c.i32("device_description.id");
  device.name = c.cstr("device_description.name");
  device.serial = c.cstr("device_description.serial");
  device.device_type = c.i32("device_description.device_type");
  device.channel_data_type = c.i32("device_description.channel_data_type");
  read_name_list(c, "device_description.channel_count", "device_description.channel_name", m,
                 device.first_channel_name, device.channel_count);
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
  asset.rigid_body_count = read_rigid_body_descriptions(
      c, v, "asset_description.rigid_body_count", m.asset_rigid_bodies, asset.first_rigid_body, m);
  const std::uint32_t markers = c.count("asset_description.marker_count", kAssetMarkerMinBytes);
  asset.first_marker = static_cast<std::uint32_t>(m.asset_markers.size());
  asset.marker_count = detail::read_kept(c, markers, m.asset_markers, m.truncated, [&] {
    AssetDescriptionMarker marker;
    marker.name = c.cstr("asset_description.marker_name");
    detail::read_marker_run(c,
                            {"asset_description.marker_id", "asset_description.marker_position",
                             "asset_description.marker_size", "asset_description.marker_params"},
                            marker);
    return marker;
  });
  store(c, m.assets, asset, DescriptionType::kAsset, m);
}

// One description's body; false (with an error or a skip) for types this version lacks.
void read_description(Cursor& c, const Version& v, std::int32_t type, std::size_t type_offset,
                      ModelDefinitions& m) {
  switch (static_cast<DescriptionType>(type)) {
    case DescriptionType::kMarkerSet:
      read_marker_set(c, m);
      return;
    case DescriptionType::kRigidBody:
      store(c, m.rigid_bodies, read_rigid_body_description(c, v, m), DescriptionType::kRigidBody,
            m);
      return;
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

DecodeResult decode_model_definitions(Bytes datagram, const Version& v, ModelDefinitions& out) {
  auto cursor = detail::open_versioned(datagram, v, MessageId::kModelDef, out);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  Cursor& c = *cursor;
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
