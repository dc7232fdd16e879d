// `fbpf natnet decode|listen|serve`: decode datagrams and captures, follow a live stream, and
// stand in for Motive on this machine.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/latency.hpp"
#include "core/rt/latest_cell.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/stop_signals.hpp"
#include "daemon/fbpf/commands.hpp"
#include "drivers/mocap/natnet/capture_file.hpp"
#include "drivers/mocap/natnet/natnet_client.hpp"
#include "drivers/mocap/natnet/natnet_receiver.hpp"
#include "drivers/mocap/natnet/natnet_server.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/read_file.hpp"
#include "drivers/platform/rt_thread.hpp"

namespace fbpf::tool {

namespace {

namespace proto = core::proto::natnet;
namespace nn = drivers::mocap::natnet;
using json = nlohmann::ordered_json;

json vec(const proto::Vec3& v) {
  return json::array({v.x, v.y, v.z});
}
json quat(const proto::Quat& q) {
  return json::array({q.x, q.y, q.z, q.w});
}

std::string group_string(const std::uint8_t g[4]) {
  return std::to_string(g[0]) + '.' + std::to_string(g[1]) + '.' + std::to_string(g[2]) + '.' +
         std::to_string(g[3]);
}

// Decoder state across the datagrams of one run: the version and clock learned from server
// info (or forced), and where to print.
class Decoder {
 public:
  Decoder(bool as_json, const proto::Version& forced) : json_(as_json), forced_(forced) {}

  // Decodes one datagram; prints it; returns false on a decode error.
  bool decode(std::span<const std::uint8_t> d, const std::string& where) {
    const auto header = proto::decode_header(d);
    if (!header) {
      return report_error(0xFFFF, proto::to_string(header.error()), where);
    }
    json out;
    out["type"] = proto::message_name(header->id);
    const auto fail = [&](const proto::DecodeError& e) {
      return report_error(header->id, proto::to_string(e), where);
    };
    switch (static_cast<proto::MessageId>(header->id)) {
      case proto::MessageId::kServerInfo: {
        proto::ServerInfo info;
        if (auto ok = proto::decode_server_info(d, info); !ok) {
          return fail(ok.error());
        }
        server_version_ = info.natnet_version;
        clock_hz_ = info.clock_frequency_hz;
        out["app"] = printable(info.app_name);
        out["app_version"] = proto::to_string(info.app_version);
        out["natnet_version"] = proto::to_string(info.natnet_version);
        if (info.connection_info_valid) {
          out["clock_hz"] = info.clock_frequency_hz;
          out["data_port"] = info.data_port;
          out["multicast"] = info.multicast;
          out["multicast_group"] = group_string(info.multicast_group);
        }
        break;
      }
      case proto::MessageId::kConnect:
      case proto::MessageId::kDiscovery: {
        proto::ConnectRequest request;
        if (auto ok = proto::decode_connect(d, request); !ok) {
          return fail(ok.error());
        }
        if (request.has_sender) {
          out["app"] = printable(request.app_name);
          out["app_version"] = proto::to_string(request.app_version);
          out["natnet_version"] = proto::to_string(request.natnet_version);
        }
        if (request.has_options) {
          out["subscribed_data_only"] = request.subscribed_data_only;
          out["requested_bitstream"] = proto::to_string(request.requested_bitstream);
        }
        break;
      }
      case proto::MessageId::kRequest: {
        std::string_view command;
        if (auto ok = proto::decode_request(d, command); !ok) {
          return fail(ok.error());
        }
        out["command"] = printable(command);
        break;
      }
      case proto::MessageId::kResponse: {
        proto::Response response;
        if (auto ok = proto::decode_response(d, response); !ok) {
          return fail(ok.error());
        }
        if (response.form == proto::Response::Form::kValue) {
          out["int"] = response.as_int();
          out["float"] = response.as_float();
        } else if (response.form == proto::Response::Form::kText) {
          out["text"] = printable(response.text);
        } else {
          out["bytes"] = response.raw.size();
        }
        break;
      }
      case proto::MessageId::kMessageString: {
        std::string_view text;
        if (auto ok = proto::decode_message_string(d, text); !ok) {
          return fail(ok.error());
        }
        out["text"] = printable(text);
        break;
      }
      case proto::MessageId::kEchoRequest: {
        std::uint64_t stamp = 0;
        if (auto ok = proto::decode_echo_request(d, stamp); !ok) {
          return fail(ok.error());
        }
        out["client_stamp"] = stamp;
        break;
      }
      case proto::MessageId::kEchoResponse: {
        proto::EchoResponse echo;
        if (auto ok = proto::decode_echo_response(d, echo); !ok) {
          return fail(ok.error());
        }
        out["client_stamp"] = echo.client_stamp;
        out["server_ticks"] = echo.server_ticks;
        break;
      }
      case proto::MessageId::kModelDef: {
        if (!version().known()) {
          return report_error(header->id,
                              "no NatNet version (no server info; use --natnet-version)", where);
        }
        if (auto ok = proto::decode_model_definitions(d, version(), models_); !ok) {
          return fail(ok.error());
        }
        out["rigid_bodies"] = json::array();
        for (const auto& body : models_.rigid_bodies) {
          out["rigid_bodies"].push_back({{"id", body.id},
                                         {"name", printable(body.name)},
                                         {"parent", body.parent_id},
                                         {"offset", vec(body.offset_m)},
                                         {"markers", body.marker_count}});
        }
        out["marker_sets"] = json::array();
        for (const auto& set : models_.marker_sets) {
          out["marker_sets"].push_back(printable(set.name));
        }
        out["descriptions"] = models_.descriptions_total;
        break;
      }
      case proto::MessageId::kFrameOfData: {
        if (!version().known()) {
          return report_error(header->id,
                              "no NatNet version (no server info; use --natnet-version)", where);
        }
        if (auto ok = proto::decode_frame(d, version(), frame_); !ok) {
          return fail(ok.error());
        }
        frame_json(out);
        break;
      }
      case proto::MessageId::kUnrecognizedRequest:
        out["bytes"] = header->payload_bytes;
        break;
      default:
        if (auto ok = proto::decode_empty(d, static_cast<proto::MessageId>(header->id)); !ok) {
          out["bytes"] = header->payload_bytes;
        }
        break;
    }
    print(out);
    return true;
  }

