// The NatNet messages as structs. Strings are views into the datagram they were decoded from:
// they stay valid while that buffer does. Lists are BoundedVec with capacities fixed when the
// struct is made (FrameCapacity, ModelCapacity), so decoding into a reused struct never
// allocates; entries beyond a capacity are counted in `*_total` but not stored.
// Layouts: docs/natnet.md §2-§5. Thread context: plain values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet {

inline constexpr std::size_t kHeaderBytes = 4;
// The SDK's largest packet (TYPES MAX_PACKETSIZE); fbpf sizes its buffers at 64 KiB.
inline constexpr std::size_t kMaxPacketBytes = 65503;
inline constexpr std::size_t kReceiveBufferBytes = 65536;
inline constexpr std::size_t kNameFieldBytes = 256;
inline constexpr std::size_t kSenderPayloadBytes = 264;
inline constexpr std::size_t kServerInfoLegacyBytes = 264;  // servers before NatNet 3.0
inline constexpr std::size_t kServerInfoBytes = 279;        // NatNet 3.0 and later

struct Header {
  std::uint16_t id = 0;
  std::uint16_t payload_bytes = 0;
};

// The "sender" block of NAT_CONNECT and NAT_DISCOVERY (264 bytes), with the 4.x connection
// options when present.
struct ConnectRequest {
  bool has_sender = false;  // false: an empty payload (also accepted by Motive)
  std::string_view app_name;
  Version app_version;
  Version natnet_version;
  bool has_options = false;  // SDK 4.x: payload >= 269 bytes
  bool subscribed_data_only = false;
  Version requested_bitstream;  // 0.0.0.0 = the server's current version
};

struct ServerInfo {
  std::string_view app_name;
  Version app_version;
  Version natnet_version;
  bool connection_info_valid = false;    // the 279-byte form (NatNet 3.0+)
  std::uint64_t clock_frequency_hz = 0;  // host high-resolution ticks per second
  std::uint16_t data_port = 0;
  bool multicast = false;
  std::uint8_t multicast_group[4] = {0, 0, 0, 0};  // dotted quad in order
};

// NAT_RESPONSE: exactly 4 bytes (an i32 code or f32 value, same bits), a NUL-terminated
// string that ends the payload, or anything else as opaque bytes (Motive 2.1 answers its own
// "service20" request with 9 binary bytes).
struct Response {
  enum class Form : std::uint8_t { kValue, kText, kBinary };
  Form form = Form::kBinary;
  std::uint32_t value_bits = 0;
  std::string_view text;
  std::span<const std::uint8_t> raw;  // the whole payload
  [[nodiscard]] std::int32_t as_int() const { return static_cast<std::int32_t>(value_bits); }
  [[nodiscard]] float as_float() const;
};

struct EchoResponse {
  std::uint64_t client_stamp = 0;  // the request's payload, echoed
  std::uint64_t server_ticks = 0;  // server high-resolution clock when the request arrived
};

// ---- frame of data ----------------------------------------------------------------------

struct MarkerSet {
  std::string_view name;
  std::uint32_t first_marker = 0;  // index into FrameOfData::marker_set_markers
  std::uint32_t marker_count = 0;  // stored markers
  friend bool operator==(const MarkerSet&, const MarkerSet&) = default;
};

// Rigid-body params bit 0 (NatNet 2.6+).
inline constexpr std::int16_t kRigidBodyTrackingValid = 0x01;

struct RigidBody {
  std::int32_t id = 0;  // Motive's Streaming ID; in skeleton bones (skeleton << 16 | bone)
  Vec3 position_m;
  Quat orientation;
  float mean_error_m = 0.0F;  // NatNet 2.0+
  std::int16_t params = 0;    // NatNet 2.6+
  // Before 3.0 a rigid body carries its markers: index into FrameOfData::rigid_body_markers.
  std::uint32_t first_marker = 0;
  std::uint32_t marker_count = 0;
  [[nodiscard]] bool tracking_valid() const { return (params & kRigidBodyTrackingValid) != 0; }
  friend bool operator==(const RigidBody&, const RigidBody&) = default;
};

