// `fbpf sim`: the live simulated world (daemon/world/live_world.hpp, docs/sim.md) for fbpfd to
// fly in: prints the URIs for the configuration, a status line every second, and with --out the
// true trajectory (truth.csv) and its top view; SIGINT or SIGTERM stops it.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/stop_signals.hpp"
#include "daemon/fbpf/commands.hpp"
#include "daemon/fbpf/experiment_report.hpp"
#include "daemon/world/arena_file.hpp"
#include "daemon/world/live_world.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::tool {

namespace {

namespace nn = drivers::mocap::natnet;
using core::kNsPerMs;
using core::kNsPerS;
using drivers::platform::now_ns;

constexpr const char* kAbout =
    "A live simulated world for fbpfd: a Crazyflie over CRTP/UDP, NatNet motion capture and a "
    "sim:// camera, in real time (docs/sim.md)";
constexpr const char* kSimConfig = "config/sim.toml";
// truth.csv and the flown path: one row every 10 ms (100 Hz).
constexpr std::int64_t kRecordPeriodNs = 10 * kNsPerMs;

struct SimCli {
  std::string arena;
  std::string calibration = "config/calibration/sim_fisheye_120.yaml";
  std::uint16_t crtp_port = world::kDefaultCrtpPort;
  std::uint16_t natnet_port = nn::kDefaultCommandPort;
  std::uint16_t natnet_data_port = nn::kDefaultDataPort;
  std::string camera_socket = world::kDefaultCameraSocket;
  std::uint64_t seed = 1;
  bool exact_start = false;
  std::string out;
  std::string beside;
  std::string beside_mode = "fbpf";
  double duration_s = 0.0;
  int vehicles = 1;
  double vehicle_spacing_m = 0.3;
  double battery_mah = 0.0;
  double battery_charge = 1.0;
};

// Whether config/sim.toml names what this world serves; prints what differs.
void check_sim_config(const world::LiveWorld& w) {
  const auto path = resolve(kSimConfig);
  auto config = config::load_config(path);
  if (!config) {
    std::printf("(%s not read: %s)\n", path.c_str(), config.error().message.c_str());
    return;
  }
  nn::NatNetOptions served;
  const bool mocap_ok = static_cast<bool>(nn::apply_natnet_uri(w.mocap_uri(), served));
  const nn::NatNetOptions& m = config->mocap;
  std::vector<std::string> differ;
  if (config->radio.uri != w.radio_uri()) {
    differ.push_back("[radio] uri = \"" + w.radio_uri() + "\"");
  }
  const auto endpoints = [](const nn::NatNetOptions& n) {
    return std::tie(n.server_ip, n.command_port, n.local_ip, n.multicast_group, n.data_port,
                    n.unicast, n.body);
  };
  if (!mocap_ok || endpoints(m) != endpoints(served)) {
    differ.push_back("[mocap] uri = \"" + w.mocap_uri() + "\"");
  }
  if (m.up_axis != nn::UpAxis::kYUp) {
    differ.emplace_back("[mocap] up_axis = \"y\"");
  }
  if (config->camera.uri != w.camera_uri()) {
    differ.push_back("[camera] uri = \"" + w.camera_uri() + "\"");
  }
  if (differ.empty()) {
    std::printf("%s is this configuration: fbpfd --config %s\n", kSimConfig, path.c_str());
    return;
  }
  std::printf("%s differs from this world (other ports or paths); in a copy of it set:\n",
              kSimConfig);
  for (const std::string& line : differ) {
    std::printf("  %s\n", line.c_str());
  }
}

// One status line: where the vehicle is, what its firmware does, what flows. With several
// vehicles, one line each (named, never overwritten in place).
struct StatusLine {
  std::uint64_t setpoints = 0;
  std::uint64_t frames = 0;
  std::uint64_t mocap = 0;
  std::int64_t t_ns = 0;