 private:
  [[nodiscard]] proto::Version version() const {
    return forced_.known() ? forced_ : server_version_;
  }

  // Wire strings may hold any byte: keep JSON valid UTF-8.
  static std::string printable(std::string_view text) {
    std::string out;
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      out += (u >= 0x20 && u < 0x7F) ? c : '?';
    }
    return out;
  }

  void frame_json(json& out) const {
    out["frame"] = frame_.frame_number;
    out["bodies"] = json::array();
    for (const auto& body : frame_.rigid_bodies) {
      out["bodies"].push_back({{"id", body.id},
                               {"pos", vec(body.position_m)},
                               {"quat", quat(body.orientation)},
                               {"valid", version().at_least(2, 6) ? body.tracking_valid() : true},
                               {"error", body.mean_error_m}});
    }
    out["timestamp"] = frame_.timestamp_s;
    const proto::FrameLatency latency = proto::frame_latency(frame_, clock_hz_);
    out["latency_ms"] = {
        {"system", latency.system_valid ? json(latency.system_s * 1e3) : json(nullptr)},
        {"software", latency.software_valid ? json(latency.software_s * 1e3) : json(nullptr)}};
    out["marker_sets"] = frame_.marker_sets_total;
    out["legacy_markers"] = frame_.legacy_markers_total;
    out["skeletons"] = frame_.skeletons_total;
    out["labeled_markers"] = frame_.labeled_markers_total;
    out["params"] = frame_.params;
    if (frame_.has_high_res_stamps) {
      out["stamps"] = {{"mid_exposure", frame_.mid_exposure_ticks},
                       {"data_received", frame_.data_received_ticks},
                       {"transmit", frame_.transmit_ticks}};
    }
  }

  void print(const json& out) const {
    if (json_) {
      std::cout << out.dump() << '\n';
    } else {
      std::cout << out.dump(2) << '\n';
    }
  }

  bool report_error(std::uint16_t id, const std::string& message, const std::string& where) {
    ++errors_;
    json out = {{"type", "error"},
                {"message", proto::message_name(id)},
                {"id", id},
                {"error", message},
                {"where", where}};
    if (json_) {
      std::cout << out.dump() << '\n';
    } else {
      spdlog::error("{}: {}: {}", where, proto::message_name(id), message);
    }
    return false;
  }

 public:
  [[nodiscard]] int errors() const { return errors_; }