struct RigidBodyMarker {
  Vec3 position_m;
  std::int32_t id = 0;  // NatNet 2.0+
  float size_m = 0.0F;  // NatNet 2.0+
  friend bool operator==(const RigidBodyMarker&, const RigidBodyMarker&) = default;
};

struct Skeleton {
  std::int32_t id = 0;
  std::uint32_t first_bone = 0;  // index into FrameOfData::skeleton_bones
  std::uint32_t bone_count = 0;
  friend bool operator==(const Skeleton&, const Skeleton&) = default;
};

// Labeled-marker params bits (TYPES; 0x08 from 3.0).
inline constexpr std::int16_t kMarkerOccluded = 0x01;
inline constexpr std::int16_t kMarkerPointCloudSolved = 0x02;
inline constexpr std::int16_t kMarkerModelSolved = 0x04;
inline constexpr std::int16_t kMarkerHasModel = 0x08;
inline constexpr std::int16_t kMarkerUnlabeled = 0x10;
inline constexpr std::int16_t kMarkerActive = 0x20;
inline constexpr std::int16_t kMarkerEstablished = 0x40;
inline constexpr std::int16_t kMarkerMeasurement = 0x80;

struct LabeledMarker {
  std::int32_t id = 0;  // high 16 bits: model (asset) id; low 16: marker index
  Vec3 position_m;
  float size_m = 0.0F;
  std::int16_t params = 0;  // NatNet 2.6+
  float residual_m = 0.0F;  // NatNet 3.0+, metres per ray
  [[nodiscard]] std::int32_t model_id() const {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(id) >> 16);
  }
  [[nodiscard]] std::int32_t marker_index() const {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(id) & 0xFFFFU);
  }
  [[nodiscard]] bool occluded() const { return (params & kMarkerOccluded) != 0; }
  [[nodiscard]] bool point_cloud_solved() const { return (params & kMarkerPointCloudSolved) != 0; }
  [[nodiscard]] bool model_solved() const { return (params & kMarkerModelSolved) != 0; }
  [[nodiscard]] bool has_model() const { return (params & kMarkerHasModel) != 0; }
  [[nodiscard]] bool unlabeled() const { return (params & kMarkerUnlabeled) != 0; }
  [[nodiscard]] bool active() const { return (params & kMarkerActive) != 0; }
  friend bool operator==(const LabeledMarker&, const LabeledMarker&) = default;
};

// A trained markerset (NatNet 4.1+).
struct Asset {
  std::int32_t id = 0;
  std::uint32_t first_rigid_body = 0;  // index into FrameOfData::asset_rigid_bodies
  std::uint32_t rigid_body_count = 0;
  std::uint32_t first_marker = 0;  // index into FrameOfData::asset_markers
  std::uint32_t marker_count = 0;
  friend bool operator==(const Asset&, const Asset&) = default;
};

struct AssetMarker {
  std::int32_t id = 0;
  Vec3 position_m;
  float size_m = 0.0F;
  std::int16_t params = 0;
  float residual_m = 0.0F;
  friend bool operator==(const AssetMarker&, const AssetMarker&) = default;
};

// A force plate or a device: channels of analog samples.
struct AnalogDevice {
  std::int32_t id = 0;
  std::uint32_t first_channel = 0;  // index into FrameOfData::analog_channels
  std::uint32_t channel_count = 0;
  friend bool operator==(const AnalogDevice&, const AnalogDevice&) = default;
};

struct AnalogChannel {
  std::uint32_t first_sample = 0;  // index into FrameOfData::analog_samples
  std::uint32_t sample_count = 0;
  friend bool operator==(const AnalogChannel&, const AnalogChannel&) = default;
};

// Frame params bits (TYPES sFrameOfMocapData.params).
inline constexpr std::int16_t kFrameRecording = 0x01;
inline constexpr std::int16_t kFrameModelListChanged = 0x02;
inline constexpr std::int16_t kFrameEditMode = 0x04;
inline constexpr std::int16_t kFrameBitstreamChanged = 0x08;

