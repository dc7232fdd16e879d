#include "daemon/world/live_world.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <optional>
#include <string_view>
#include <utility>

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
  crtp_port = options.crtp_port;
  auto fd = bind_udp(options.bind_ip, crtp_port);
  if (!fd) {
    return Unexpected(fd.error());
  }
  crtp_fd = *fd;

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
  core::proto::natnet::ModelDefinitions models;
  core::proto::natnet::RigidBodyDescription body;
  body.name = options.rigid_body_name;
  body.id = options.rigid_body_id;
  models.rigid_bodies.push_back(body);
  models.order.push_back({core::proto::natnet::DescriptionType::kRigidBody, 0});
  if (auto ok = natnet_server->set_models(models); !ok) {
    return Unexpected(ok.error());
  }
  // Last: a world that cannot bind its ports leaves another world's camera socket alone.
  camera_socket = options.camera_socket.empty() ? default_camera_socket() : options.camera_socket;
  auto sender = drivers::camera::SimFrameSender::listen(camera_socket,
                                                        {.width_px = camera.width_px,
                                                         .height_px = camera.height_px,
                                                         .field = world.setup.photometric.field,
                                                         .drop_when_busy = true});
  if (!sender) {
    const std::filesystem::path failed = std::exchange(camera_socket, {});  // not ours to remove
    return make_error("camera socket " + failed.string() + ": " + sender.error().message);
  }
  camera_sender = std::move(*sender);

  layout = {.arena_name = arena.name,
            .size_m = arena.size_m,
            .start_m = arena.start_m,
            .goal_m = arena.goal_m,
            .goal_radius_m = arena.goal_radius_m,
            .flight_height_m = arena.flight_height_m};
  return {};
}