  void print(const world::LiveWorld& w, int k, bool tty) {
    const world::LiveWorld::Truth t = w.truth(k);
    const world::LiveWorld::Stats s = w.stats(k);
    if (w.vehicles() > 1) {
      tty = false;
      std::printf("%s: ", w.body_name(k).c_str());
    }
    const std::uint64_t sp = t.link.rpyt + t.link.velocity_world + t.link.stop;
    const std::int64_t now = now_ns();
    const double dt_s = t_ns > 0 ? static_cast<double>(now - t_ns) / 1e9 : 0.0;
    const auto rate = [dt_s](std::uint64_t now_count, std::uint64_t before) {
      return dt_s > 0.0 ? static_cast<double>(now_count - before) / dt_s : 0.0;
    };
    std::printf(
        "%sx %.2f y %.2f z %.2f m yaw %.0f deg | %s%s | setpoints %.0f/s, external poses %llu | "
        "camera %.0f "
        "frames/s | mocap %.0f frames/s | clients: radio %s, camera %d, natnet %llu connects%s",
        tty ? "\r\033[K" : "", t.position_m.x(), t.position_m.y(), t.position_m.z(),
        t.yaw_rad * 180.0 / M_PI, core::sim::to_string(t.supervisor),
        t.motors_on ? ", motors on" : "", rate(sp, setpoints),
        static_cast<unsigned long long>(t.link.external_pose), rate(s.camera_frames_sent, frames),
        rate(s.natnet_frames_sent, mocap), s.crtp_peer_active ? "yes" : "no", s.camera_clients,
        static_cast<unsigned long long>(s.natnet_connects), tty ? "" : "\n");
    std::fflush(stdout);
    setpoints = sp;
    frames = s.camera_frames_sent;
    mocap = s.natnet_frames_sent;
    t_ns = now;
  }
};

std::string fixed(double v, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

// The name of vehicle k's output file "stem.ext": vehicle 0's as it is, the others' with their
// rigid body's name ("truth_cf2.csv").
std::filesystem::path vehicle_file(const SimCli& cli, const world::LiveWorld& w, int k,
                                   const std::string& stem, const std::string& ext) {
  return std::filesystem::path(cli.out) / (k == 0 ? stem + ext : stem + "_" + w.body_name(k) + ext);
}

// Vehicle k's top_view_live.png, and for vehicle 0 live_vs_lockstep.png beside the experiment's
// top view of `mode`.
int write_figures(const SimCli& cli, const world::LiveWorld& w, int k,
                  const std::vector<core::sim::Vec2>& path, double flown_s) {
  auto arena = world::load_arena(resolve(cli.arena));
  if (!arena) {
    std::cerr << "fbpf sim: " << arena.error().message << '\n';
    return 1;
  }
  auto floor = core::sim::FloorMap::build(arena->arena);
  if (!floor) {
    std::cerr << "fbpf sim: " << floor.error().message << '\n';
    return 1;
  }
  double path_m = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    path_m += (path[i] - path[i - 1]).norm();
  }
  const double to_goal_m = path.empty() ? 0.0 : (path.back() - arena->arena.goal_m).norm();
  const std::string who = w.vehicles() > 1 ? ", " + w.body_name(k) : "";
  const cv::Mat live = path_top_view(arena->arena, *floor, path,
                                     arena->arena.name + ": live (fbpf sim, real time" + who + ")",
                                     "path " + fixed(path_m, 2) + " m in " + fixed(flown_s, 1) +
                                         " s; ends " + fixed(to_goal_m, 2) + " m from the goal");
  const std::filesystem::path out(cli.out);
  const auto live_path = vehicle_file(cli, w, k, "top_view_live", ".png");
  if (!cv::imwrite(live_path.string(), live)) {
    std::cerr << "fbpf sim: " << live_path.string() << ": cannot write\n";
    return 1;
  }
  std::printf("figure: %s\n", live_path.c_str());
  if (cli.beside.empty() || k > 0) {
    return 0;
  }
  const auto lockstep_path =
      std::filesystem::path(cli.beside) / ("top_" + cli.beside_mode + ".png");
  const cv::Mat lockstep = cv::imread(lockstep_path.string(), cv::IMREAD_COLOR);
  if (lockstep.empty()) {
    std::cerr << "fbpf sim: " << lockstep_path.string()
              << ": cannot read (written by fbpf experiment --out " << cli.beside << ")\n";
    return 1;
  }
  const auto both_path = out / "live_vs_lockstep.png";
  if (!cv::imwrite(both_path.string(), side_by_side(live, lockstep))) {
    std::cerr << "fbpf sim: " << both_path.string() << ": cannot write\n";
    return 1;
  }
  std::printf("figure: %s\n", both_path.c_str());
  return 0;
}

// What is recorded of one vehicle while the world runs: truth.csv's rows and the flown path.
struct Recording {
  std::ofstream csv;
  std::vector<core::sim::Vec2> path;
  std::int64_t flown_ns = 0;
  StatusLine status;

