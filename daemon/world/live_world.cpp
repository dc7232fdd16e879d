#include "daemon/world/live_world.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>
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
#include "core/sim/camera_renderer.hpp"
#include "core/sim/mocap.hpp"
#include "core/sim/quadrotor.hpp"
#include "daemon/world/live_world_impl.hpp"
#include "daemon/world/paper_setup.hpp"
#include "drivers/camera/sim_stream_sender.hpp"
#include "drivers/mocap/natnet/natnet_server.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/periodic_loop.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace fbpf::world {

namespace {

using namespace live;  // NOLINT(google-build-using-namespace): the world's own internals

// The attitude the vehicle's stabilizer runs (as in the lockstep loop: the onboard velocity
// controller is not modelled, so velocity setpoints leave the motors off).
sim::AttitudeTarget stabilizer_target(const sim::FirmwareSetpoint& sp) {
  return sp.mode == sim::FirmwareMode::kAttitude ? sp.attitude : sim::AttitudeTarget{};
}

std::string endpoint_text(const std::string& ip, std::uint16_t port) {
  return ip + ":" + std::to_string(port);
}

// A UDP socket bound to ip:port (0: ephemeral); the bound port in `port`.
Expected<int> bind_udp(const std::string& ip, std::uint16_t& port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1) {
    return make_error("udp " + endpoint_text(ip, port) + ": not an IPv4 address");
  }
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    return make_error("udp " + endpoint_text(ip, port) + ": " + std::strerror(errno));
  }
  if (bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int error = errno;
    close(fd);
    return make_error("udp " + endpoint_text(ip, port) + ": " + std::strerror(error));
  }
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  port = ntohs(a.sin_port);
  return fd;
}

// The z-up world pose in the axes the rigid body is streamed in (docs/natnet.md; the inverse of
// drivers/mocap/natnet/axis.hpp's to_world): Y-up p = (x, z, −y), q = (qx, qz, −qy, qw).
core::proto::natnet::RigidBody streamed_body(const core::MocapPose& pose, natnet::UpAxis axis,
                                             int id) {
  core::proto::natnet::RigidBody body;
  body.id = id;
  const double* p = pose.p_world_m;
  const double* q = pose.q_world_body;
  const auto f = [](double v) { return static_cast<float>(v); };
  if (axis == natnet::UpAxis::kYUp) {
    body.position_m = {f(p[0]), f(p[2]), f(-p[1])};
    body.orientation = {f(q[0]), f(q[2]), f(-q[1]), f(q[3])};
  } else {
    body.position_m = {f(p[0]), f(p[1]), f(p[2])};
    body.orientation = {f(q[0]), f(q[1]), f(q[2]), f(q[3])};
  }
  body.mean_error_m = 0.0002F;
  body.params = pose.tracking_valid ? core::proto::natnet::kRigidBodyTrackingValid : 0;
  return body;
}

}  // namespace

std::filesystem::path default_camera_socket() {
  return kDefaultCameraSocket;
}

Expected<void> LiveWorld::Impl::open_sockets() {
  const sim::Arena& arena = world.arena->arena;
  const core::vision::CameraParams& camera = world.setup.camera;
  for (auto& v : vehicles) {
    auto fd = bind_udp(options.bind_ip, v->crtp_port);
    if (!fd) {
      return Unexpected(fd.error());
    }
    v->crtp_fd = *fd;
  }

  auto opened = natnet::NatNetServer::open({.bind_ip = options.bind_ip,
                                            .command_port = options.natnet_command_port,
                                            .multicast = options.natnet_multicast,
                                            .multicast_group = options.multicast_group,
                                            .multicast_interface = options.multicast_interface,
                                            .data_port = options.natnet_data_port,
                                            .app_name = "fbpf sim"});
  if (!opened) {
    return make_error("natnet " + endpoint_text(options.bind_ip, options.natnet_command_port) +
                      ": " + opened.error().message);
  }
  natnet_server = std::move(*opened);
  natnet_command_port = natnet_server->command_endpoint().port;
  // Every vehicle's rigid body in one model list, as Motive describes every body it tracks.
  core::proto::natnet::ModelDefinitions models;
  for (const auto& v : vehicles) {
    core::proto::natnet::RigidBodyDescription body;
    body.name = v->body_name;
    body.id = v->body_id;
    models.order.push_back({core::proto::natnet::DescriptionType::kRigidBody,
                            static_cast<std::uint32_t>(models.rigid_bodies.size())});
    models.rigid_bodies.push_back(body);
  }
  if (auto ok = natnet_server->set_models(models); !ok) {
    return Unexpected(ok.error());
  }
  // Last: a world that cannot bind its ports leaves another world's camera socket alone.
  for (std::size_t k = 0; k < vehicles.size(); ++k) {
    Vehicle& v = *vehicles[k];
    const std::filesystem::path first =
        options.camera_socket.empty() ? default_camera_socket() : options.camera_socket;
    const std::filesystem::path path =
        vehicle_camera_socket(first, options.rigid_body_name, static_cast<int>(k));
    auto sender =
        drivers::camera::SimFrameSender::listen(path, {.width_px = camera.width_px,
                                                       .height_px = camera.height_px,
                                                       .field = world.setup.photometric.field,
                                                       .drop_when_busy = true});
    if (!sender) {
      // Not ours to remove; the vehicles before this one remove theirs.
      return make_error("camera socket " + path.string() + ": " + sender.error().message);
    }
    v.camera_socket = path;
    v.camera_sender = std::move(*sender);
  }

  layout = {.arena_name = arena.name,
            .size_m = arena.size_m,
            .start_m = arena.start_m,
            .goal_m = arena.goal_m,
            .goal_radius_m = arena.goal_radius_m,
            .flight_height_m = arena.flight_height_m};
  return {};
}

