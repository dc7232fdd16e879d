#include "drivers/mocap/natnet/natnet_client.hpp"

#include <charconv>
#include <cstring>

#include "core/common/units.hpp"
#include "core/proto/natnet/encode.hpp"
#include "drivers/mocap/natnet/axis.hpp"
#include "drivers/mocap/natnet/capture_file.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::mocap::natnet {

namespace proto = core::proto::natnet;

namespace {

constexpr auto kRelaxed = std::memory_order_relaxed;
// Model definitions are re-requested at most this often while frames say the list changed,
// and again when a request got no answer.
constexpr std::int64_t kModelRequestIntervalNs = 500 * core::kNsPerMs;
constexpr int kSenderVersionMajor = 4;
constexpr int kSenderVersionMinor = 2;
// An echo answer older than this is not from a request of ours (or too late to be useful).
constexpr std::int64_t kEchoMaxRoundTripNs = core::kNsPerS;

std::uint16_t message_id(std::span<const std::uint8_t> d) {
  return d.size() >= 2 ? static_cast<std::uint16_t>(d[0] | (d[1] << 8)) : 0xFFFF;
}

void bump(std::atomic<std::uint64_t>& counter, std::uint64_t n = 1) {
  counter.fetch_add(n, kRelaxed);
}

// A body given as a whole decimal number is an id; anything else is a name.
bool parse_body_id(const std::string& text, std::int32_t& id) {
  if (text.empty()) {
    return false;
  }
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  return ec == std::errc() && end == text.data() + text.size();
}

}  // namespace

NatNetClient::NatNetClient(const NatNetOptions& options, core::rt::LatestCell<MocapPose>& out,
                           NatNetEventSink sink, void* sink_context)
    : options_(options),
      out_(out),
      sink_(sink),
      sink_context_(sink_context),
      frame_(options.capacity),
      models_(options.model_capacity),
      buffer_(proto::kReceiveBufferBytes) {}

NatNetClient::~NatNetClient() {
  disconnect();
}

Expected<std::unique_ptr<NatNetClient>> NatNetClient::connect(const NatNetOptions& options,
                                                              core::rt::LatestCell<MocapPose>& out,
                                                              NatNetEventSink sink,
                                                              void* sink_context) {
  if (auto ok = validate(options); !ok) {
    return Unexpected(ok.error());
  }
  std::unique_ptr<NatNetClient> client(new NatNetClient(options, out, sink, sink_context));
  if (auto ok = client->start(); !ok) {
    return Unexpected(ok.error());
  }
  return client;
}