Expected<void> LiveWorld::Impl::start_threads() {
  const auto start = [](const char* name, std::optional<platform::RtThread>& slot,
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
  return start("sim-camera", camera_thread, [this](const std::stop_token& s) { run_camera(s); });
}

void LiveWorld::Impl::run_physics(const std::stop_token& stop) {
  std::int64_t last_ns = platform::now_ns();
  std::int64_t next_mocap_ns = last_ns;
  std::int32_t last_delivered = -1;
  physics_loop.run(stop, [&](const platform::Tick& tick) {
    const std::int64_t t = tick.deadline_ns;
    for (Uplink up; uplink.try_pop(up);) {
      firmware.receive(up.packet, up.t_ns);
    }
    const sim::AttitudeTarget target = stabilizer_target(firmware.setpoint(t));
    // Skipped periods (an overloaded machine) are flown too: the world keeps the real time.
    vehicle->advance(target, static_cast<double>(t - last_ns) * 1e-9);
    last_ns = t;
    const sim::QuadrotorState& s = vehicle->state();
    if (t >= next_mocap_ns) {
      mocap->capture(t, s);
      next_mocap_ns += mocap->period_ns();
      if (next_mocap_ns <= t) {
        next_mocap_ns = t + mocap->period_ns();  // fell behind: no burst of stale samples
      }
    }
    core::MocapPose sample;
    if (mocap->latest(t, sample) && sample.frame_number != last_delivered) {
      last_delivered = sample.frame_number;
      delivered_mocap.publish(sample);
    }
    const Eigen::Vector3d& p = s.position_m;
    const Eigen::Vector3d& v = s.velocity_mps;
    truth.publish({.scalars = {.t_ns = t,
                               .roll_rad = s.roll_rad,
                               .pitch_rad = s.pitch_rad,
                               .yaw_rad = s.yaw_rad,
                               .supervisor = firmware.state(),
                               .motors_on = target.thrust > 0,
                               .thrust_locked = firmware.thrust_locked(),
                               .link = firmware.counts(),
                               .thrust = target.thrust},
                   .position_m = {p.x(), p.y(), p.z()},
                   .velocity_mps = {v.x(), v.y(), v.z()}});
    return true;
  });
}

void LiveWorld::Impl::run_natnet(const std::stop_token& stop) {
  natnet::ServeFramesOptions frames;
  frames.rate_hz = options.mocap_rate_hz;
  core::rt::LatestReader<core::MocapPose> reader(delivered_mocap);
  core::MocapPose pose;
  const auto fill = [&](std::int32_t, double, core::proto::natnet::FrameOfData& frame) {
    reader.read(pose);  // keeps the previous sample when none is new
    frame.rigid_bodies.push_back(streamed_body(pose, options.up_axis, options.rigid_body_id));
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
  // serve_frames() fails only for a frame it cannot encode: one rigid body always fits.
  (void)natnet::serve_frames(*natnet_server, frames, fill, stop);
  natnet_frames.store(natnet_server->stats().frames_sent, std::memory_order_relaxed);
}

void LiveWorld::Impl::run_camera(const std::stop_token& stop) {
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / options.camera_rate_hz));
  const Eigen::Matrix3d r_camera_body = core::pf::downward_camera_rotation();
  const bool interlaced = world.setup.photometric.field == core::vision::Field::kInterlaced;
  cv::Mat frame;
  std::uint64_t sequence = 0;
  platform::PeriodicLoop loop({.period_ns = period_ns});
  core::rt::LatestReader<TruthWords> reader(truth);
  TruthWords w;
  loop.run(stop, [&](const platform::Tick&) {
    const int clients = camera_sender->accept_pending();
    camera_clients.store(clients, std::memory_order_relaxed);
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
    renderer->render(*world.floor, even, odd, frame);
    // Stamped with the time of the pose it shows (at most a physics step before the render).
    const drivers::camera::SimSendResult r =
        camera_sender->send(frame.data, static_cast<int>(frame.step), w.scalars.t_ns, sequence++);
    if (r.delivered > 0) {
      camera_sent.fetch_add(1, std::memory_order_relaxed);
    }
    camera_skipped.fetch_add(static_cast<std::uint64_t>(r.skipped), std::memory_order_relaxed);
    camera_clients.store(camera_sender->clients(), std::memory_order_relaxed);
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
  const sim::TrialInput input =
      options.perturb_start ? trial_input(options.seed, 0) : sim::TrialInput{.seed = options.seed};
  impl->mocap.emplace(mocap, input.seed + 2);
  sim::QuadrotorState initial;
  initial.position_m = {arena.start_m.x() + input.start_offset_m.x(),
                        arena.start_m.y() + input.start_offset_m.y(), 0.0};
  initial.yaw_rad = arena.start_yaw_rad + input.yaw_offset_rad;
  auto vehicle = sim::Quadrotor::create(setup.vehicle, initial);
  if (!vehicle) {
    return Unexpected(vehicle.error());
  }
  impl->vehicle.emplace(std::move(*vehicle));
  impl->firmware = sim::CrazyflieFirmware(setup.firmware);
  auto renderer =
      sim::CameraRenderer::create(setup.render_geometry, setup.photometric, input.seed + 1);
  if (!renderer) {
    return Unexpected(renderer.error());
  }
  impl->renderer.emplace(std::move(*renderer));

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

std::string LiveWorld::radio_uri() const {
  return "udp://" + endpoint_text(impl_->options.bind_ip, impl_->crtp_port);
}

std::string natnet_uri(const LiveWorldOptions& o, std::uint16_t command_port) {
  std::string uri = "natnet://" + endpoint_text(o.bind_ip, command_port) + "?local=" + o.bind_ip;
  if (o.natnet_multicast) {
    uri += "&multicast=" + o.multicast_group + "&data_port=" + std::to_string(o.natnet_data_port);
  } else {
    uri += "&unicast=1";
  }
  return uri + "&body=" + o.rigid_body_name;
}

std::string LiveWorld::mocap_uri() const {
  return natnet_uri(impl_->options, impl_->natnet_command_port);
}

std::string LiveWorld::camera_uri() const {
  return "sim://" + impl_->camera_socket.string();
}

const LiveWorld::Layout& LiveWorld::layout() const {
  return impl_->layout;
}

LiveWorld::Truth LiveWorld::truth() const {
  TruthWords w;
  if (impl_->truth.read(w) == 0) {
    return {};
  }
  Truth t;
  static_cast<TruthScalars&>(t) = w.scalars;
  t.position_m = Eigen::Vector3d(w.position_m[0], w.position_m[1], w.position_m[2]);
  t.velocity_mps = Eigen::Vector3d(w.velocity_mps[0], w.velocity_mps[1], w.velocity_mps[2]);
  return t;
}

LiveWorld::Stats LiveWorld::stats() const {
  const Impl& i = *impl_;
  constexpr auto kRelaxed = std::memory_order_relaxed;
  Stats s;
  s.crtp_datagrams_in = i.crtp_in.load(kRelaxed);
  s.crtp_datagrams_out = i.crtp_out.load(kRelaxed);
  s.crtp_bad_datagrams = i.crtp_bad.load(kRelaxed);
  s.crtp_scan_probes = i.crtp_scans.load(kRelaxed);
  s.crtp_queue_full = i.crtp_queue_full.load(kRelaxed);
  const std::int64_t last = i.crtp_last_ns.load(kRelaxed);
  s.crtp_peer_active = last > 0 && platform::now_ns() - last <= kPeerActiveNs;
  s.natnet_frames_sent = i.natnet_frames.load(kRelaxed);
  s.natnet_connects = i.natnet_connects.load(kRelaxed);
  s.natnet_model_requests = i.natnet_model_requests.load(kRelaxed);
  s.camera_frames_sent = i.camera_sent.load(kRelaxed);
  s.camera_frames_skipped = i.camera_skipped.load(kRelaxed);
  s.camera_clients = i.camera_clients.load(kRelaxed);
  const platform::LoopStats loop = i.physics_loop.stats();
  s.physics_steps = loop.cycles;
  s.physics_overruns = loop.overruns;
  return s;
}

}  // namespace fbpf::world