 private:
  bool json_;
  proto::Version forced_;
  proto::Version server_version_;
  std::uint64_t clock_hz_ = 0;
  proto::FrameOfData frame_;
  proto::ModelDefinitions models_;
  int errors_ = 0;
};

bool is_capture(std::span<const std::uint8_t> head) {
  if (head.size() < 4) {
    return false;
  }
  const std::uint32_t magic =
      static_cast<std::uint32_t>(head[0]) | (static_cast<std::uint32_t>(head[1]) << 8) |
      (static_cast<std::uint32_t>(head[2]) << 16) | (static_cast<std::uint32_t>(head[3]) << 24);
  return magic == 0xA1B2C3D4U || magic == 0xD4C3B2A1U || magic == 0xA1B23C4DU ||
         magic == 0x4D3CB2A1U || magic == 0x0A0D0D0AU;
}

// `fbpf natnet decode` reads each file whole: one datagram, or a capture (then read by libpcap).
constexpr std::size_t kMaxDecodeFileBytes = std::size_t{256} << 20;

struct DecodeOptions {
  std::vector<std::string> files;
  bool json = false;
  std::string version;
  std::vector<int> ports = {1510, 1511};
};

int run_decode(const DecodeOptions& o) {
  proto::Version forced;
  if (!o.version.empty() && !proto::parse_version(o.version, forced)) {
    spdlog::error("--natnet-version: expected a.b[.c.d], got \"{}\"", o.version);
    return EXIT_FAILURE;
  }
  Decoder decoder(o.json, forced);
  const std::set<int> ports(o.ports.begin(), o.ports.end());
  int unreadable = 0;
  for (const std::string& path : o.files) {
    const auto file = drivers::platform::read_file(path, kMaxDecodeFileBytes);
    if (!file) {
      spdlog::error("{}", file.error().message);
      ++unreadable;
      continue;
    }
    const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(file->data()),
                                              file->size());
    if (!is_capture(bytes)) {
      (void)decoder.decode(bytes, path);
      continue;
    }
    std::uint64_t index = 0;
    auto stats = nn::read_udp_capture(path, [&](const nn::UdpDatagram& d) {
      ++index;
      if (ports.count(d.source_port) == 0 && ports.count(d.destination_port) == 0) {
        return;
      }
      (void)decoder.decode(d.payload, path + "#" + std::to_string(index));
    });
    if (!stats) {
      spdlog::error("{}", stats.error().message);
      ++unreadable;
      continue;
    }
    spdlog::info(
        "{}: {} packets, {} UDP datagrams ({} reassembled from {} fragments), {} skipped (not "
        "IPv4 UDP), {} malformed and {} incomplete fragmented datagrams",
        path, stats->packets, stats->udp, stats->reassembled, stats->fragments, stats->skipped,
        stats->malformed, stats->incomplete);
  }
  return unreadable + decoder.errors() == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

// Where `listen` connects without a URI or a configuration.
constexpr const char* kDefaultListenUri = "natnet://127.0.0.1?local=127.0.0.1";

struct ListenOptions {
  std::string uri;  // empty: the configuration's [mocap] uri, else kDefaultListenUri
  bool json = false;
  long count = 0;
  std::string version;
  std::string up_axis;  // empty: the configuration's, else y
  std::string config;   // [mocap], and [daemon.mocap]: the mocap thread's priority and CPU
};

// How often `listen` looks for a new pose and for the mocap thread's events.
constexpr std::int64_t kListenPollNs = core::kNsPerMs;

void log_event(void*, const nn::NatNetEvent& event) {
  switch (event.kind) {
    case nn::NatNetEvent::Kind::kMalformed:
      if (event.error.field != nullptr && *event.error.field != '\0') {
        spdlog::warn("natnet: malformed {}: {}", proto::message_name(event.message_id),
                     proto::to_string(event.error));
      } else {
        spdlog::warn("natnet: {} more malformed datagrams", event.count);
      }
      return;
    case nn::NatNetEvent::Kind::kTruncated:
      spdlog::warn("natnet: {} datagrams longer than the 64 KiB buffer", event.count);
      return;
    case nn::NatNetEvent::Kind::kModelDefinitions:
      spdlog::info("natnet: model definitions with {} rigid bodies; following id {}", event.count,
                   event.value);
      return;
    case nn::NatNetEvent::Kind::kServerInfo:
      spdlog::debug("natnet: another server info");
      return;
  }
}

int run_listen(const ListenOptions& o) {
  const common::StopSignals stop;
  // The configuration's [mocap] (its URI applied) first, then what the command line gives.
  nn::NatNetOptions options;
  config::DaemonConfig daemon;
  std::string uri = o.uri.empty() ? kDefaultListenUri : o.uri;
  if (!o.config.empty()) {
    auto loaded = config::load_config(o.config);
    if (!loaded) {
      spdlog::error("{}", loaded.error().message);
      return EXIT_FAILURE;
    }
    daemon = loaded->daemon;
    options = loaded->mocap;
    uri = o.uri;  // the configuration's URI is in `options` already
  }
  if (!uri.empty()) {
    if (auto ok = nn::apply_natnet_uri(uri, options); !ok) {
      spdlog::error("{}", ok.error().message);
      return EXIT_FAILURE;
    }
  }
  if (!o.version.empty() && !proto::parse_version(o.version, options.forced_version)) {
    spdlog::error("--natnet-version: expected a.b[.c.d], got \"{}\"", o.version);
    return EXIT_FAILURE;
  }
  if (!o.up_axis.empty()) {
    options.up_axis = o.up_axis == "z" ? nn::UpAxis::kZUp : nn::UpAxis::kYUp;
  }
  core::rt::LatestCell<drivers::mocap::MocapPose> cell;
  auto receiver = nn::NatNetReceiver::start(options, cell, {.thread = daemon.mocap});
  if (!receiver) {
    // The client names the configuration key; on this command line it is a flag.
    std::string message = receiver.error().message;
    if (receiver.error().field == "natnet_version") {
      if (const auto at = message.find("set natnet_version"); at != std::string::npos) {
        message.replace(at, std::string("set natnet_version").size(),
                        "give --natnet-version A.B (or [mocap] natnet_version in --config)");
      }
    }
    spdlog::error("{}", message);
    return EXIT_FAILURE;
  }
  drivers::platform::log_thread_report((*receiver)->report());
  const nn::NatNetSession& s = (*receiver)->client().session();
  spdlog::info("natnet: {} {} (NatNet {}, parsing as {}), {} on {}:{}, clock {} Hz",
               s.server_answered ? s.app_name : "no server info", proto::to_string(s.app_version),
               proto::to_string(s.server_version), proto::to_string(s.version),
               options.unicast ? "unicast" : "multicast",
               options.unicast ? options.server_ip : s.multicast_group, s.data_port,
               s.clock_frequency_hz);
  const nn::NatNetStats& stats = (*receiver)->client().stats();
  core::rt::LatestReader<drivers::mocap::MocapPose> reader(cell);
  long printed = 0;
  std::int64_t next_status_ns = drivers::platform::now_ns() + core::kNsPerS;
  std::uint64_t frames_at_status = 0;
  while (!stop.token().stop_requested() && (o.count <= 0 || printed < o.count)) {
    // The mocap thread receives; this one logs its events and prints the newest pose.
    drivers::platform::sleep_for_ns(kListenPollNs);
    for (nn::NatNetEvent event; (*receiver)->pop_event(event);) {
      log_event(nullptr, event);
    }
    drivers::mocap::MocapPose pose;
    if (reader.read(pose).status == core::rt::ReadStatus::kFresh) {
      ++printed;
      if (o.json) {
        json out = {{"type", "pose"},
                    {"frame", pose.frame_number},
                    {"id", pose.body_id},
                    {"pos", {pose.p_world_m[0], pose.p_world_m[1], pose.p_world_m[2]}},
                    {"quat",
                     {pose.q_world_body[0], pose.q_world_body[1], pose.q_world_body[2],
                      pose.q_world_body[3]}},
                    {"valid", pose.tracking_valid},
                    {"error", pose.mean_error_m},
                    {"t_receive_ns", pose.t_receive_ns}};
        out["latency_ms"] = {
            {"system", pose.has_system_latency
                           ? json(static_cast<double>(pose.system_latency_s) * 1e3)
                           : json(nullptr)},
            {"software", pose.has_software_latency
                             ? json(static_cast<double>(pose.software_latency_s) * 1e3)
                             : json(nullptr)}};
        if (pose.has_mid_exposure) {
          out["t_mid_exposure_ns"] = pose.t_mid_exposure_ns;
          out["latency_ms"]["total"] =
              static_cast<double>(pose.t_receive_ns - pose.t_mid_exposure_ns) * 1e-6;
        }
        std::cout << out.dump() << std::endl;
      }
    }
    const std::int64_t now = drivers::platform::now_ns();
    if (!o.json && now >= next_status_ns) {
      const std::uint64_t frames = stats.frames.load(std::memory_order_relaxed);
      std::printf(
          "frame %d id %d pos %.3f %.3f %.3f valid %d | %llu Hz, drops %llu, malformed %llu, "
          "system latency %.2f ms\n",
          pose.frame_number, pose.body_id, pose.p_world_m[0], pose.p_world_m[1], pose.p_world_m[2],
          pose.tracking_valid ? 1 : 0, static_cast<unsigned long long>(frames - frames_at_status),
          static_cast<unsigned long long>(stats.drops.load(std::memory_order_relaxed)),
          static_cast<unsigned long long>(stats.malformed.load(std::memory_order_relaxed)),
          pose.has_system_latency ? static_cast<double>(pose.system_latency_s) * 1e3
                                  : std::nan(""));
      std::fflush(stdout);
      frames_at_status = frames;
      next_status_ns = now + core::kNsPerS;
    }
  }
  (*receiver)->stop();
  if ((*receiver)->events_dropped() > 0) {
    spdlog::warn("natnet: {} events of the mocap thread lost (ring full)",
                 (*receiver)->events_dropped());
  }
  spdlog::info(
      "natnet: {} frames, {} published, {} drops, {} malformed, {} echo samples",
      stats.frames.load(std::memory_order_relaxed), stats.published.load(std::memory_order_relaxed),
      stats.drops.load(std::memory_order_relaxed), stats.malformed.load(std::memory_order_relaxed),
      stats.echo_samples.load(std::memory_order_relaxed));
  return EXIT_SUCCESS;
}

struct ServeOptions {
  nn::NatNetServerOptions server;
  nn::ServeFramesOptions frames;
  std::string version = "4.2";
  std::string body = "Crazyflie";
  int body_id = 1;
  bool unicast = false;
};

int run_serve(ServeOptions o) {
  const common::StopSignals stop;
  if (!proto::parse_version(o.version, o.server.version) || !o.server.version.at_least(2, 0)) {
    spdlog::error("--natnet-version: expected a version from 2.0, got \"{}\"", o.version);
    return EXIT_FAILURE;
  }
  if (!(o.frames.rate_hz > 0.0 && o.frames.rate_hz <= 1000.0)) {
    spdlog::error("--rate-hz: expected (0, 1000], got {}", o.frames.rate_hz);
    return EXIT_FAILURE;
  }
  o.server.multicast = !o.unicast;
  auto server = nn::NatNetServer::open(o.server);
  if (!server) {
    spdlog::error("{}", server.error().message);
    return EXIT_FAILURE;
  }
  proto::ModelDefinitions models;
  proto::RigidBodyDescription description;
  description.name = o.body;
  description.id = o.body_id;
  models.rigid_bodies.push_back(description);
  models.order.push_back(proto::DescriptionRef{proto::DescriptionType::kRigidBody, 0});
  if (auto ok = (*server)->set_models(models); !ok) {
    spdlog::error("{}", ok.error().message);
    return EXIT_FAILURE;
  }
  spdlog::info(
      "natnet serve: NatNet {}, commands on {}:{}, frames {} at {} Hz, body \"{}\" id {}",
      proto::to_string(o.server.version), o.server.bind_ip, (*server)->command_endpoint().port,
      o.unicast ? std::string("by unicast to connected clients")
                : "to " + o.server.multicast_group + ":" + std::to_string(o.server.data_port) +
                      " via " + o.server.multicast_interface,
      o.frames.rate_hz, o.body, o.body_id);
  // A circle of 1 m radius at 1 m height, in Motive's Y-up frame, yawing with its heading.
  const auto circle = [&](std::int32_t, double t_s, proto::FrameOfData& frame) {
    proto::RigidBody body;
    body.id = o.body_id;
    body.position_m = proto::Vec3{static_cast<float>(std::cos(0.5 * t_s)), 1.0F,
                                  static_cast<float>(-std::sin(0.5 * t_s))};
    body.orientation = proto::Quat{0.0F, static_cast<float>(std::sin(0.25 * t_s)), 0.0F,
                                   static_cast<float>(std::cos(0.25 * t_s))};
    body.mean_error_m = 0.0003F;
    body.params = proto::kRigidBodyTrackingValid;
    frame.rigid_bodies.push_back(body);
  };
  if (auto ok = nn::serve_frames(**server, o.frames, circle, stop.token()); !ok) {
    spdlog::error("{}", ok.error().message);
    return EXIT_FAILURE;
  }
  const nn::NatNetServerStats& s = (*server)->stats();
  spdlog::info("natnet serve: {} frames; {} connects, {} model requests, {} keep-alives, {} echoes",
               s.frames_sent, s.connects, s.model_requests, s.keepalives, s.echoes);
  return EXIT_SUCCESS;
}

}  // namespace