Expected<void> NatNetClient::start() {
  std::uint32_t local_ip = 0;
  (void)parse_ipv4(options_.local_ip, local_ip);
  const auto server_ip = resolve_ipv4(options_.server_ip);
  if (!server_ip) {
    return make_error("NatNet server: " + server_ip.error().message, "uri");
  }
  server_command_ = Endpoint{*server_ip, options_.command_port};

  // The command socket: an ephemeral port on the mocap interface (never 1510, which Motive
  // holds when it runs on this host).
  auto command = UdpSocket::open(Endpoint{local_ip, 0}, false);
  if (!command) {
    return make_error("NatNet command socket on " + options_.local_ip + ": " +
                      command.error().message);
  }
  command_ = std::move(*command);
  session_.receive_buffer_bytes = command_.set_receive_buffer(options_.receive_buffer_bytes);

  // Server info first: NAT_CONNECT, answered with NAT_SERVERINFO to this socket.
  proto::Datagram connect;
  proto::ConnectRequest request;
  request.has_sender = true;
  request.app_name = "fbpf";
  request.app_version = Version{0, 1, 0, 0};
  request.natnet_version = Version{kSenderVersionMajor, kSenderVersionMinor, 0, 0};
  if (auto ok = proto::encode_connect(connect, request); !ok) {
    return Unexpected(ok.error());
  }
  proto::ServerInfo info;
  for (int attempt = 0; attempt < options_.server_info_attempts && !session_.server_answered;
       ++attempt) {
    if (!command_.send_to(server_command_, connect)) {
      return make_error("NatNet: cannot send NAT_CONNECT to " + options_.server_ip + ":" +
                        std::to_string(options_.command_port) + ": " + std::strerror(errno));
    }
    const std::int64_t deadline_ns = platform::now_ns() + options_.server_info_timeout_ns;
    for (std::int64_t now = platform::now_ns(); now < deadline_ns && !session_.server_answered;
         now = platform::now_ns()) {
      const UdpSocket* sockets[] = {&command_};
      if (wait_readable(sockets, deadline_ns - now) == 0) {
        continue;
      }
      Endpoint from;
      const long n = command_.receive(buffer_, from);
      if (n <= 0 || static_cast<std::size_t>(n) > buffer_.size()) {
        continue;
      }
      if (from.ip != server_command_.ip) {
        bump(stats_.foreign);  // a server info from anyone else is not the server's
        continue;
      }
      const std::span<const std::uint8_t> datagram(buffer_.data(), static_cast<std::size_t>(n));
      if (message_id(datagram) == static_cast<std::uint16_t>(proto::MessageId::kServerInfo) &&
          proto::decode_server_info(datagram, info)) {
        session_.server_answered = true;
      }
    }
  }
  if (session_.server_answered) {
    session_.app_name = std::string(info.app_name);
    session_.app_version = info.app_version;
    session_.server_version = info.natnet_version;
    session_.clock_frequency_hz = info.clock_frequency_hz;
    if (info.connection_info_valid) {
      session_.data_port = info.data_port;
      session_.server_multicast = info.multicast;
      const std::uint32_t group = (static_cast<std::uint32_t>(info.multicast_group[0]) << 24) |
                                  (static_cast<std::uint32_t>(info.multicast_group[1]) << 16) |
                                  (static_cast<std::uint32_t>(info.multicast_group[2]) << 8) |
                                  info.multicast_group[3];
      if ((group >> 28) == 0xE) {
        session_.multicast_group = ipv4_to_string(group);
      }
    }
  }
  session_.version =
      options_.forced_version.known() ? options_.forced_version : session_.server_version;
  if (!session_.version.known()) {
    return make_error(
        session_.server_answered
            ? "NatNet: the server reported version 0.0 and no natnet_version is configured"
            : "NatNet: no server info from " + options_.server_ip + ":" +
                  std::to_string(options_.command_port) + " after " +
                  std::to_string(options_.server_info_attempts) +
                  " attempts; set natnet_version to run without it",
        "natnet_version");
  }
  if (!session_.version.at_least(2, 0)) {
    return make_error("NatNet: server version " + proto::to_string(session_.version) +
                          " is older than 2.0, which fbpf does not parse",
                      "natnet_version");
  }
  if (options_.data_port) {
    session_.data_port = *options_.data_port;
  }
  if (options_.multicast_group) {
    session_.multicast_group = *options_.multicast_group;
  }
  if (session_.multicast_group.empty()) {
    session_.multicast_group = kDefaultMulticastGroup;
  }
  clock_.set_frequency(session_.clock_frequency_hz);

  // The data socket: multicast binds the group's address (binding the interface address would
  // filter out datagrams addressed to the group; the group is joined on the interface below),
  // unicast the interface's; SO_REUSEADDR so that several receivers can share the group.
  std::uint32_t group = 0;
  (void)parse_ipv4(session_.multicast_group, group);
  auto data =
      UdpSocket::open(Endpoint{options_.unicast ? local_ip : group, session_.data_port}, true);
  if (data) {
    data_ = std::move(*data);
    data_.set_receive_buffer(options_.receive_buffer_bytes);
    if (!options_.unicast) {
      if (auto joined = data_.join_multicast(group, local_ip); !joined) {
        return make_error("NatNet: joining " + session_.multicast_group + " on " +
                          options_.local_ip + ": " + joined.error().message);
      }
    }
  } else if (!options_.unicast) {
    return make_error("NatNet data socket: " + data.error().message);
  }
  // Unicast without the data port (Motive on this host holds it): frames still come to the
  // command socket.

  if (!parse_body_id(options_.body, body_id_)) {
    body_id_ = -1;
    body_by_name_ = !options_.body.empty();
  }

  if (!proto::encode_empty(keepalive_, proto::MessageId::kKeepAlive) ||
      !proto::encode_empty(request_models_, proto::MessageId::kRequestModelDef) ||
      !proto::encode_echo_request(echo_, 0)) {
    return make_error("NatNet: cannot build requests");
  }
  const std::int64_t now = platform::now_ns();
  send_command(request_models_);
  bump(stats_.model_requests);
  models_pending_ = true;
  last_model_request_ns_ = now;
  next_keepalive_ns_ = now + options_.keepalive_period_ns;
  next_echo_ns_ = now;
  return {};
}

