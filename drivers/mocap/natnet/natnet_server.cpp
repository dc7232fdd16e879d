#include "drivers/mocap/natnet/natnet_server.hpp"

#include <algorithm>

#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::mocap::natnet {

namespace proto = core::proto::natnet;

Expected<std::unique_ptr<NatNetServer>> NatNetServer::open(const NatNetServerOptions& options) {
  std::uint32_t bind_ip = 0;
  std::uint32_t group = 0;
  std::uint32_t interface_ip = 0;
  if (!parse_ipv4(options.bind_ip, bind_ip) || !parse_ipv4(options.multicast_group, group) ||
      !parse_ipv4(options.multicast_interface, interface_ip)) {
    return make_error("natnet server: bind, group and interface must be IPv4 addresses");
  }
  if (options.clock_frequency_hz == 0) {
    return make_error("natnet server: clock frequency must be positive");
  }
  std::unique_ptr<NatNetServer> server(new NatNetServer(options));
  auto command = UdpSocket::open(Endpoint{bind_ip, options.command_port}, false);
  if (!command) {
    return make_error("natnet server command socket: " + command.error().message);
  }
  server->command_ = std::move(*command);
  (void)server->command_.enable_broadcast();
  auto data = UdpSocket::open(Endpoint{bind_ip, 0}, false);
  if (!data) {
    return make_error("natnet server data socket: " + data.error().message);
  }
  server->data_ = std::move(*data);
  if (options.multicast) {
    if (auto ok = server->data_.set_multicast_interface(interface_ip); !ok) {
      return Unexpected(ok.error());
    }
  }
  server->group_ = Endpoint{group, options.data_port};

  proto::ServerInfo info;
  info.app_name = options.app_name;
  info.app_version = options.app_version;
  info.natnet_version = options.version;
  info.connection_info_valid = options.version.at_least(3, 0);
  info.clock_frequency_hz = options.clock_frequency_hz;
  info.data_port = options.data_port;
  info.multicast = options.multicast;
  for (int i = 0; i < 4; ++i) {
    info.multicast_group[i] = static_cast<std::uint8_t>(group >> (24 - 8 * i));
  }
  if (auto ok = proto::encode_server_info(server->server_info_, info); !ok) {
    return Unexpected(ok.error());
  }
  if (auto ok = proto::encode_model_definitions(server->models_, options.version,
                                                proto::ModelDefinitions(proto::ModelCapacity{}));
      !ok) {
    return Unexpected(ok.error());
  }
  return server;
}

std::uint64_t NatNetServer::ticks_now() const {
  return ticks_at(platform::now_ns());
}

std::uint64_t NatNetServer::ticks_at(std::int64_t t_ns) const {
  const auto ns = static_cast<std::uint64_t>(t_ns);
  const std::uint64_t f = options_.clock_frequency_hz;
  return ns / 1'000'000'000 * f + ns % 1'000'000'000 * f / 1'000'000'000;
}

Expected<void> NatNetServer::set_models(const proto::ModelDefinitions& models) {
  return proto::encode_model_definitions(models_, options_.version, models);
}

void NatNetServer::poll_commands(std::int64_t timeout_ns) {
  const UdpSocket* sockets[] = {&command_};
  if (wait_readable(sockets, timeout_ns) == 0) {
    return;
  }
  for (;;) {
    Endpoint from;
    const long n = command_.receive(buffer_, from);
    if (n <= 0) {
      return;
    }
    if (static_cast<std::size_t>(n) <= buffer_.size()) {
      handle(std::span<const std::uint8_t>(buffer_.data(), static_cast<std::size_t>(n)), from);
    }
  }
}

