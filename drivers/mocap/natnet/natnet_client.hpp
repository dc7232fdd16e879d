// The NatNet client: receives Motive's frames over multicast or unicast and publishes the
// selected rigid body's pose into a latest-value cell (docs/design.md §1, mocap thread).
//
// Start-up (connect(), blocking, allocates): sends NAT_CONNECT from a command socket bound to
// the local interface and waits for the server info (version, data port, group, clock); a
// forced version in the options replaces the server's, and lets start-up go on when the
// server never answers. Multicast: a data socket bound to group:data_port with SO_REUSEADDR
// joins the group on the local interface's address. Unicast: frames come to the command
// socket (the address that sent NAT_CONNECT); a data socket on local:data_port is opened too
// when the port is free, and frames are accepted on both; a keep-alive goes out about every
// second. Only datagrams whose source is the server's address are read (the server info too);
// the others are counted as foreign and dropped. Model definitions are requested at start and again
// when a frame's params say the model list changed; the body is chosen by name (through the
// definitions) or by id.
//
// Running (poll(), the mocap thread): no allocation, no locks, no exceptions, no log
// formatting; the one blocking call is its own wait for the sockets. Frame-number gaps count
// as drops; malformed datagrams are counted and reported through the event sink at most once
// per malformed_log_interval_ns (with the count suppressed in between). Receive buffers hold
// 64 KiB datagrams; a longer one is counted as truncated.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "core/common/expected.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "core/proto/natnet/messages.hpp"
#include "core/rt/latest_cell.hpp"
#include "drivers/mocap/mocap_pose.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"
#include "drivers/mocap/natnet/udp.hpp"
#include "drivers/platform/device_status.hpp"

namespace fbpf::drivers::mocap::natnet {

// Counters, readable from any thread while the mocap thread runs (relaxed: each is a
// statistic on its own, no ordering with other data is implied).
struct NatNetStats {
  std::atomic<std::uint64_t> datagrams{0};
  std::atomic<std::uint64_t> frames{0};      // frames decoded
  std::atomic<std::uint64_t> published{0};   // poses published
  std::atomic<std::uint64_t> drops{0};       // frames missing from the frame-number sequence
  std::atomic<std::uint64_t> duplicates{0};  // frame numbers not above the last one
  std::atomic<std::uint64_t> malformed{0};   // datagrams rejected by the decoder
  std::atomic<std::uint64_t> truncated{0};   // datagrams longer than the receive buffer
  std::atomic<std::uint64_t> foreign{0};  // datagrams (and server infos) not from the server's IP
  std::atomic<std::uint64_t> body_missing{0};  // frames without the selected body
  std::atomic<std::uint64_t> model_definitions{0};
  std::atomic<std::uint64_t> model_requests{0};
  std::atomic<std::uint64_t> keepalives_sent{0};
  std::atomic<std::uint64_t> echo_samples{0};
  std::atomic<std::uint64_t> other_messages{0};  // responses, strings, foreign server infos
  std::atomic<std::int64_t> last_frame_ns{0};    // t_receive of the last frame decoded (0: none)
  // The last malformed datagram's DecodeErrorCode, as an int (-1: none yet).
  std::atomic<int> last_malformed_code{-1};
};

// Something worth a log line, handed to the sink as plain data (the sink formats it, or
// pushes it into an RT log ring). Thread context: called on the mocap thread.
struct NatNetEvent {
  enum class Kind : std::uint8_t {
    kMalformed,         // `error` of the latest; `count` malformed since the last report
    kTruncated,         // `count` truncated datagrams since the last report; `value` = length
    kModelDefinitions,  // received; `value` = the body's id, or -1 if the name is not there
    kServerInfo,        // an unexpected server info after start-up
  };
  Kind kind = Kind::kMalformed;
  std::uint16_t message_id = 0;
  core::proto::natnet::DecodeError error;
  std::uint64_t count = 0;
  std::int64_t value = 0;
};

using NatNetEventSink = void (*)(void* context, const NatNetEvent& event);

// What start-up learned from the server (or the options).
struct NatNetSession {
  bool server_answered = false;
  std::string app_name;
  Version app_version;
  Version server_version;  // as the server reported it
  Version version;         // used for parsing (forced or the server's)
  std::uint64_t clock_frequency_hz = 0;
  std::uint16_t data_port = kDefaultDataPort;
  std::string multicast_group;
  bool server_multicast = true;
  int receive_buffer_bytes = 0;  // SO_RCVBUF granted by the kernel
};

class NatNetClient {
 public:
  // Start-up: sockets, server info, first model-definition request. `out` must outlive the
  // client. `sink` (may be null) receives events on the mocap thread.
  [[nodiscard]] static Expected<std::unique_ptr<NatNetClient>> connect(
      const NatNetOptions& options, core::rt::LatestCell<MocapPose>& out,
      NatNetEventSink sink = nullptr, void* sink_context = nullptr);

