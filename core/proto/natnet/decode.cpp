// Header, small messages, names and the message structs' housekeeping. Frames are in
// decode_frame.cpp, model definitions in decode_model.cpp.
#include "core/proto/natnet/decode.hpp"

#include <charconv>
#include <cstring>
#include <string>

#include "core/proto/natnet/cursor.hpp"
#include "core/proto/natnet/decode_detail.hpp"

namespace fbpf::core::proto::natnet {

std::string to_string(const Version& v) {
  return std::to_string(v.major) + '.' + std::to_string(v.minor) + '.' + std::to_string(v.build) +
         '.' + std::to_string(v.revision);
}

bool parse_version(const std::string& text, Version& out) {
  std::uint8_t parts[4] = {0, 0, 0, 0};
  const char* p = text.data();
  const char* end = text.data() + text.size();
  int n = 0;
  while (n < 4) {
    unsigned value = 0;
    const auto [next, ec] = std::from_chars(p, end, value);
    if (ec != std::errc() || value > 255) {
      return false;
    }
    parts[n++] = static_cast<std::uint8_t>(value);
    p = next;
    if (p == end) {
      break;
    }
    if (*p != '.') {
      return false;
    }
    ++p;
  }
  if (p != end || n == 0) {
    return false;
  }
  out = Version{parts[0], parts[1], parts[2], parts[3]};
  return true;
}

const char* message_name(std::uint16_t id) {
  switch (static_cast<MessageId>(id)) {
    case MessageId::kConnect:
      return "connect";
    case MessageId::kServerInfo:
      return "server_info";
    case MessageId::kRequest:
      return "request";
    case MessageId::kResponse:
      return "response";
    case MessageId::kRequestModelDef:
      return "request_model_def";
    case MessageId::kModelDef:
      return "model_def";
    case MessageId::kRequestFrameOfData:
      return "request_frame";
    case MessageId::kFrameOfData:
      return "frame";
    case MessageId::kMessageString:
      return "message_string";
    case MessageId::kDisconnect:
      return "disconnect";
    case MessageId::kKeepAlive:
      return "keep_alive";
    case MessageId::kDisconnectByTimeout:
      return "disconnect_by_timeout";
    case MessageId::kEchoRequest:
      return "echo_request";
    case MessageId::kEchoResponse:
      return "echo_response";
    case MessageId::kDiscovery:
      return "discovery";
    case MessageId::kUnrecognizedRequest:
      return "unrecognized_request";
  }
  return "unknown";
}

const char* to_string(DecodeErrorCode code) {
  switch (code) {
    case DecodeErrorCode::kTruncated:
      return "truncated";
    case DecodeErrorCode::kBadCount:
      return "bad count";
    case DecodeErrorCode::kMissingNul:
      return "missing NUL";
    case DecodeErrorCode::kSizeMismatch:
      return "size mismatch";
    case DecodeErrorCode::kWrongMessage:
      return "wrong message id";
    case DecodeErrorCode::kUnknownVersion:
      return "unknown NatNet version";
    case DecodeErrorCode::kUnsupported:
      return "unsupported";
    case DecodeErrorCode::kBadValue:
      return "bad value";
  }
  return "error";
}

std::string to_string(const DecodeError& error) {
  return std::string(to_string(error.code)) + " at " + error.field + " (offset " +
         std::to_string(error.offset) + ")";
}

float Response::as_float() const {
  float value = 0.0F;
  std::memcpy(&value, &value_bits, sizeof value);
  return value;
}

FrameOfData::FrameOfData(const FrameCapacity& capacity)
    : marker_sets(capacity.marker_sets),
      marker_set_markers(capacity.markers),
      legacy_markers(capacity.markers),
      rigid_bodies(capacity.rigid_bodies),
      rigid_body_markers(capacity.markers),
      skeletons(capacity.skeletons),
      skeleton_bones(capacity.bones),
      assets(capacity.assets),
      asset_rigid_bodies(capacity.bones),
      asset_markers(capacity.markers),
      labeled_markers(capacity.markers),
      force_plates(capacity.devices),
      devices(capacity.devices),
      analog_channels(capacity.analog_channels),
      analog_samples(capacity.analog_samples) {}

void FrameOfData::clear() {
  marker_sets.clear();
  marker_set_markers.clear();
  legacy_markers.clear();
  rigid_bodies.clear();
  rigid_body_markers.clear();
  skeletons.clear();
  skeleton_bones.clear();
  assets.clear();
  asset_rigid_bodies.clear();
  asset_markers.clear();
  labeled_markers.clear();
  force_plates.clear();
  devices.clear();
  analog_channels.clear();
  analog_samples.clear();
  frame_number = 0;
  marker_sets_total = legacy_markers_total = rigid_bodies_total = skeletons_total = 0;
  assets_total = labeled_markers_total = force_plates_total = devices_total = 0;
  truncated = false;
  legacy_latency = 0.0F;
  timecode = timecode_subframe = 0;
  timestamp_s = 0.0;
  has_high_res_stamps = has_precision_stamp = false;
  mid_exposure_ticks = data_received_ticks = transmit_ticks = 0;
  precision_seconds = precision_fraction = 0;
  params = 0;
}

ModelDefinitions::ModelDefinitions(const ModelCapacity& capacity)
    : order(capacity.descriptions),
      marker_sets(capacity.others),
      rigid_bodies(capacity.rigid_bodies),
      rigid_body_markers(capacity.markers),
      skeletons(capacity.others),
      bones(capacity.rigid_bodies),
      force_plates(capacity.others),
      devices(capacity.others),
      cameras(capacity.others),
      assets(capacity.others),
      asset_rigid_bodies(capacity.rigid_bodies),
      asset_markers(capacity.markers),
      names(capacity.names) {}

void ModelDefinitions::clear() {
  order.clear();
  marker_sets.clear();
  rigid_bodies.clear();
  rigid_body_markers.clear();
  skeletons.clear();
  bones.clear();
  force_plates.clear();
  devices.clear();
  cameras.clear();
  assets.clear();
  asset_rigid_bodies.clear();
  asset_markers.clear();
  names.clear();
  descriptions_total = 0;
  skipped_unknown = 0;
  truncated = false;
}

const RigidBodyDescription* ModelDefinitions::rigid_body_by_id(std::int32_t id) const {
  for (const RigidBodyDescription& body : rigid_bodies) {
    if (body.id == id) {
      return &body;
    }
  }
  return nullptr;
}

const RigidBodyDescription* ModelDefinitions::rigid_body_by_name(std::string_view name) const {
  for (const RigidBodyDescription& body : rigid_bodies) {
    if (body.name == name) {
      return &body;
    }
  }
  return nullptr;
}

namespace detail {

Expected<Cursor, DecodeError> open(Bytes datagram, MessageId expected) {
  auto header = decode_header(datagram);
  if (!header) {
    return Unexpected(header.error());
  }
  if (header->id != static_cast<std::uint16_t>(expected)) {
    return Unexpected(DecodeError{DecodeErrorCode::kWrongMessage, "header.id", 0});
  }
  Cursor cursor(datagram.data(), datagram.size());
  (void)cursor.skip(kHeaderBytes, "header");
  return cursor;
}

Expected<Cursor, DecodeError> open_versioned(Bytes datagram, const Version& version,
                                             MessageId expected) {
  if (!version.known()) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnknownVersion, "version", 0});
  }
  if (!version.at_least(2, 0)) {
    return Unexpected(DecodeError{DecodeErrorCode::kUnsupported, "version", 0});
  }
  return open(datagram, expected);
}