void add_natnet_command(CLI::App& app, int& exit_code) {
  CLI::App* natnet = app.add_subcommand("natnet", "NatNet (OptiTrack Motive) tools");
  natnet->require_subcommand(1);

  auto decode = std::make_shared<DecodeOptions>();
  CLI::App* d = natnet->add_subcommand(
      "decode", "Decode NatNet datagrams: files of one datagram each, or pcap/pcapng captures");
  d->add_option("files", decode->files, "Datagram files or captures")->required();
  d->add_flag("--json", decode->json, "One JSON object per line");
  d->add_option("--natnet-version", decode->version,
                "Bitstream version for frames and model definitions (a.b[.c.d]); default: from "
                "the server info in the input");
  d->add_option("--ports", decode->ports, "UDP ports of NatNet in captures")->capture_default_str();
  d->callback([decode, &exit_code] { exit_code = run_decode(*decode); });

  auto listen = std::make_shared<ListenOptions>();
  CLI::App* l = natnet->add_subcommand("listen", "Follow a live NatNet stream");
  l->add_option("uri", listen->uri,
                "natnet://SERVER?local=IP&multicast=GROUP&unicast=0|1&body=NAME-OR-ID (SERVER an "
                "IPv4 address or a host name; the query percent-decoded, body=Rigid%20Body); "
                "default: --config's [mocap] uri, else " +
                    std::string(kDefaultListenUri));
  l->add_flag("--json", listen->json, "Print every pose as a JSON line");
  l->add_option("--count", listen->count, "Stop after N poses (0: until interrupted)");
  l->add_option("--natnet-version", listen->version, "Force the bitstream version (a.b)");
  l->add_option("--config", listen->config,
                "Configuration file: its [mocap] table (the URI, timings, axis, version) and "
                "[daemon.mocap] (the mocap thread's priority and CPU); the flags override it")
      ->check(CLI::ExistingFile);
  l->add_option("--up-axis", listen->up_axis,
                "Motive's up axis: y or z (default: --config's [mocap] up_axis, else y)")
      ->check(CLI::IsMember({"y", "z"}));
  l->callback([listen, &exit_code] { exit_code = run_listen(*listen); });

  auto serve = std::make_shared<ServeOptions>();
  CLI::App* s = natnet->add_subcommand("serve", "Act as a NatNet server sending a moving body");
  s->add_option("--bind", serve->server.bind_ip, "Command socket address")->capture_default_str();
  s->add_option("--command-port", serve->server.command_port, "Command port")
      ->capture_default_str();
  s->add_option("--multicast", serve->server.multicast_group, "Multicast group")
      ->capture_default_str();
  s->add_option("--interface", serve->server.multicast_interface,
                "Address of the interface multicast leaves by")
      ->capture_default_str();
  s->add_option("--data-port", serve->server.data_port, "Data port")->capture_default_str();
  s->add_flag("--unicast", serve->unicast, "Send frames to connected clients instead");
  s->add_option("--natnet-version", serve->version, "Bitstream version to speak")
      ->capture_default_str();
  s->add_option("--rate-hz", serve->frames.rate_hz, "Frame rate")->capture_default_str();
  s->add_option("--count", serve->frames.count, "Frames to send (0: until interrupted)");
  s->add_option("--body", serve->body, "Rigid body name")->capture_default_str();
  s->add_option("--body-id", serve->body_id, "Rigid body Streaming ID")->capture_default_str();
  s->callback([serve, &exit_code] { exit_code = run_serve(*serve); });
}

}  // namespace fbpf::tool