  ~NatNetClient();
  NatNetClient(const NatNetClient&) = delete;
  NatNetClient& operator=(const NatNetClient&) = delete;

  // Mocap thread: waits up to `timeout_ns` for datagrams, handles every one waiting, and
  // sends what is due (keep-alive, echo, model-definition request). Returns the poses
  // published. RT-safe as the header says.
  int poll(std::int64_t timeout_ns);

  // Unicast: tells the server to stop sending (NAT_DISCONNECT). Also done by the destructor.
  void disconnect();

  [[nodiscard]] const NatNetStats& stats() const { return stats_; }
  [[nodiscard]] const NatNetSession& session() const { return session_; }
  // Mocap thread (or after it stopped): the body id being followed (-1: not resolved yet).
  [[nodiscard]] std::int32_t body_id() const { return body_id_; }
  [[nodiscard]] const core::proto::natnet::ClockSync& clock() const { return clock_; }
  // The last decoded frame (mocap thread only): for tools that print more than the pose.
  [[nodiscard]] const core::proto::natnet::FrameOfData& last_frame() const { return frame_; }
  [[nodiscard]] const core::proto::natnet::ModelDefinitions& models() const { return models_; }
  // Local command endpoint (where unicast frames go).
  [[nodiscard]] Endpoint command_endpoint() const { return command_.local(); }

 private:
  NatNetClient(const NatNetOptions& options, core::rt::LatestCell<MocapPose>& out,
               NatNetEventSink sink, void* sink_context);
  Expected<void> start();
  void handle(std::span<const std::uint8_t> datagram, std::int64_t t_receive_ns);
  void handle_frame(std::span<const std::uint8_t> datagram, std::int64_t t_receive_ns);
  void handle_models(std::span<const std::uint8_t> datagram);
  void malformed(std::uint16_t id, const core::proto::natnet::DecodeError& error,
                 std::int64_t t_ns);
  void send_due(std::int64_t t_ns);
  void send_command(std::span<const std::uint8_t> datagram);
  void emit(const NatNetEvent& event);
  int drain(const UdpSocket& socket);

  NatNetOptions options_;
  core::rt::LatestCell<MocapPose>& out_;
  NatNetEventSink sink_;
  void* sink_context_;
  NatNetSession session_;
  NatNetStats stats_;

  UdpSocket command_;
  UdpSocket data_;
  Endpoint server_command_;
  core::proto::natnet::FrameOfData frame_;
  core::proto::natnet::ModelDefinitions models_;
  core::proto::natnet::ClockSync clock_;
  std::vector<std::uint8_t> buffer_;  // one datagram, 64 KiB; allocated at start-up
  // Prebuilt requests, so the mocap thread never encodes.
  std::vector<std::uint8_t> keepalive_;
  std::vector<std::uint8_t> request_models_;
  std::vector<std::uint8_t> echo_;

  std::int32_t body_id_ = -1;
  bool body_by_name_ = false;
  bool have_last_frame_ = false;
  std::int32_t last_frame_number_ = 0;
  std::int64_t next_keepalive_ns_ = 0;
  std::int64_t next_echo_ns_ = 0;
  std::int64_t last_model_request_ns_ = 0;
  bool models_pending_ = false;
  std::int64_t next_malformed_report_ns_ = 0;
  std::uint64_t malformed_unreported_ = 0;
  std::uint64_t truncated_unreported_ = 0;
  bool disconnected_ = false;
};

// The common device view (drivers/platform/device_status.hpp) of a client: waiting until the
// server answered, open until a frame came, streaming while frames come, lost when none has for
// `lost_after_ns`. Items are decoded frames; errors malformed and truncated datagrams, the last
// malformed one's DecodeErrorCode the error; drops frame-number gaps. Any thread.
[[nodiscard]] platform::DeviceStatus device_status(const NatNetClient& client, std::string_view uri,
                                                   std::int64_t now_ns,
                                                   std::int64_t lost_after_ns) noexcept;

}  // namespace fbpf::drivers::mocap::natnet