DecodeResult finish(const Cursor& cursor, const char* end_field) {
  if (!cursor.ok()) {
    return Unexpected(cursor.error());
  }
  if (!cursor.at_end()) {
    return Unexpected(DecodeError{DecodeErrorCode::kSizeMismatch, end_field,
                                  static_cast<std::uint32_t>(cursor.offset())});
  }
  return {};
}

}  // namespace detail

Expected<Header, DecodeError> decode_header(Bytes datagram) {
  Cursor cursor(datagram.data(), datagram.size());
  Header header;
  header.id = cursor.u16("header.id");
  header.payload_bytes = cursor.u16("header.payload_bytes");
  if (!cursor.ok()) {
    return Unexpected(cursor.error());
  }
  if (datagram.size() != kHeaderBytes + header.payload_bytes) {
    return Unexpected(DecodeError{DecodeErrorCode::kSizeMismatch, "header.payload_bytes", 2});
  }
  return header;
}

namespace {

void read_version(Cursor& c, Version& v, const char* field) {
  v.major = c.u8(field);
  v.minor = c.u8(field);
  v.build = c.u8(field);
  v.revision = c.u8(field);
}

}  // namespace

DecodeResult decode_connect(Bytes datagram, ConnectRequest& out) {
  out = ConnectRequest{};
  auto header = decode_header(datagram);
  if (!header) {
    return Unexpected(header.error());
  }
  if (header->id != static_cast<std::uint16_t>(MessageId::kConnect) &&
      header->id != static_cast<std::uint16_t>(MessageId::kDiscovery)) {
    return Unexpected(DecodeError{DecodeErrorCode::kWrongMessage, "header.id", 0});
  }
  Cursor c(datagram.data(), datagram.size());
  (void)c.skip(kHeaderBytes, "header");
  if (c.at_end()) {
    return {};
  }
  out.has_sender = true;
  out.app_name = c.fixed_cstr(kNameFieldBytes, "sender.name");
  read_version(c, out.app_version, "sender.app_version");
  read_version(c, out.natnet_version, "sender.natnet_version");
  if (c.ok() && !c.at_end()) {
    out.has_options = true;
    out.subscribed_data_only = c.u8("options.subscribed_data_only") != 0;
    read_version(c, out.requested_bitstream, "options.requested_bitstream");
    // SDK 4.3 declares 273 bytes: whatever follows the options is reserved.
    if (c.ok()) {
      (void)c.skip(c.remaining(), "options.reserved");
    }
  }
  return detail::finish(c, "connect.end");
}

