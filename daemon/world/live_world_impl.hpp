// The live world's inside (daemon/world/live_world.hpp): its state, shared by the threads, and
// the constants they share. Internal to daemon/world: live_world.cpp (start-up, physics, NatNet,
// camera) and live_crtp.cpp (CRTP over UDP: the datagrams, the answers the world gives itself).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <opencv2/core/mat.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/fbpf/image_body_map.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/service.hpp"
#include "core/proto/natnet/messages.hpp"
#include "core/rt/latest_cell.hpp"
#include "core/rt/spsc_ring.hpp"
#include "core/sim/battery.hpp"
#include "core/sim/camera_renderer.hpp"
#include "core/sim/log_param_service.hpp"
#include "core/sim/mocap.hpp"
#include "core/sim/quadrotor.hpp"
#include "daemon/world/live_world.hpp"
#include "daemon/world/paper_setup.hpp"
#include "drivers/camera/sim_stream_sender.hpp"
#include "drivers/mocap/natnet/natnet_server.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/periodic_loop.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace fbpf::world {

// Internal to the world's sources (this header is not included by live_world.hpp's users).
namespace crtp = core::proto::crtp;
namespace natnet = drivers::mocap::natnet;
namespace platform = drivers::platform;
namespace sim = core::sim;

namespace live {

inline constexpr std::int64_t kPhysicsPeriodNs = core::kNsPerMs;
// Packets between two physics steps: a 100 Hz setpoint stream and a 120 Hz external pose give
// about 2 a millisecond; the ring holds a few hundred milliseconds of a burst.
inline constexpr std::size_t kUplinkCapacity = 512;
// The CRTP thread looks at its stop token this often while no datagram arrives.
inline constexpr int kCrtpPollMs = 100;
// A CRTP peer counts as connected while its datagrams are at most this old.
inline constexpr std::int64_t kPeerActiveNs = core::kNsPerS;
// Room for one byte more than a CRTP frame, so that an oversize datagram is seen as one.
inline constexpr std::size_t kDatagramBytes = crtp::kMaxFrameBytes + 1;
// How the world introduces itself to version queries (13:1): the modelled firmware's protocol
// (core/sim/crazyflie_firmware.hpp), a release tag of that protocol and the Crazyflie 2.1.
inline constexpr std::string_view kFirmwareTag = "2026.04";
inline constexpr std::string_view kDeviceType = "CF2.1";
// 15:1: the link source reply starts with this banner (30 bytes in all).
inline constexpr std::string_view kLinkSourceBanner = "Bitcraze Crazyflie";
inline constexpr std::uint8_t kVersionReplyHeader = 0xDD;  // 13:1 with the link bits

// What one physics step publishes: plain words, so that the latest cell copies it bytewise.
struct TruthWords {
  LiveWorld::TruthScalars scalars;
  double position_m[3] = {0.0, 0.0, 0.0};
  double velocity_mps[3] = {0.0, 0.0, 0.0};
};

// One uplink packet on its way from the CRTP thread to the firmware, with its receive time.
struct Uplink {
  std::int64_t t_ns = 0;
  crtp::Packet packet;
};

// One vehicle of the world: its sockets, its models, what its threads share, its counters.
struct Vehicle {
  std::string body_name;
  int body_id = 1;
  std::filesystem::path camera_socket;  // set once the socket is ours (removed on destruction)

  // Sockets, opened by open_sockets().
  int crtp_fd = -1;
  std::uint16_t crtp_port = 0;
  std::unique_ptr<drivers::camera::SimFrameSender> camera_sender;

  // The physics thread's own (thread-bound once the threads run).
  std::optional<sim::Quadrotor> quadrotor;
  sim::CrazyflieFirmware firmware;
  std::optional<sim::MocapModel> mocap;
  std::int64_t next_mocap_ns = 0;
  std::int32_t last_delivered = -1;
  // The camera thread's own.
  std::optional<sim::CameraRenderer> renderer;
  // The CRTP thread's own: the log and param services, the battery they report, and where the
  // log data goes (the last peer that spoke to them).
  sim::LogParamService log_param;
  sim::Battery battery;
  std::optional<sockaddr_in> log_peer;
  std::int64_t boot_ns = 0;
  std::int64_t battery_t_ns = 0;