void NatNetClient::send_command(std::span<const std::uint8_t> datagram) {
  (void)command_.send_to(server_command_, datagram);
}

void NatNetClient::emit(const NatNetEvent& event) {
  if (sink_ != nullptr) {
    sink_(sink_context_, event);
  }
}

void NatNetClient::send_due(std::int64_t t_ns) {
  if (options_.unicast && t_ns >= next_keepalive_ns_) {
    send_command(keepalive_);
    bump(stats_.keepalives_sent);
    next_keepalive_ns_ = t_ns + options_.keepalive_period_ns;
  }
  if (options_.echo_period_ns > 0 && session_.clock_frequency_hz != 0 && t_ns >= next_echo_ns_) {
    // The payload is our send time; the server echoes it back beside its own clock.
    const auto stamp = static_cast<std::uint64_t>(t_ns);
    for (std::size_t i = 0; i < 8; ++i) {
      echo_[proto::kHeaderBytes + i] = static_cast<std::uint8_t>(stamp >> (8 * i));
    }
    send_command(echo_);
    next_echo_ns_ = t_ns + options_.echo_period_ns;
  }
  if (models_pending_ && t_ns - last_model_request_ns_ >= kModelRequestIntervalNs) {
    send_command(request_models_);
    bump(stats_.model_requests);
    last_model_request_ns_ = t_ns;
  }
  if (t_ns >= next_malformed_report_ns_ &&
      (malformed_unreported_ > 0 || truncated_unreported_ > 0)) {
    // Counts suppressed since the last report; the report itself went out when they started.
    if (malformed_unreported_ > 0) {
      emit(NatNetEvent{NatNetEvent::Kind::kMalformed, 0, {}, malformed_unreported_, 0});
      malformed_unreported_ = 0;
    }
    if (truncated_unreported_ > 0) {
      emit(NatNetEvent{NatNetEvent::Kind::kTruncated, 0, {}, truncated_unreported_, 0});
      truncated_unreported_ = 0;
    }
    next_malformed_report_ns_ = t_ns + options_.malformed_log_interval_ns;
  }
}

int NatNetClient::poll(std::int64_t timeout_ns) {
  std::int64_t now = platform::now_ns();
  send_due(now);
  std::int64_t wait_ns = timeout_ns;
  if (options_.unicast) {
    wait_ns = std::min(wait_ns, next_keepalive_ns_ - now);
  }
  if (options_.echo_period_ns > 0 && session_.clock_frequency_hz != 0) {
    wait_ns = std::min(wait_ns, next_echo_ns_ - now);
  }
  const UdpSocket* sockets[] = {&command_, data_.is_open() ? &data_ : nullptr};
  const unsigned ready = wait_readable(sockets, std::max<std::int64_t>(wait_ns, 0));
  int published = 0;
  if ((ready & 1U) != 0) {
    published += drain(command_);
  }
  if ((ready & 2U) != 0) {
    published += drain(data_);
  }
  now = platform::now_ns();
  send_due(now);
  return published;
}