// How many entries of each list a FrameOfData stores.
struct FrameCapacity {
  std::size_t marker_sets = 16;
  std::size_t markers = 1024;  // each of: marker-set markers, legacy markers, labeled markers
  std::size_t rigid_bodies = 32;
  std::size_t skeletons = 8;
  std::size_t bones = 256;
  std::size_t assets = 8;
  std::size_t devices = 8;  // each of: force plates, devices
  std::size_t analog_channels = 64;
  std::size_t analog_samples = 1024;
};

struct FrameOfData {
  FrameOfData() : FrameOfData(FrameCapacity{}) {}
  explicit FrameOfData(const FrameCapacity& capacity);

  std::int32_t frame_number = 0;

  BoundedVec<MarkerSet> marker_sets;
  BoundedVec<Vec3> marker_set_markers;
  BoundedVec<Vec3> legacy_markers;  // "other" / unlabeled markers
  BoundedVec<RigidBody> rigid_bodies;
  BoundedVec<RigidBodyMarker> rigid_body_markers;  // before 3.0 only
  BoundedVec<Skeleton> skeletons;
  BoundedVec<RigidBody> skeleton_bones;
  BoundedVec<Asset> assets;
  BoundedVec<RigidBody> asset_rigid_bodies;
  BoundedVec<AssetMarker> asset_markers;
  BoundedVec<LabeledMarker> labeled_markers;
  BoundedVec<AnalogDevice> force_plates;
  BoundedVec<AnalogDevice> devices;
  BoundedVec<AnalogChannel> analog_channels;  // of force plates and devices
  BoundedVec<float> analog_samples;

  // The counts as the wire gave them (more than the stored size when a capacity was reached).
  std::uint32_t marker_sets_total = 0;
  std::uint32_t legacy_markers_total = 0;
  std::uint32_t rigid_bodies_total = 0;
  std::uint32_t skeletons_total = 0;
  std::uint32_t assets_total = 0;
  std::uint32_t labeled_markers_total = 0;
  std::uint32_t force_plates_total = 0;
  std::uint32_t devices_total = 0;
  // True when any list lost entries to its capacity.
  bool truncated = false;

  float legacy_latency = 0.0F;  // before 3.0: a field once named "latency"; not a latency
  std::uint32_t timecode = 0;   // SMPTE packed hh<<24 | mm<<16 | ss<<8 | ff
  std::uint32_t timecode_subframe = 0;
  double timestamp_s = 0.0;          // 2.6+ (f32 before 2.7): seconds since Motive started
  bool has_high_res_stamps = false;  // 3.0+
  std::uint64_t mid_exposure_ticks = 0;
  std::uint64_t data_received_ticks = 0;
  std::uint64_t transmit_ticks = 0;
  bool has_precision_stamp = false;  // 4.1+
  std::uint32_t precision_seconds = 0;
  std::uint32_t precision_fraction = 0;
  std::int16_t params = 0;  // 2.6+

  [[nodiscard]] bool model_list_changed() const { return (params & kFrameModelListChanged) != 0; }
  [[nodiscard]] bool bitstream_changed() const { return (params & kFrameBitstreamChanged) != 0; }
  // Empties every list (keeping capacities) and resets every field.
  void clear();
};

// ---- model definitions ------------------------------------------------------------------

enum class DescriptionType : std::int32_t {
  kMarkerSet = 0,
  kRigidBody = 1,
  kSkeleton = 2,
  kForcePlate = 3,
  kDevice = 4,
  kCamera = 5,
  kAsset = 6,
};

struct MarkerSetDescription {
  std::string_view name;
  std::uint32_t first_name = 0;  // index into ModelDefinitions::names
  std::uint32_t name_count = 0;
};

struct RigidBodyDescriptionMarker {
  Vec3 position_m;  // in the body frame
  std::int32_t active_label = 0;
  std::string_view name;  // NatNet 4.0+
};