void NatNetServer::handle(std::span<const std::uint8_t> datagram, Endpoint from) {
  const auto header = proto::decode_header(datagram);
  if (!header) {
    return;
  }
  switch (static_cast<proto::MessageId>(header->id)) {
    case proto::MessageId::kConnect:
    case proto::MessageId::kDiscovery: {
      proto::ConnectRequest request;
      if (!proto::decode_connect(datagram, request)) {
        return;
      }
      if (header->id == static_cast<std::uint16_t>(proto::MessageId::kConnect)) {
        ++stats_.connects;
        if (!options_.multicast &&
            std::find(clients_.begin(), clients_.end(), from) == clients_.end()) {
          if (clients_.size() >= kMaxUnicastClients) {
            ++stats_.clients_refused;  // not answered either: no amplifier for spoofed sources
            return;
          }
          clients_.push_back(from);
        }
      } else {
        ++stats_.discoveries;
      }
      (void)command_.send_to(from, server_info_);
      return;
    }
    case proto::MessageId::kRequestModelDef:
      ++stats_.model_requests;
      (void)command_.send_to(from, models_);
      return;
    case proto::MessageId::kKeepAlive:
      ++stats_.keepalives;
      return;
    case proto::MessageId::kDisconnect:
      ++stats_.disconnects;
      clients_.erase(std::remove(clients_.begin(), clients_.end(), from), clients_.end());
      return;
    case proto::MessageId::kEchoRequest: {
      std::uint64_t stamp = 0;
      if (!proto::decode_echo_request(datagram, stamp)) {
        return;
      }
      ++stats_.echoes;
      if (proto::encode_echo_response(scratch_, proto::EchoResponse{stamp, ticks_now()})) {
        (void)command_.send_to(from, scratch_);
      }
      return;
    }
    case proto::MessageId::kRequest: {
      std::string_view command;
      if (!proto::decode_request(datagram, command)) {
        return;
      }
      ++stats_.requests;
      if (command == "FrameRate") {
        constexpr std::uint32_t k120HzBits = 0x42F00000;  // 120.0f
        if (proto::encode_response_value(scratch_, k120HzBits)) {
          (void)command_.send_to(from, scratch_);
        }
      } else if (proto::encode_empty(scratch_, proto::MessageId::kUnrecognizedRequest)) {
        (void)command_.send_to(from, scratch_);
      }
      return;
    }
    default:
      return;
  }
}

Expected<void> NatNetServer::send_frame(const proto::FrameOfData& frame) {
  if (auto ok = proto::encode_frame(scratch_, options_.version, frame); !ok) {
    return ok;
  }
  send_raw(scratch_);
  ++stats_.frames_sent;
  return {};
}

void NatNetServer::send_raw(std::span<const std::uint8_t> datagram) {
  if (options_.multicast) {
    (void)data_.send_to(group_, datagram);
    return;
  }
  for (const Endpoint& client : clients_) {
    (void)command_.send_to(client, datagram);
  }
}

Expected<void> serve_frames(NatNetServer& server, const ServeFramesOptions& options,
                            const FrameFill& fill, const std::stop_token& stop) {
  if (!(options.rate_hz > 0.0 && options.rate_hz <= 1000.0)) {
    return make_error("natnet server: frame rate must be in (0, 1000] Hz");
  }
  const auto period_ns = static_cast<std::int64_t>(1e9 / options.rate_hz);
  const double ticks_per_ns = static_cast<double>(server.options().clock_frequency_hz) * 1e-9;
  const auto exposure_ticks = static_cast<std::uint64_t>(
      static_cast<double>(options.exposure_before_send_ns) * ticks_per_ns);
  const auto received_ticks = static_cast<std::uint64_t>(
      static_cast<double>(options.received_before_send_ns) * ticks_per_ns);
  const bool precision_stamp = server.options().version.at_least(4, 1);
  std::int64_t next_ns = platform::now_ns();
  proto::FrameOfData frame;
  for (std::int32_t number = 1;
       !stop.stop_requested() && (options.count <= 0 || number <= options.count); ++number) {
    // Answer commands until the frame is due.
    for (std::int64_t now = platform::now_ns(); now < next_ns && !stop.stop_requested();
         now = platform::now_ns()) {
      server.poll_commands(std::min(next_ns - now, options.stop_check_ns));
    }
    if (stop.stop_requested()) {
      break;
    }
    frame.clear();
    frame.frame_number = number;
    const double t_s = static_cast<double>(number) / options.rate_hz;
    frame.timestamp_s = t_s;
    fill(number, t_s, frame);
    const std::uint64_t ticks = server.ticks_now();
    frame.transmit_ticks = ticks;
    if (!frame.has_high_res_stamps) {  // else the fill gave its own exposure and receive stamps
      frame.has_high_res_stamps = true;
      frame.data_received_ticks = ticks - received_ticks;
      frame.mid_exposure_ticks = ticks - exposure_ticks;
    }
    frame.has_precision_stamp = precision_stamp;
    if (auto ok = server.send_frame(frame); !ok) {
      return ok;
    }
    next_ns += period_ns;
  }
  return {};
}

}  // namespace fbpf::drivers::mocap::natnet