  void record(const world::LiveWorld::Truth& t, std::int64_t start_ns) {
    csv << fixed(static_cast<double>(t.t_ns - start_ns) / 1e9, 3) << ','
        << fixed(t.position_m.x(), 4) << ',' << fixed(t.position_m.y(), 4) << ','
        << fixed(t.position_m.z(), 4) << ',' << fixed(t.yaw_rad, 4) << ',' << (t.motors_on ? 1 : 0)
        << '\n';
    if (t.position_m.z() > 0.0) {
      path.emplace_back(t.position_m.head<2>());  // the flight, not the time on the floor
      flown_ns += kRecordPeriodNs;
    }
  }
};

// The start-up lines: the arena, where each vehicle stands, the URIs for each fbpfd.
void print_world(const world::LiveWorld& w, const world::LiveWorldOptions& o) {
  const world::LiveWorld::Layout& layout = w.layout();
  const world::LiveWorld::Truth t0 = w.truth();
  std::printf(
      "fbpf sim: arena %s (%s), %.1f x %.1f m; the vehicle on the floor at (%.2f, %.2f), yaw %.1f "
      "deg; goal (%.2f, %.2f), flight height %.2f m\n",
      layout.arena_name.c_str(), o.arena.c_str(), layout.size_m.x(), layout.size_m.y(),
      t0.position_m.x(), t0.position_m.y(), t0.yaw_rad * 180.0 / M_PI, layout.goal_m.x(),
      layout.goal_m.y(), layout.flight_height_m);
  std::printf(
      "URIs for fbpfd's configuration:\n  [radio]  uri = \"%s\"\n  [mocap]  uri = \"%s\"\n"
      "           up_axis = \"y\"  (the rigid body is streamed Y-up, as Motive does)\n"
      "  [camera] uri = \"%s\"\n",
      w.radio_uri().c_str(), w.mocap_uri().c_str(), w.camera_uri().c_str());
  check_sim_config(w);
  for (int k = 1; k < w.vehicles(); ++k) {
    const world::LiveWorld::Truth t = w.truth(k);
    std::printf(
        "vehicle %s on the floor at (%.2f, %.2f), yaw %.1f deg; URIs for its fbpfd (a copy of "
        "%s with [daemon] socket its own):\n  [radio]  uri = \"%s\"\n  [mocap]  uri = \"%s\"\n"
        "  [camera] uri = \"%s\"\n",
        w.body_name(k).c_str(), t.position_m.x(), t.position_m.y(), t.yaw_rad * 180.0 / M_PI,
        kSimConfig, w.radio_uri(k).c_str(), w.mocap_uri(k).c_str(), w.camera_uri(k).c_str());
  }
  std::fflush(stdout);
}

int run(const SimCli& cli) {
  // Before any thread starts: the world's threads inherit the blocked signals.
  const common::StopSignals stop;
  world::LiveWorldOptions o;
  o.arena = resolve(cli.arena);
  o.calibration = resolve(cli.calibration);
  o.crtp_port = cli.crtp_port;
  o.natnet_command_port = cli.natnet_port;
  o.natnet_data_port = cli.natnet_data_port;
  o.camera_socket = cli.camera_socket;
  o.seed = cli.seed;
  o.perturb_start = !cli.exact_start;
  o.vehicles = cli.vehicles;
  o.vehicle_spacing_m = cli.vehicle_spacing_m;
  o.battery_capacity_mah = cli.battery_mah;
  o.battery_charge = cli.battery_charge;
  std::vector<Recording> recordings(static_cast<std::size_t>(cli.vehicles));
  if (!cli.out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(cli.out, ec);
    for (int k = 0; k < cli.vehicles; ++k) {
      // The names vehicle_file() gives, before the world (and its names) exist.
      const std::string name =
          k == 0 ? "truth.csv" : "truth_" + world::vehicle_body_name(o.rigid_body_name, k) + ".csv";
      Recording& r = recordings[static_cast<std::size_t>(k)];
      r.csv.open(std::filesystem::path(cli.out) / name);
      if (ec || !r.csv) {
        std::cerr << "fbpf sim: " << cli.out << ": cannot write " << name << "\n";
        return 1;
      }
      r.csv << "t_s,x,y,z,yaw,motors_on\n";
    }
  }
  auto started = world::LiveWorld::start(o);
  if (!started) {
    std::cerr << "fbpf sim: " << started.error().message << '\n';
    return 2;
  }
  world::LiveWorld& w = **started;
  print_world(w, o);

  const bool tty = isatty(STDOUT_FILENO) != 0 && w.vehicles() == 1;
  // truth.csv's time 0: the first physics step this command saw.
  const std::int64_t t0_ns = w.truth().t_ns;
  const std::int64_t start_ns = t0_ns > 0 ? t0_ns : now_ns();
  const std::int64_t end_ns =
      cli.duration_s > 0.0 ? start_ns + static_cast<std::int64_t>(cli.duration_s * 1e9) : 0;
  std::int64_t next_status_ns = start_ns;
  std::int64_t next_record_ns = start_ns;
  while (!stop.token().stop_requested() && (end_ns == 0 || now_ns() < end_ns)) {
    drivers::platform::sleep_until_ns(next_record_ns);
    next_record_ns += kRecordPeriodNs;
    for (int k = 0; k < w.vehicles(); ++k) {
      const world::LiveWorld::Truth t = w.truth(k);
      if (t.t_ns > 0 && !cli.out.empty()) {
        recordings[static_cast<std::size_t>(k)].record(t, start_ns);
      }
    }
    if (now_ns() >= next_status_ns) {
      for (int k = 0; k < w.vehicles(); ++k) {
        recordings[static_cast<std::size_t>(k)].status.print(w, k, tty);
      }
      next_status_ns += kNsPerS;
    }
  }
  if (tty) {
    std::printf("\n");
  }
  w.stop();
  for (int k = 0; k < w.vehicles(); ++k) {
    const world::LiveWorld::Stats s = w.stats(k);
    const core::sim::FirmwareCounts link = w.truth(k).link;
    spdlog::info(
        "fbpf sim: {}{} CRTP datagrams in ({} bad), {} out; firmware read {} RPYT, {} velocity, "
        "{} stop, {} external poses; {} NatNet frames; {} camera frames ({} client deliveries "
        "skipped); {} physics steps, {} overruns",
        w.vehicles() > 1 ? w.body_name(k) + ": " : "", s.crtp_datagrams_in, s.crtp_bad_datagrams,
        s.crtp_datagrams_out, link.rpyt, link.velocity_world, link.stop, link.external_pose,
        s.natnet_frames_sent, s.camera_frames_sent, s.camera_frames_skipped, s.physics_steps,
        s.physics_overruns);
  }
  if (cli.out.empty()) {
    return 0;
  }
  int result = 0;
  for (int k = 0; k < w.vehicles() && result == 0; ++k) {
    Recording& r = recordings[static_cast<std::size_t>(k)];
    r.csv.close();
    std::printf("truth: %s\n", vehicle_file(cli, w, k, "truth", ".csv").c_str());
    result = write_figures(cli, w, k, r.path, static_cast<double>(r.flown_ns) / 1e9);
  }
  return result;
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  CLI::App* sub = app.add_subcommand("sim", kAbout);
  auto cli = std::make_shared<SimCli>();
  sub->add_option("--arena", cli->arena, "Arena file (config/arenas/*.toml)")->required();
  sub->add_option("--calibration", cli->calibration,
                  "Camera calibration the world renders with (OpenCV YAML/XML); fbpfd's [vision] "
                  "calibration should be the same file")
      ->capture_default_str();
  sub->add_option("--crtp-port", cli->crtp_port,
                  "UDP port of the simulated Crazyflie on 127.0.0.1 (CrazySim's)")
      ->capture_default_str();
  sub->add_option("--natnet-port", cli->natnet_port, "NatNet command port (Motive's)")
      ->capture_default_str();
  sub->add_option("--natnet-data-port", cli->natnet_data_port,
                  "NatNet data port of the multicast frames (Motive's)")
      ->capture_default_str();
  sub->add_option("--camera-socket", cli->camera_socket, "UNIX socket of the sim:// camera")
      ->capture_default_str();
  sub->add_option("--vehicles", cli->vehicles,
                  "Vehicles in the world, one fbpfd each: vehicle k (from 0) on CRTP port "
                  "crtp-port + k, camera socket NAME-cfK+1.sock, rigid body cfK+1, in one NatNet "
                  "stream")
      ->capture_default_str()
      ->check(CLI::Range(1, world::kMaxVehicles));
  sub->add_option("--vehicle-spacing", cli->vehicle_spacing_m,
                  "Metres between the vehicles' starts, to the left of the start seen towards the "
                  "goal")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  sub->add_option("--battery-mah", cli->battery_mah,
                  "Capacity of each vehicle's simulated battery: it drains with the thrust "
                  "(pm.vbat falls, pm.state turns low_power below pm.lowVoltage). 0: off, the "
                  "battery sags under load but stays full")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  sub->add_option("--battery-charge", cli->battery_charge,
                  "With --battery-mah: the state of charge at start, 0 to 1")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--seed", cli->seed,
                  "Seed of the noise and of the start offset and yaw (as the experiment's trial 0)")
      ->capture_default_str();
  sub->add_flag("--exact-start", cli->exact_start,
                "Start exactly at the arena's start and yaw (no trial-0 offset)");
  sub->add_option("--out", cli->out,
                  "Write DIR/truth.csv (t_s,x,y,z,yaw,motors_on at 100 Hz) and, on exit, "
                  "DIR/top_view_live.png; the other vehicles' truth_cf2.csv, "
                  "top_view_live_cf2.png, ...");
  sub->add_option(
      "--beside", cli->beside,
      "With --out: also draw DIR2/top_<mode>.png of `fbpf experiment --out DIR2` beside "
      "the live flight, into live_vs_lockstep.png");
  sub->add_option("--beside-mode", cli->beside_mode, "The experiment's mode --beside shows")
      ->capture_default_str();
  sub->add_option("--duration", cli->duration_s, "Stop after S seconds (0: at SIGINT/SIGTERM)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  sub->fallthrough();  // -v after the subcommand too
  sub->callback([cli, &exit_code] {
    if (!cli->beside.empty() && cli->out.empty()) {
      std::cerr << "fbpf sim: --beside needs --out\n";
      exit_code = 2;
      return;
    }
    exit_code = run(*cli);
  });
}

}  // namespace fbpf::tool