struct RigidBodyDescription {
  std::string_view name;  // NatNet 2.0+
  std::int32_t id = 0;
  std::int32_t parent_id = -1;
  Vec3 offset_m;                   // relative to the parent
  Quat rotation_offset;            // NatNet 4.2+; identity before
  std::uint32_t first_marker = 0;  // index into ModelDefinitions::rigid_body_markers (3.0+)
  std::uint32_t marker_count = 0;
};

struct SkeletonDescription {
  std::string_view name;
  std::int32_t id = 0;
  std::uint32_t first_bone = 0;  // index into ModelDefinitions::bones
  std::uint32_t bone_count = 0;
};

struct ForcePlateDescription {
  std::int32_t id = 0;
  std::string_view serial;
  float width = 0.0F;
  float length = 0.0F;
  Vec3 origin;
  std::int32_t plate_type = 0;
  std::int32_t channel_data_type = 0;
  std::uint32_t first_channel_name = 0;  // index into ModelDefinitions::names
  std::uint32_t channel_count = 0;
};

struct DeviceDescription {
  std::int32_t id = 0;
  std::string_view name;
  std::string_view serial;
  std::int32_t device_type = 0;
  std::int32_t channel_data_type = 0;
  std::uint32_t first_channel_name = 0;  // index into ModelDefinitions::names
  std::uint32_t channel_count = 0;
};

struct CameraDescription {
  std::string_view name;
  Vec3 position_m;
  Quat orientation;
};

struct AssetDescriptionMarker {
  std::string_view name;
  std::int32_t id = 0;
  Vec3 position_m;
  float size_m = 0.0F;
  std::int16_t params = 0;
};

struct AssetDescription {
  std::string_view name;
  std::int32_t asset_type = 0;  // 1 = trained markerset
  std::int32_t id = 0;
  std::uint32_t first_rigid_body = 0;  // index into ModelDefinitions::asset_rigid_bodies
  std::uint32_t rigid_body_count = 0;
  std::uint32_t first_marker = 0;  // index into ModelDefinitions::asset_markers
  std::uint32_t marker_count = 0;
};

// One entry of the description list, in wire order: its type and index into the typed list.
struct DescriptionRef {
  DescriptionType type = DescriptionType::kMarkerSet;
  std::uint32_t index = 0;
};

struct ModelCapacity {
  std::size_t descriptions = 256;
  std::size_t rigid_bodies = 64;  // each of: rigid bodies, bones, asset rigid bodies
  std::size_t markers = 2048;     // rigid-body description markers, asset markers
  std::size_t names = 4096;       // marker-set marker names and channel names
  std::size_t others = 32;  // each of: marker sets, skeletons, plates, devices, cameras, assets
};

struct ModelDefinitions {
  ModelDefinitions() : ModelDefinitions(ModelCapacity{}) {}
  explicit ModelDefinitions(const ModelCapacity& capacity);

  BoundedVec<DescriptionRef> order;
  BoundedVec<MarkerSetDescription> marker_sets;
  BoundedVec<RigidBodyDescription> rigid_bodies;
  BoundedVec<RigidBodyDescriptionMarker> rigid_body_markers;
  BoundedVec<SkeletonDescription> skeletons;
  BoundedVec<RigidBodyDescription> bones;
  BoundedVec<ForcePlateDescription> force_plates;
  BoundedVec<DeviceDescription> devices;
  BoundedVec<CameraDescription> cameras;
  BoundedVec<AssetDescription> assets;
  BoundedVec<RigidBodyDescription> asset_rigid_bodies;
  BoundedVec<AssetDescriptionMarker> asset_markers;
  BoundedVec<std::string_view> names;
  std::uint32_t descriptions_total = 0;
  std::uint32_t skipped_unknown = 0;  // 4.1+: descriptions of unknown type skipped by size
  bool truncated = false;

  void clear();
  // The rigid body with this Streaming ID, or null.
  [[nodiscard]] const RigidBodyDescription* rigid_body_by_id(std::int32_t id) const;
  [[nodiscard]] const RigidBodyDescription* rigid_body_by_name(std::string_view name) const;
};

}  // namespace fbpf::core::proto::natnet
