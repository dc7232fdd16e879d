// A NatNet server speaking Motive's side of the protocol, for loopback tests, `fbpf natnet
// serve` and the simulator: answers connect/discovery with the server info, model-definition
// requests with the definitions, echo requests with its clock, notes keep-alives and
// disconnects, and sends frames by multicast (through a chosen interface) or by unicast to
// every connected client (at most kMaxUnicastClients). Its clock is CLOCK_MONOTONIC in ticks of
// clock_frequency_hz. Thread context: thread-bound (one thread drives it).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "core/common/expected.hpp"
#include "core/proto/natnet/encode.hpp"
#include "core/proto/natnet/messages.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"
#include "drivers/mocap/natnet/udp.hpp"

namespace fbpf::drivers::mocap::natnet {

struct NatNetServerOptions {
  std::string bind_ip = "127.0.0.1";                 // command socket address
  std::uint16_t command_port = kDefaultCommandPort;  // 0: ephemeral (tests)
  bool multicast = true;
  std::string multicast_group = kDefaultMulticastGroup;
  std::string multicast_interface = "127.0.0.1";  // IP_MULTICAST_IF
  std::uint16_t data_port = kDefaultDataPort;
  Version version{4, 2, 0, 0};
  std::string app_name = "fbpf natnet serve";
  Version app_version{0, 1, 0, 0};
  std::uint64_t clock_frequency_hz = 10'000'000;
};

struct NatNetServerStats {
  std::uint64_t connects = 0;
  std::uint64_t discoveries = 0;
  std::uint64_t model_requests = 0;
  std::uint64_t keepalives = 0;
  std::uint64_t echoes = 0;
  std::uint64_t disconnects = 0;
  std::uint64_t requests = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t clients_refused = 0;  // unicast connects beyond kMaxUnicastClients
};

class NatNetServer {
 public:
  // Unicast: every connected address gets every frame, so their number is bounded; a connect
  // from one more address is counted and not answered.
  static constexpr std::size_t kMaxUnicastClients = 8;

  [[nodiscard]] static Expected<std::unique_ptr<NatNetServer>> open(
      const NatNetServerOptions& options);

  // The bound command endpoint (the ephemeral port when command_port was 0).
  [[nodiscard]] Endpoint command_endpoint() const { return command_.local(); }
  // Server clock now, in ticks.
  [[nodiscard]] std::uint64_t ticks_now() const;
  // The server clock's ticks at CLOCK_MONOTONIC `t_ns` (>= 0).
  [[nodiscard]] std::uint64_t ticks_at(std::int64_t t_ns) const;

  // The definitions sent on request (encoded now, for the server's version).
  [[nodiscard]] Expected<void> set_models(const core::proto::natnet::ModelDefinitions& models);
  // Waits up to `timeout_ns` for commands and answers every one waiting.
  void poll_commands(std::int64_t timeout_ns);
  // Sends one frame to the group, or to every unicast client.
  [[nodiscard]] Expected<void> send_frame(const core::proto::natnet::FrameOfData& frame);
  // Sends raw bytes the way frames go (for malformed-input tests).
  void send_raw(std::span<const std::uint8_t> datagram);

  [[nodiscard]] const NatNetServerStats& stats() const { return stats_; }
  [[nodiscard]] std::size_t unicast_clients() const { return clients_.size(); }
  [[nodiscard]] const NatNetServerOptions& options() const { return options_; }

 private:
  explicit NatNetServer(const NatNetServerOptions& options) : options_(options) {}
  void handle(std::span<const std::uint8_t> datagram, Endpoint from);

  NatNetServerOptions options_;
  UdpSocket command_;
  UdpSocket data_;  // sends multicast frames
  Endpoint group_;
  std::vector<Endpoint> clients_;  // unicast clients, by the address that connected
  core::proto::natnet::Datagram server_info_;
  core::proto::natnet::Datagram models_;
  core::proto::natnet::Datagram scratch_;
  std::vector<std::uint8_t> buffer_ =
      std::vector<std::uint8_t>(core::proto::natnet::kReceiveBufferBytes);
  NatNetServerStats stats_;
};

// How serve_frames() paces and stamps the frames it sends.
struct ServeFramesOptions {
  double rate_hz = 120.0;  // (0, 1000]
  std::int64_t count = 0;  // frames to send; 0: until stop is requested
  // Each frame's high-resolution stamps say the cameras exposed this long before it was sent,
  // and Motive got their data this long before (as Motive's own stamps would).
  std::int64_t exposure_before_send_ns = 4'000'000;
  std::int64_t received_before_send_ns = 1'000'000;
  // The longest wait for commands before stop is looked at again.
  std::int64_t stop_check_ns = 100'000'000;
};

// Fills frame `number` (1, 2, ...) at `t_s` = number / rate_hz: rigid bodies, markers. The frame
// comes cleared, with its number and timestamp set; the stamps are set after: the transmit stamp
// always, the exposure and receive stamps from ServeFramesOptions unless the fill set
// has_high_res_stamps with stamps of its own (a simulator that knows when its sample was taken).
using FrameFill =
    std::function<void(std::int32_t number, double t_s, core::proto::natnet::FrameOfData& frame)>;

// The server's loop (`fbpf natnet serve`, the simulator): from now, one frame every 1/rate_hz,
// answering commands while it waits for the next; returns after `count` frames, when `stop` is
// requested (within stop_check_ns), or with the error of a frame that could not be encoded.
[[nodiscard]] Expected<void> serve_frames(NatNetServer& server, const ServeFramesOptions& options,
                                          const FrameFill& fill, const std::stop_token& stop);

}  // namespace fbpf::drivers::mocap::natnet