int NatNetClient::drain(const UdpSocket& socket) {
  const std::uint64_t before = stats_.published.load(kRelaxed);
  for (;;) {
    Endpoint from;
    const long n = socket.receive(buffer_, from);
    if (n <= 0) {
      break;
    }
    const std::int64_t t_receive_ns = platform::now_ns();
    bump(stats_.datagrams);
    if (from.ip != server_command_.ip) {
      // Not the server (multicast: any host on the network may send to the group).
      bump(stats_.foreign);
      continue;
    }
    if (static_cast<std::size_t>(n) > buffer_.size()) {
      bump(stats_.truncated);
      if (t_receive_ns >= next_malformed_report_ns_) {
        emit(NatNetEvent{NatNetEvent::Kind::kTruncated, message_id(buffer_), {}, 1, n});
        next_malformed_report_ns_ = t_receive_ns + options_.malformed_log_interval_ns;
      } else {
        ++truncated_unreported_;
      }
      continue;
    }
    handle(std::span<const std::uint8_t>(buffer_.data(), static_cast<std::size_t>(n)),
           t_receive_ns);
  }
  return static_cast<int>(stats_.published.load(kRelaxed) - before);
}

void NatNetClient::malformed(std::uint16_t id, const proto::DecodeError& error, std::int64_t t_ns) {
  bump(stats_.malformed);
  stats_.last_malformed_code.store(static_cast<int>(error.code), kRelaxed);
  if (t_ns >= next_malformed_report_ns_) {
    emit(NatNetEvent{NatNetEvent::Kind::kMalformed, id, error, 1, 0});
    next_malformed_report_ns_ = t_ns + options_.malformed_log_interval_ns;
  } else {
    ++malformed_unreported_;
  }
}

void NatNetClient::handle(std::span<const std::uint8_t> datagram, std::int64_t t_receive_ns) {
  const auto header = proto::decode_header(datagram);
  if (!header) {
    malformed(message_id(datagram), header.error(), t_receive_ns);
    return;
  }
  switch (static_cast<proto::MessageId>(header->id)) {
    case proto::MessageId::kFrameOfData:
      handle_frame(datagram, t_receive_ns);
      return;
    case proto::MessageId::kModelDef:
      handle_models(datagram);
      return;
    case proto::MessageId::kEchoResponse: {
      proto::EchoResponse echo;
      if (auto ok = proto::decode_echo_response(datagram, echo); !ok) {
        malformed(header->id, ok.error(), t_receive_ns);
        return;
      }
      const auto t_send_ns = static_cast<std::int64_t>(echo.client_stamp);
      if (t_send_ns <= t_receive_ns && t_receive_ns - t_send_ns < kEchoMaxRoundTripNs &&
          clock_.add_exchange(t_send_ns, t_receive_ns, echo.server_ticks)) {
        bump(stats_.echo_samples);
      }
      return;
    }
    case proto::MessageId::kServerInfo:
      // Another client's discovery answer, or a repeat: the session keeps its start-up values.
      bump(stats_.other_messages);
      emit(NatNetEvent{NatNetEvent::Kind::kServerInfo, header->id, {}, 1, 0});
      return;
    default:
      bump(stats_.other_messages);
      return;
  }
}

void NatNetClient::handle_models(std::span<const std::uint8_t> datagram) {
  if (auto ok = proto::decode_model_definitions(datagram, session_.version, models_); !ok) {
    malformed(static_cast<std::uint16_t>(proto::MessageId::kModelDef), ok.error(),
              platform::now_ns());
    return;
  }
  bump(stats_.model_definitions);
  models_pending_ = false;
  if (body_by_name_) {
    const proto::RigidBodyDescription* body = models_.rigid_body_by_name(options_.body);
    body_id_ = body != nullptr ? body->id : -1;
  }
  emit(NatNetEvent{
      NatNetEvent::Kind::kModelDefinitions, 5, {}, models_.rigid_bodies.size(), body_id_});
}