Expected<void> LiveWorld::Impl::start_threads() {
  const auto start = [](const std::string& name, std::optional<platform::RtThread>& slot,
                        platform::RtThread::Body body) -> Expected<void> {
    auto t = platform::RtThread::start({.name = name}, std::move(body));
    if (!t) {
      return Unexpected(t.error());
    }
    slot.emplace(std::move(*t));
    return {};
  };
  if (auto ok = start("sim-physics", physics_thread,
                      [this](const std::stop_token& s) { run_physics(s); });
      !ok) {
    return ok;
  }
  if (auto ok = start("sim-crtp", crtp_thread, [this](const std::stop_token& s) { run_crtp(s); });
      !ok) {
    return ok;
  }
  if (auto ok =
          start("sim-natnet", natnet_thread, [this](const std::stop_token& s) { run_natnet(s); });
      !ok) {
    return ok;
  }
  // One camera thread a vehicle: the render is the world's heaviest work.
  for (std::size_t k = 0; k < vehicles.size(); ++k) {
    Vehicle& v = *vehicles[k];
    const std::string name = k == 0 ? "sim-camera" : "sim-camera" + std::to_string(k + 1);
    if (auto ok = start(name, v.camera_thread,
                        [this, &v](const std::stop_token& s) { run_camera(v, s); });
        !ok) {
      return ok;
    }
  }
  return {};
}

void LiveWorld::Impl::run_physics(const std::stop_token& stop) {
  std::int64_t last_ns = platform::now_ns();
  for (auto& v : vehicles) {
    v->next_mocap_ns = last_ns;
  }
  physics_loop.run(stop, [&](const platform::Tick& tick) {
    const std::int64_t t = tick.deadline_ns;
    // Skipped periods (an overloaded machine) are flown too: the world keeps the real time.
    const double dt_s = static_cast<double>(t - last_ns) * 1e-9;
    last_ns = t;
    for (auto& vehicle : vehicles) {
      step(*vehicle, t, dt_s);
    }
    return true;
  });
}

void LiveWorld::Impl::step(Vehicle& v, std::int64_t t, double dt_s) {
  for (Uplink up; v.uplink.try_pop(up);) {
    v.firmware.receive(up.packet, up.t_ns);
  }
  const sim::AttitudeTarget target = stabilizer_target(v.firmware.setpoint(t));
  v.quadrotor->advance(target, dt_s);
  const sim::QuadrotorState& s = v.quadrotor->state();
  if (t >= v.next_mocap_ns) {
    v.mocap->capture(t, s);
    v.next_mocap_ns += v.mocap->period_ns();
    if (v.next_mocap_ns <= t) {
      v.next_mocap_ns = t + v.mocap->period_ns();  // fell behind: no burst of stale samples
    }
  }
  core::MocapPose sample;
  if (v.mocap->latest(t, sample) && sample.frame_number != v.last_delivered) {
    v.last_delivered = sample.frame_number;
    v.delivered_mocap.publish(sample);
  }
  const Eigen::Vector3d& p = s.position_m;
  const Eigen::Vector3d& vel = s.velocity_mps;
  v.truth.publish({.scalars = {.t_ns = t,
                               .roll_rad = s.roll_rad,
                               .pitch_rad = s.pitch_rad,
                               .yaw_rad = s.yaw_rad,
                               .supervisor = v.firmware.state(),
                               .motors_on = target.thrust > 0,
                               .thrust_locked = v.firmware.thrust_locked(),
                               .link = v.firmware.counts(),
                               .thrust = target.thrust},
                   .position_m = {p.x(), p.y(), p.z()},
                   .velocity_mps = {vel.x(), vel.y(), vel.z()}});
}

