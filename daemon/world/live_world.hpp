// The live simulated world (`fbpf sim`, docs/sim.md): the paper's world of daemon/world run on
// the real clock, speaking the real protocols, so that the unmodified daemon flies in it. It is
// the world half of core/sim/closed_loop.cpp (vehicle, firmware, motion capture, camera) without
// the controller: the daemon is the controller.
//
// - CRTP over UDP (docs/crtp.md §5), one datagram one packet, on bind_ip:crtp_port: the packets
//   go to core/sim's CrazyflieFirmware with their receive time (thrust-0 unlock, 500 ms level-out,
//   2 s motors-off); the world answers the link echo (15:0), the link source (15:1), the platform
//   version queries (13:1) and cflib's scan probe (a lone 0xFF is answered with 0xFF, as
//   CrazySim's bridge does).
// - Physics at 1 kHz on absolute time: the quadrotor flies the firmware's stabilizer target;
//   motion capture samples it at mocap_rate_hz with the experiment's noise and latency.
// - NatNet (docs/natnet.md): a NatNetServer sends the rigid body at mocap_rate_hz, by multicast
//   through 127.0.0.1 by default, with model definitions naming the body and Motive's stamps, in
//   Motive's default Y-up axes (or Z-up).
// - The camera: the floor rendered from the vehicle's pose at camera_rate_hz and sent on a
//   sim:// socket (docs/sim-stream.md); a busy client misses frames, it never slows the world.
//   Frames are rendered only while a client is connected.
// - Several vehicles (`vehicles` > 1, one daemon each): each has its own CRTP port, camera
//   socket, rigid body and start; one NatNet server streams every body in one frame, as Motive
//   does. Vehicle 0 is the single vehicle of the options; vehicle_* below name the others.
// The world's clock is CLOCK_MONOTONIC: sim:// frames carry their render time, NatNet frames the
// server's monotonic ticks, and the firmware's watchdog runs on it.
// Thread context: start(), stop() and the destructor on the owner's thread; radio_uri(),
// mocap_uri(), camera_uri(), truth() and stats() from any thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "core/common/expected.hpp"
#include "core/sim/crazyflie_firmware.hpp"
#include "drivers/mocap/natnet/natnet_options.hpp"

namespace fbpf::world {

// The default CRTP port: CrazySim's first simulated Crazyflie (cflib scans 19850-19859).
inline constexpr std::uint16_t kDefaultCrtpPort = 19850;

struct LiveWorldOptions {
  std::filesystem::path arena;                 // an arena file (config/arenas/*.toml)
  std::filesystem::path calibration;           // the camera the world renders with (OpenCV YAML)
  std::string bind_ip = "127.0.0.1";           // the CRTP and NatNet command sockets
  std::uint16_t crtp_port = kDefaultCrtpPort;  // 0: ephemeral (tests)
  std::uint16_t natnet_command_port = drivers::mocap::natnet::kDefaultCommandPort;  // 0: ephemeral
  std::uint16_t natnet_data_port = drivers::mocap::natnet::kDefaultDataPort;
  std::string multicast_group = drivers::mocap::natnet::kDefaultMulticastGroup;
  bool natnet_multicast = true;  // false: unicast to the clients that connect
  // The interface multicast leaves by: loopback, so the stream stays on this host.
  std::string multicast_interface = "127.0.0.1";
  // The axes the rigid body is streamed in: Y-up is Motive's default (config/sim.toml says so).
  drivers::mocap::natnet::UpAxis up_axis = drivers::mocap::natnet::UpAxis::kYUp;
  double mocap_rate_hz = 120.0;
  std::int64_t mocap_latency_ns = 8'000'000;  // capture to delivery, as the experiment's
  std::filesystem::path camera_socket;        // empty: default_camera_socket()
  double camera_rate_hz = 30.0;
  std::uint64_t seed = 1;     // the noise and, with perturb_start, the start offset and yaw
  bool perturb_start = true;  // start as the experiment's trial 0 (world::trial_input(seed, 0))
  std::string rigid_body_name = "cf1";
  int rigid_body_id = 1;
  // How many vehicles fly in this world (1 to kMaxVehicles). Vehicle k > 0 has the CRTP port
  // crtp_port + k (ephemeral when crtp_port is 0), the camera socket vehicle_camera_socket(), the
  // rigid body vehicle_body_name() with id rigid_body_id + k, the experiment's trial k start
  // perturbation, and stands vehicle_spacing_m × k to the left of the start (seen from the start
  // towards the goal).
  int vehicles = 1;
  double vehicle_spacing_m = 0.3;
  // Each vehicle's battery (core/sim/battery.hpp), as pm.vbat and pm.state report it. With a
  // capacity of 0 it is off: it sags under thrust but never drains (a long run never meets the
  // daemon's battery failsafe); a capacity in mAh makes it drain with the thrust from
  // battery_charge (0..1 state of charge).
  double battery_capacity_mah = 0.0;
  double battery_charge = 1.0;
};

inline constexpr int kMaxVehicles = 8;

// Vehicle k's rigid body: vehicle 0's name with its trailing number raised by k ("cf1" -> "cf2"),
// or with k + 1 appended when it has none ("drone" -> "drone2").
[[nodiscard]] std::string vehicle_body_name(const std::string& first, int k);
// Vehicle k's camera socket: `first` for k = 0, else its name with "-" and the vehicle's rigid
// body before the extension ("/tmp/fbpf-sim-camera.sock" -> "/tmp/fbpf-sim-camera-cf2.sock").
[[nodiscard]] std::filesystem::path vehicle_camera_socket(const std::filesystem::path& first,
                                                          const std::string& first_body, int k);

// The sim:// socket when none is given: one fixed path, so that config/sim.toml names it on every
// machine (a per-user directory such as $XDG_RUNTIME_DIR would differ from user to user).
inline constexpr const char* kDefaultCameraSocket = "/tmp/fbpf-sim-camera.sock";
[[nodiscard]] std::filesystem::path default_camera_socket();

// The NatNet URI of a world with options `o` whose command socket is on `command_port`, following
// the rigid body `body` (vehicle 0's when empty).
[[nodiscard]] std::string natnet_uri(const LiveWorldOptions& o, std::uint16_t command_port,
                                     const std::string& body = {});

class LiveWorld {
 public:
  // Loads the world, binds every socket and starts the threads. Errors name the file or the
  // port ("udp 127.0.0.1:19850: Address already in use").
  [[nodiscard]] static Expected<std::unique_ptr<LiveWorld>> start(const LiveWorldOptions& options);
  ~LiveWorld();  // stop()
  LiveWorld(const LiveWorld&) = delete;
  LiveWorld& operator=(const LiveWorld&) = delete;