void NatNetClient::handle_frame(std::span<const std::uint8_t> datagram, std::int64_t t_receive_ns) {
  if (auto ok = proto::decode_frame(datagram, session_.version, frame_); !ok) {
    malformed(static_cast<std::uint16_t>(proto::MessageId::kFrameOfData), ok.error(), t_receive_ns);
    return;
  }
  bump(stats_.frames);
  stats_.last_frame_ns.store(t_receive_ns, kRelaxed);
  const std::int32_t number = frame_.frame_number;
  if (have_last_frame_) {
    // In 64 bits: any two int32 frame numbers differ by less than 2^32.
    const std::int64_t step = static_cast<std::int64_t>(number) - last_frame_number_;
    if (step <= 0) {
      // A repeat, or Motive restarted its counter: start counting again from here.
      bump(stats_.duplicates);
      if (step == 0) {
        return;
      }
    } else if (step > 1) {
      bump(stats_.drops, static_cast<std::uint64_t>(step - 1));
    }
  }
  have_last_frame_ = true;
  last_frame_number_ = number;
  if (frame_.model_list_changed() && !models_pending_) {
    models_pending_ = true;
    last_model_request_ns_ = t_receive_ns - kModelRequestIntervalNs;  // send at once
  }

  const proto::RigidBody* body = nullptr;
  for (const proto::RigidBody& candidate : frame_.rigid_bodies) {
    if (body_id_ >= 0 ? candidate.id == body_id_ : !body_by_name_) {
      body = &candidate;
      break;
    }
  }
  if (body == nullptr) {
    bump(stats_.body_missing);
    return;
  }
  MocapPose pose;
  pose.frame_number = number;
  pose.body_id = body->id;
  // Before 2.6 there is no tracking flag: a streamed body is taken as tracked.
  pose.tracking_valid = session_.version.at_least(2, 6) ? body->tracking_valid() : true;
  pose.mean_error_m = body->mean_error_m;
  to_world(options_.up_axis, body->position_m, body->orientation, pose.p_world_m,
           pose.q_world_body);
  pose.t_receive_ns = t_receive_ns;
  if (clock_.synchronized() && frame_.mid_exposure_ticks != 0) {
    pose.has_mid_exposure = true;
    pose.t_mid_exposure_ns = clock_.to_client_ns(frame_.mid_exposure_ticks);
  }
  const proto::FrameLatency latency = proto::frame_latency(frame_, session_.clock_frequency_hz);
  pose.has_system_latency = latency.system_valid;
  pose.system_latency_s = static_cast<float>(latency.system_s);
  pose.has_software_latency = latency.software_valid;
  pose.software_latency_s = static_cast<float>(latency.software_s);
  out_.publish(pose);
  bump(stats_.published);
}

void NatNetClient::disconnect() {
  if (disconnected_ || !command_.is_open()) {
    return;
  }
  disconnected_ = true;
  if (options_.unicast) {
    proto::Datagram bye;
    if (proto::encode_empty(bye, proto::MessageId::kDisconnect)) {
      send_command(bye);
    }
  }
}

platform::DeviceStatus device_status(const NatNetClient& client, std::string_view uri,
                                     std::int64_t now_ns, std::int64_t lost_after_ns) noexcept {
  using platform::DeviceState;
  const NatNetStats& s = client.stats();
  platform::DeviceStatus out;
  out.kind = platform::DeviceKind::kMocap;
  out.set_uri(uri);
  out.t_ns = now_ns;
  const std::uint64_t frames = s.frames.load(kRelaxed);
  const std::int64_t last_frame_ns = s.last_frame_ns.load(kRelaxed);
  if (frames == 0) {
    out.state = client.session().server_answered ? DeviceState::kOpen : DeviceState::kWaiting;
  } else {
    out.state =
        now_ns - last_frame_ns > lost_after_ns ? DeviceState::kLost : DeviceState::kStreaming;
  }
  if (const int code = s.last_malformed_code.load(kRelaxed); code >= 0) {
    out.set_error(code, proto::to_string(static_cast<proto::DecodeErrorCode>(code)));
  }
  out.counters.items = frames;
  out.counters.errors = s.malformed.load(kRelaxed) + s.truncated.load(kRelaxed);
  out.counters.drops = s.drops.load(kRelaxed);
  return out;
}

}  // namespace fbpf::drivers::mocap::natnet