void LiveWorld::Impl::run_natnet(const std::stop_token& stop) {
  natnet::ServeFramesOptions frames;
  frames.rate_hz = options.mocap_rate_hz;
  // One reader and last pose a vehicle, made before the frames start.
  std::vector<core::rt::LatestReader<core::MocapPose>> readers;
  readers.reserve(vehicles.size());
  for (const auto& v : vehicles) {
    readers.emplace_back(v->delivered_mocap);
  }
  std::vector<core::MocapPose> poses(vehicles.size());
  const auto fill = [&](std::int32_t, double, core::proto::natnet::FrameOfData& frame) {
    for (std::size_t k = 0; k < vehicles.size(); ++k) {
      readers[k].read(poses[k]);  // keeps the previous sample when none is new
      frame.rigid_bodies.push_back(streamed_body(poses[k], options.up_axis, vehicles[k]->body_id));
    }
    // Every vehicle's motion capture samples at the same physics steps: the first's stamps are
    // the frame's.
    const core::MocapPose& pose = poses.front();
    if (pose.has_mid_exposure) {
      // Motive's stamps of this sample: the cameras' mid-exposure when it was captured, the
      // data at Motive half the latency later (the rest is its processing and the network).
      frame.has_high_res_stamps = true;
      frame.mid_exposure_ticks = natnet_server->ticks_at(pose.t_mid_exposure_ns);
      frame.data_received_ticks =
          natnet_server->ticks_at(pose.t_mid_exposure_ns + options.mocap_latency_ns / 2);
    }
    const natnet::NatNetServerStats& s = natnet_server->stats();
    natnet_frames.store(s.frames_sent, std::memory_order_relaxed);
    natnet_connects.store(s.connects, std::memory_order_relaxed);
    natnet_model_requests.store(s.model_requests, std::memory_order_relaxed);
  };
  // serve_frames() fails only for a frame it cannot encode: kMaxVehicles rigid bodies fit.
  (void)natnet::serve_frames(*natnet_server, frames, fill, stop);
  natnet_frames.store(natnet_server->stats().frames_sent, std::memory_order_relaxed);
}

void LiveWorld::Impl::run_camera(Vehicle& v, const std::stop_token& stop) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / options.camera_rate_hz));
  const Eigen::Matrix3d r_camera_body = core::pf::downward_camera_rotation();
  const bool interlaced = world.setup.photometric.field == core::vision::Field::kInterlaced;
  cv::Mat frame;
  std::uint64_t sequence = 0;
  platform::PeriodicLoop loop({.period_ns = period_ns});
  core::rt::LatestReader<TruthWords> reader(v.truth);
  TruthWords w;
  loop.run(stop, [&](const platform::Tick&) {
    const int clients = v.camera_sender->accept_pending();
    v.camera_clients.store(clients, std::memory_order_relaxed);
    reader.read(w);  // keeps the previous state while the writer is mid-store
    if (clients == 0 || w.scalars.t_ns == 0) {
      return true;  // nobody watches (or no physics step yet): no frame is rendered
    }
    const Eigen::Vector3d position(w.position_m[0], w.position_m[1], w.position_m[2]);
    const Eigen::Matrix3d r_world_body =
        sim::rotation_from_euler(w.scalars.roll_rad, w.scalars.pitch_rad, w.scalars.yaw_rad);
    const sim::CameraPose even = sim::camera_pose(position, r_world_body, r_camera_body);
    sim::CameraPose odd = even;
    if (interlaced) {
      // The odd field half a frame later, on the vehicle's velocity (as the lockstep loop does).
      odd.position_m += Eigen::Vector3d(w.velocity_mps[0], w.velocity_mps[1], w.velocity_mps[2]) *
                        (0.5 * static_cast<double>(period_ns) * 1e-9);
    }
    v.renderer->render(*world.floor, even, odd, frame);
    // Stamped with the time of the pose it shows (at most a physics step before the render).
    const drivers::camera::SimSendResult r =
        v.camera_sender->send(frame.data, static_cast<int>(frame.step), w.scalars.t_ns, sequence++);
    if (r.delivered > 0) {
      v.camera_sent.fetch_add(1, std::memory_order_relaxed);
    }
    v.camera_skipped.fetch_add(static_cast<std::uint64_t>(r.skipped), std::memory_order_relaxed);
    v.camera_clients.store(v.camera_sender->clients(), std::memory_order_relaxed);
    return true;
  });
}