  // Stops and joins the threads; the sockets close (the camera socket file is removed).
  void stop();

  // The URIs for the configuration of vehicle k's fbpfd, with the bound ports.
  [[nodiscard]] std::string radio_uri(int k = 0) const;   // "udp://127.0.0.1:19850"
  [[nodiscard]] std::string mocap_uri(int k = 0) const;   // "natnet://IP:CMD?local=...&body=cf1"
  [[nodiscard]] std::string camera_uri(int k = 0) const;  // "sim:///tmp/fbpf-sim-camera.sock"
  [[nodiscard]] int vehicles() const;
  [[nodiscard]] const std::string& body_name(int k = 0) const;  // "cf1", "cf2", ...

  // The arena's name, start and goal (world frame, metres), for reports.
  struct Layout {
    std::string arena_name;
    Eigen::Vector2d size_m, start_m, goal_m;
    double goal_radius_m = 0.0;
    double flight_height_m = 0.0;
  };
  [[nodiscard]] const Layout& layout() const;

  // The true state's plain part: words a latest cell copies bytewise.
  struct TruthScalars {
    std::int64_t t_ns = 0;  // CLOCK_MONOTONIC; 0 before the first physics step
    double roll_rad = 0.0;  // Z-Y-X Euler angles of core/sim/quadrotor.hpp
    double pitch_rad = 0.0;
    double yaw_rad = 0.0;
    core::sim::SupervisorState supervisor = core::sim::SupervisorState::kIdle;
    bool motors_on = false;  // the firmware's setpoint drives the motors (thrust > 0)
    bool thrust_locked = true;
    core::sim::FirmwareCounts link;  // what the firmware read, by kind
    std::uint16_t thrust = 0;        // the motors' command (0-65535), for the battery
  };
  // Vehicle k's true state (z-up world), as the physics thread last published it.
  struct Truth : TruthScalars {
    Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  };
  [[nodiscard]] Truth truth(int k = 0) const;

  // Vehicle k's CRTP and camera counters; NatNet and physics are the world's (all vehicles').
  struct Stats {
    std::uint64_t crtp_datagrams_in = 0;
    std::uint64_t crtp_datagrams_out = 0;
    std::uint64_t crtp_bad_datagrams = 0;  // empty or oversize: dropped
    std::uint64_t crtp_scan_probes = 0;    // lone 0xFF answered
    std::uint64_t crtp_queue_full = 0;     // packets dropped on the way to the physics thread
    bool crtp_peer_active = false;         // a datagram within the last second
    std::uint64_t natnet_frames_sent = 0;
    std::uint64_t natnet_connects = 0;
    std::uint64_t natnet_model_requests = 0;
    std::uint64_t camera_frames_sent = 0;     // frames delivered to at least one client
    std::uint64_t camera_frames_skipped = 0;  // client deliveries skipped (client busy)
    int camera_clients = 0;
    std::uint64_t physics_steps = 0;
    std::uint64_t physics_overruns = 0;  // steps that ran past the next millisecond
  };
  [[nodiscard]] Stats stats(int k = 0) const;

 private:
  LiveWorld() = default;  // start() builds it
  struct Impl;            // the world and its threads (live_world.cpp)
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbpf::world