  // Between the threads.
  core::rt::SpscRing<Uplink> uplink{kUplinkCapacity};     // CRTP thread -> physics
  core::rt::LatestCell<TruthWords> truth;                 // physics -> any
  core::rt::LatestCell<core::MocapPose> delivered_mocap;  // physics -> NatNet thread

  // Counters: each written by one thread, read by stats() from any (relaxed: plain tallies).
  std::atomic<std::uint64_t> crtp_in{0};
  std::atomic<std::uint64_t> crtp_out{0};
  std::atomic<std::uint64_t> crtp_bad{0};
  std::atomic<std::uint64_t> crtp_scans{0};
  std::atomic<std::uint64_t> crtp_queue_full{0};
  std::atomic<std::int64_t> crtp_last_ns{0};
  std::atomic<std::uint64_t> camera_sent{0};
  std::atomic<std::uint64_t> camera_skipped{0};
  std::atomic<int> camera_clients{0};

  std::optional<platform::RtThread> camera_thread;  // joined by the world before the rest

  Vehicle() = default;
  Vehicle(const Vehicle&) = delete;
  Vehicle& operator=(const Vehicle&) = delete;
  ~Vehicle() {
    if (crtp_fd >= 0) {
      close(crtp_fd);
    }
    camera_sender.reset();
    if (!camera_socket.empty()) {
      std::error_code ignored;
      std::filesystem::remove(camera_socket, ignored);
    }
  }

  void send_to(const sockaddr_in& to, const std::uint8_t* data, std::size_t size);
};

}  // namespace live

struct LiveWorld::Impl {
  using TruthWords = live::TruthWords;
  using Uplink = live::Uplink;
  using Vehicle = live::Vehicle;

  LiveWorldOptions options;
  World world;
  Layout layout;
  // Built by start() before any thread runs; never resized after (the threads hold references).
  std::vector<std::unique_ptr<Vehicle>> vehicles;
  [[nodiscard]] Vehicle& vehicle(int k) const { return *vehicles.at(static_cast<std::size_t>(k)); }

  std::unique_ptr<natnet::NatNetServer> natnet_server;
  std::uint16_t natnet_command_port = 0;

  platform::PeriodicLoop physics_loop{{.period_ns = live::kPhysicsPeriodNs}};
  std::atomic<std::uint64_t> natnet_frames{0};
  std::atomic<std::uint64_t> natnet_connects{0};
  std::atomic<std::uint64_t> natnet_model_requests{0};

  // Last: started after everything they use, joined (destroyed) first.
  std::optional<platform::RtThread> physics_thread;
  std::optional<platform::RtThread> crtp_thread;
  std::optional<platform::RtThread> natnet_thread;

  ~Impl() { stop_threads(); }

  void stop_threads() {
    std::vector<std::optional<platform::RtThread>*> threads;
    for (auto& v : vehicles) {
      threads.push_back(&v->camera_thread);
    }
    for (auto* t : {&natnet_thread, &crtp_thread, &physics_thread}) {
      threads.push_back(t);
    }
    for (auto* t : threads) {
      if (*t) {
        (*t)->request_stop();
      }
    }
    for (auto* t : threads) {
      if (*t) {
        (*t)->join();
        t->reset();
      }
    }
  }

  Expected<void> open_sockets();
  Expected<void> start_threads();
  void run_physics(const std::stop_token& stop);
  void step(Vehicle& v, std::int64_t t, double dt_s);  // one physics step of vehicle v
  void run_crtp(const std::stop_token& stop);
  void run_natnet(const std::stop_token& stop);
  void run_camera(Vehicle& v, const std::stop_token& stop);
  void receive_all(Vehicle& v) const;  // every datagram waiting on v's socket
  void answer(Vehicle& v, const std::uint8_t* datagram, std::size_t size, const sockaddr_in& from,
              std::int64_t t_ns) const;
  // live_logparam.cpp: the log and param ports of each vehicle, answered on the CRTP thread.
  bool answer_log_param(Vehicle& v, const crtp::Packet& p, const sockaddr_in& from,
                        std::int64_t t_ns) const;
  void send_due_log(Vehicle& v, std::int64_t t_ns) const;
  static void refresh_log_values(Vehicle& v, std::int64_t t_ns);
  [[nodiscard]] int crtp_wait_ms() const;
};

}  // namespace fbpf::world