LiveWorld::~LiveWorld() {
  stop();
}

Expected<std::unique_ptr<LiveWorld>> LiveWorld::start(const LiveWorldOptions& options) {
  if (!(options.camera_rate_hz > 0.0 && options.camera_rate_hz <= 240.0)) {
    return make_error("camera rate must be in (0, 240] Hz", "camera_rate_hz");
  }
  if (options.vehicles < 1 || options.vehicles > kMaxVehicles) {
    return make_error("vehicles must be 1 to " + std::to_string(kMaxVehicles), "vehicles");
  }
  if (options.crtp_port != 0 && options.crtp_port + options.vehicles - 1 > 65535) {
    return make_error("CRTP ports " + std::to_string(options.crtp_port) + " + " +
                          std::to_string(options.vehicles - 1) + " pass 65535",
                      "crtp_port");
  }
  if (!(std::isfinite(options.vehicle_spacing_m) && options.vehicle_spacing_m >= 0.0)) {
    return make_error("vehicle spacing must be a distance >= 0 m", "vehicle_spacing_m");
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  // The navigation timeout of the experiment's setup plays no part in a live world.
  constexpr double kUnusedTimeoutS = 60.0;
  auto loaded = load_world(options.arena, options.calibration, kUnusedTimeoutS);
  if (!loaded) {
    return Unexpected(loaded.error());
  }
  impl->world = std::move(*loaded);
  const sim::TrialSetup& setup = impl->world.setup;
  const sim::Arena& arena = impl->world.arena->arena;

  sim::MocapOptions mocap = setup.mocap;
  mocap.rate_hz = options.mocap_rate_hz;
  mocap.latency_ns = options.mocap_latency_ns;
  if (auto ok = sim::validate(mocap); !ok) {
    return Unexpected(ok.error());
  }
  // Vehicle k stands k spacings to the left of the start, seen towards the goal.
  const Eigen::Vector2d towards_goal = arena.goal_m - arena.start_m;
  const Eigen::Vector2d left =
      towards_goal.norm() > 0.0 ? Eigen::Vector2d(-towards_goal.y(), towards_goal.x()).normalized()
                                : Eigen::Vector2d(0.0, 1.0);
  for (int k = 0; k < options.vehicles; ++k) {
    auto v = std::make_unique<Vehicle>();
    v->body_name = vehicle_body_name(options.rigid_body_name, k);
    v->body_id = options.rigid_body_id + k;
    v->battery = sim::Battery(
        {.capacity_mah = options.battery_capacity_mah, .initial_charge = options.battery_charge});
    v->crtp_port = options.crtp_port == 0 ? 0 : static_cast<std::uint16_t>(options.crtp_port + k);
    const sim::TrialInput input =
        options.perturb_start
            ? trial_input(options.seed, k)
            : sim::TrialInput{.seed = options.seed + static_cast<std::uint64_t>(k)};
    v->mocap.emplace(mocap, input.seed + 2);
    const Eigen::Vector2d start =
        arena.start_m + input.start_offset_m + options.vehicle_spacing_m * k * left;
    sim::QuadrotorState initial;
    initial.position_m = {start.x(), start.y(), 0.0};
    initial.yaw_rad = arena.start_yaw_rad + input.yaw_offset_rad;
    auto quadrotor = sim::Quadrotor::create(setup.vehicle, initial);
    if (!quadrotor) {
      return Unexpected(quadrotor.error());
    }
    v->quadrotor.emplace(std::move(*quadrotor));
    v->firmware = sim::CrazyflieFirmware(setup.firmware);
    auto renderer =
        sim::CameraRenderer::create(setup.render_geometry, setup.photometric, input.seed + 1);
    if (!renderer) {
      return Unexpected(renderer.error());
    }
    v->renderer.emplace(std::move(*renderer));
    impl->vehicles.push_back(std::move(v));
  }

  if (auto ok = impl->open_sockets(); !ok) {
    return Unexpected(ok.error());
  }
  if (auto ok = impl->start_threads(); !ok) {
    return Unexpected(ok.error());
  }
  std::unique_ptr<LiveWorld> world(new LiveWorld());
  world->impl_ = std::move(impl);
  return world;
}

void LiveWorld::stop() {
  if (impl_) {
    impl_->stop_threads();
  }
}

std::string vehicle_body_name(const std::string& first, int k) {
  if (k == 0) {
    return first;
  }
  std::size_t digits = first.size();
  while (digits > 0 && std::isdigit(static_cast<unsigned char>(first[digits - 1])) != 0) {
    --digits;
  }
  if (digits == first.size() || first.size() - digits > 9) {
    return first + std::to_string(k + 1);
  }
  return first.substr(0, digits) + std::to_string(std::stol(first.substr(digits)) + k);
}

std::filesystem::path vehicle_camera_socket(const std::filesystem::path& first,
                                            const std::string& first_body, int k) {
  if (k == 0) {
    return first;
  }
  std::filesystem::path p = first;
  p.replace_filename(first.stem().string() + "-" + vehicle_body_name(first_body, k) +
                     first.extension().string());
  return p;
}

std::string LiveWorld::radio_uri(int k) const {
  return "udp://" + endpoint_text(impl_->options.bind_ip, impl_->vehicle(k).crtp_port);
}

std::string natnet_uri(const LiveWorldOptions& o, std::uint16_t command_port,
                       const std::string& body) {
  std::string uri = "natnet://" + endpoint_text(o.bind_ip, command_port) + "?local=" + o.bind_ip;
  if (o.natnet_multicast) {
    uri += "&multicast=" + o.multicast_group + "&data_port=" + std::to_string(o.natnet_data_port);
  } else {
    uri += "&unicast=1";
  }
  return uri + "&body=" + (body.empty() ? o.rigid_body_name : body);
}

std::string LiveWorld::mocap_uri(int k) const {
  return natnet_uri(impl_->options, impl_->natnet_command_port, body_name(k));
}

std::string LiveWorld::camera_uri(int k) const {
  return "sim://" + impl_->vehicle(k).camera_socket.string();
}

int LiveWorld::vehicles() const {
  return static_cast<int>(impl_->vehicles.size());
}

const std::string& LiveWorld::body_name(int k) const {
  return impl_->vehicle(k).body_name;
}

const LiveWorld::Layout& LiveWorld::layout() const {
  return impl_->layout;
}

LiveWorld::Truth LiveWorld::truth(int k) const {
  TruthWords w;
  if (impl_->vehicle(k).truth.read(w) == 0) {
    return {};
  }
  Truth t;
  static_cast<TruthScalars&>(t) = w.scalars;
  t.position_m = Eigen::Vector3d(w.position_m[0], w.position_m[1], w.position_m[2]);
  t.velocity_mps = Eigen::Vector3d(w.velocity_mps[0], w.velocity_mps[1], w.velocity_mps[2]);
  return t;
}

LiveWorld::Stats LiveWorld::stats(int k) const {
  const Impl& i = *impl_;
  const Vehicle& v = i.vehicle(k);
  constexpr auto kRelaxed = std::memory_order_relaxed;
  Stats s;
  s.crtp_datagrams_in = v.crtp_in.load(kRelaxed);
  s.crtp_datagrams_out = v.crtp_out.load(kRelaxed);
  s.crtp_bad_datagrams = v.crtp_bad.load(kRelaxed);
  s.crtp_scan_probes = v.crtp_scans.load(kRelaxed);
  s.crtp_queue_full = v.crtp_queue_full.load(kRelaxed);
  const std::int64_t last = v.crtp_last_ns.load(kRelaxed);
  s.crtp_peer_active = last > 0 && platform::now_ns() - last <= kPeerActiveNs;
  s.natnet_frames_sent = i.natnet_frames.load(kRelaxed);
  s.natnet_connects = i.natnet_connects.load(kRelaxed);
  s.natnet_model_requests = i.natnet_model_requests.load(kRelaxed);
  s.camera_frames_sent = v.camera_sent.load(kRelaxed);
  s.camera_frames_skipped = v.camera_skipped.load(kRelaxed);
  s.camera_clients = v.camera_clients.load(kRelaxed);
  const platform::LoopStats loop = i.physics_loop.stats();
  s.physics_steps = loop.cycles;
  s.physics_overruns = loop.overruns;
  return s;
}

}  // namespace fbpf::world