DecodeResult decode_server_info(Bytes datagram, ServerInfo& out) {
  out = ServerInfo{};
  auto cursor = detail::open(datagram, MessageId::kServerInfo);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  Cursor& c = *cursor;
  const std::size_t payload = c.remaining();
  if (payload != kServerInfoBytes && payload != kServerInfoLegacyBytes) {
    return Unexpected(DecodeError{DecodeErrorCode::kSizeMismatch, "server_info.size", 2});
  }
  out.app_name = c.fixed_cstr(kNameFieldBytes, "server_info.app_name");
  read_version(c, out.app_version, "server_info.app_version");
  read_version(c, out.natnet_version, "server_info.natnet_version");
  if (payload == kServerInfoBytes) {
    out.connection_info_valid = true;
    out.clock_frequency_hz = c.u64("server_info.clock_frequency");
    out.data_port = c.u16("server_info.data_port");
    out.multicast = c.u8("server_info.multicast") != 0;
    for (std::uint8_t& octet : out.multicast_group) {
      octet = c.u8("server_info.multicast_group");
    }
  }
  return detail::finish(c, "server_info.end");
}

DecodeResult decode_request(Bytes datagram, std::string_view& out) {
  auto cursor = detail::open(datagram, MessageId::kRequest);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  out = cursor->cstr("request.command");
  return detail::finish(*cursor, "request.end");
}

DecodeResult decode_response(Bytes datagram, Response& out) {
  out = Response{};
  auto cursor = detail::open(datagram, MessageId::kResponse);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  const std::size_t start = cursor->offset();
  const std::size_t bytes = cursor->remaining();
  out.raw = datagram.subspan(start, bytes);
  if (bytes == 4) {
    out.form = Response::Form::kValue;
    out.value_bits = cursor->u32("response.value");
  } else if (bytes > 0 && datagram[start + bytes - 1] == 0 &&
             std::memchr(datagram.data() + start, 0, bytes) ==
                 datagram.data() + start + bytes - 1) {
    out.form = Response::Form::kText;
    out.text = cursor->cstr("response.text");
  } else {
    out.form = Response::Form::kBinary;
    (void)cursor->skip(bytes, "response.bytes");
  }
  return detail::finish(*cursor, "response.end");
}

DecodeResult decode_message_string(Bytes datagram, std::string_view& out) {
  auto cursor = detail::open(datagram, MessageId::kMessageString);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  out = cursor->cstr("message_string.text");
  return detail::finish(*cursor, "message_string.end");
}

DecodeResult decode_echo_request(Bytes datagram, std::uint64_t& client_stamp) {
  auto cursor = detail::open(datagram, MessageId::kEchoRequest);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  client_stamp = cursor->u64("echo_request.stamp");
  return detail::finish(*cursor, "echo_request.end");
}

DecodeResult decode_echo_response(Bytes datagram, EchoResponse& out) {
  auto cursor = detail::open(datagram, MessageId::kEchoResponse);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  out.client_stamp = cursor->u64("echo_response.client_stamp");
  out.server_ticks = cursor->u64("echo_response.server_ticks");
  return detail::finish(*cursor, "echo_response.end");
}

DecodeResult decode_empty(Bytes datagram, MessageId id) {
  auto cursor = detail::open(datagram, id);
  if (!cursor) {
    return Unexpected(cursor.error());
  }
  return detail::finish(*cursor, "payload");
}

}  // namespace fbpf::core::proto::natnet
