// `fbpf radio scan|ping|version|setpoint|log|param`: bench checks of the link to a Crazyflie (a
// real one through a Crazyradio, or a simulated one over UDP), its log variables streamed and its
// parameters listed, read and written (docs/crtp.md §8). Results on stdout, logs on stderr.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/param.hpp"
#include "core/proto/crtp/service.hpp"
#include "daemon/common/cli_parse.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/stop_signals.hpp"
#include "daemon/fbpf/commands.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/rt_thread.hpp"
#include "drivers/radio/crazyradio.hpp"
#include "drivers/radio/link_tools.hpp"
#include "drivers/radio/log_param_client.hpp"
#include "drivers/radio/open_link.hpp"
#include "drivers/radio/radio_config.hpp"
#include "drivers/radio/radio_worker.hpp"
#include "drivers/radio/udp_link.hpp"

namespace fbpf::tool {

namespace {

namespace crtp = core::proto::crtp;
namespace radio = drivers::radio;

using core::kNsPerMs;
constexpr std::uint16_t kUdpScanFirstPort = 19850;
constexpr int kUdpScanPorts = 10;
constexpr int kUdpScanTimeoutMs = 100;
// The zero-thrust packets that unlock the RPYT commander, streamed for this long first, and
// longer until one was delivered (at most kUnlockMaxS: then the tool gives up before any thrust).
constexpr double kUnlockS = 0.1;
constexpr double kUnlockMaxS = 2.0;

struct CommonOptions {
  std::string uri;
  std::string config;
};

// [radio], and into `daemon` (when given) [daemon] for the radio thread's priority and CPU.
Expected<radio::RadioConfig> radio_config(const CommonOptions& o,
                                          config::DaemonConfig* daemon = nullptr) {
  radio::RadioConfig c;
  if (!o.config.empty()) {
    auto loaded = config::load_config(o.config);
    if (!loaded) {
      return Unexpected(loaded.error());
    }
    c = loaded->radio;
    if (daemon != nullptr) {
      *daemon = loaded->daemon;
    }
  }
  if (!o.uri.empty()) {
    c.uri = o.uri;
  }
  return c;
}

// How drivers/radio/crazyradio.cpp's errors begin when the dongle the URI names is absent ("no
// Crazyradio (1915:7777) found", "no Crazyradio number 1 (1 found)", "... with serial ...").
constexpr std::string_view kNoCrazyradio = "no Crazyradio";

// Without the dongle a command's finding is that there is none: said on stdout as well (as
// `scan` says it), as text or, with --json, as one object.
void print_no_dongle(const std::string& error, bool json) {
  if (!error.starts_with(kNoCrazyradio)) {
    return;
  }
  if (json) {
    std::printf("%s\n", nlohmann::json{{"device", nullptr}, {"error", error}}.dump().c_str());
  } else {
    std::printf("%s\n", error.c_str());
  }
}

// The link the options name, and in `config` the [radio] settings it was opened with (and in
// `daemon`, when given, the [daemon] thread settings); null
// (after logging why) when the configuration or the link cannot be opened.
std::unique_ptr<radio::Link> open_from(const CommonOptions& o, bool json,
                                       radio::RadioConfig& config,
                                       config::DaemonConfig* daemon = nullptr) {
  auto c = radio_config(o, daemon);
  if (!c) {
    spdlog::error("{}", c.error().message);
    return nullptr;
  }
  config = *c;
  auto link = radio::open_link(c->uri, radio::link_options(*c), drivers::platform::now_ns());
  if (!link) {
    print_no_dongle(link.error().message, json);
    spdlog::error("{}", link.error().message);
    return nullptr;
  }
  return std::move(*link);
}

std::unique_ptr<radio::Link> open_from(const CommonOptions& o, bool json) {
  radio::RadioConfig config;
  return open_from(o, json, config);
}

// Console text that came while waiting for a reply, at debug level.
radio::RequestOptions request_options(int timeout_ms) {
  return {.timeout_ns = std::int64_t{timeout_ms} * kNsPerMs, .on_other = [](const crtp::Packet& p) {
            if (p.is(crtp::Port::kConsole, 0)) {
              spdlog::debug("console: {}", std::string(*crtp::decode_console(p)));
            }
          }};
}

using json = nlohmann::ordered_json;

// The link's counters as print_counters() words them: over UDP no acks, so no rate or quality.
json counters_json(const radio::LinkCounters& c) {
  if (!c.has_acks) {
    return {{"kind", "udp"},
            {"acks", false},
            {"sent", c.sent},
            {"received", c.downlink_packets},
            {"errors", c.io_errors + c.bad_responses}};
  }
  return {{"kind", "radio"},
          {"acks", true},
          {"sent", c.sent},
          {"acked", c.acked},
          {"no_ack", c.no_ack},
          {"timeouts", c.timeouts},
          {"errors", c.io_errors + c.bad_responses},
          {"ack_rate", c.ack_rate},
          {"link_quality_pct", c.link_quality_pct},
          {"safelink", c.safelink}};
}

void print_json(const json& j) {
  std::printf("%s\n", j.dump().c_str());
  std::fflush(stdout);
}

void print_counters(const radio::LinkCounters& c) {
  if (!c.has_acks) {
    // CRTP over UDP: nothing is acked, so there is no ack rate or quality to report; the echo
    // replies (ping) are the measure of delivery.
    std::printf(
        "link: udp sent=%llu received=%llu errors=%llu (UDP has no acks: delivery is measured by "
        "replies)\n",
        static_cast<unsigned long long>(c.sent),
        static_cast<unsigned long long>(c.downlink_packets),
        static_cast<unsigned long long>(c.io_errors + c.bad_responses));
    return;
  }
  std::printf(
      "link: sent=%llu acked=%llu no_ack=%llu timeouts=%llu errors=%llu ack_rate=%.3f "
      "link_quality_pct=%.1f safelink=%s\n",
      static_cast<unsigned long long>(c.sent), static_cast<unsigned long long>(c.acked),
      static_cast<unsigned long long>(c.no_ack), static_cast<unsigned long long>(c.timeouts),
      static_cast<unsigned long long>(c.io_errors + c.bad_responses),
      static_cast<double>(c.ack_rate), static_cast<double>(c.link_quality_pct),
      c.safelink ? "on" : "off");
}

// ---- scan

struct ScanOptions {
  std::string rate = "2M";
  std::string address = "E7E7E7E7E7";
  std::string udp_host = "127.0.0.1";
  bool no_radio = false;
  bool no_udp = false;
  bool json = false;
};

int run_scan(const ScanOptions& o) {
  int found = 0;
  if (!o.no_radio) {
    auto address = radio::parse_link_uri("radio://0/0/2M/" + o.address);
    if (!address) {
      spdlog::error("--address: {}", address.error().message);
      return 2;
    }
    radio::ChannelScanOptions scan{.rates = {},
                                   .address = std::get<radio::RadioUri>(*address).address};
    for (auto [name, rate] :
         {std::pair{"250K", radio::Datarate::k250K}, std::pair{"1M", radio::Datarate::k1M},
          std::pair{"2M", radio::Datarate::k2M}}) {
      if (o.rate == "all" || o.rate == name) {
        scan.rates.push_back(rate);
      }
    }
    auto usb = radio::UsbContext::create();
    if (!usb) {
      spdlog::error("{}", usb.error().message);
      return 1;
    }
    auto dongles = radio::scan_radios(**usb, scan);
    if (!dongles) {
      spdlog::error("{}", dongles.error().message);
      return 1;
    }
    if (dongles->empty() && !o.json) {
      std::printf("no Crazyradio (1915:7777) found\n");
    }
    for (const radio::DongleScan& s : *dongles) {
      const radio::DongleInfo& d = s.info;
      char firmware[16];
      std::snprintf(firmware, sizeof firmware, "%d.%02d", d.version.major, d.version.minor);
      if (o.json) {
        print_json({{"type", "dongle"},
                    {"index", d.index},
                    {"kind", radio::to_string(d.version.kind)},
                    {"serial", d.serial},
                    {"firmware", firmware},
                    {"bcd_device", d.bcd_device},
                    {"inline", d.version.inline_mode},
                    {"error", d.open_error.empty() ? json(nullptr) : json(d.open_error)}});
      } else {
        std::printf("dongle %d: %s serial=%s firmware=%s bcdDevice=0x%04x inline=%s%s%s\n", d.index,
                    radio::to_string(d.version.kind), d.serial.c_str(), firmware, d.bcd_device,
                    d.version.inline_mode ? "yes" : "no",
                    d.open_error.empty() ? "" : " error=", d.open_error.c_str());
      }
      if (!s.open_error.empty()) {
        spdlog::warn("dongle {}: {}", d.index, s.open_error);
      }
      for (const radio::RadioUri& uri : s.found) {
        char text[64];
        std::snprintf(text, sizeof text, "radio://%d/%d/%s/%s", d.index, uri.channel,
                      radio::to_string(uri.datarate), o.address.c_str());
        if (o.json) {
          print_json({{"type", "crazyflie"}, {"uri", text}, {"dongle", d.index}});
        } else {
          std::printf("%s\n", text);
        }
        ++found;
      }
    }
  }
  if (!o.no_udp) {
    for (std::uint16_t port :
         radio::scan_udp(o.udp_host, kUdpScanFirstPort, kUdpScanPorts, kUdpScanTimeoutMs)) {
      const std::string uri = "udp://" + o.udp_host + ":" + std::to_string(port);
      if (o.json) {
        print_json({{"type", "crazyflie"}, {"uri", uri}, {"dongle", nullptr}});
      } else {
        std::printf("%s\n", uri.c_str());
      }
      ++found;
    }
  }
  if (!o.json) {
    std::printf("%d Crazyflie link(s) found\n", found);
  }
  return 0;
}

// ---- ping

struct PingOptions {
  CommonOptions common;
  int count = 10;
  int timeout_ms = 1000;
  bool json = false;
};

int run_ping(const PingOptions& o) {
  const auto link = open_from(o.common, o.json);
  if (!link) {
    return 1;
  }
  std::vector<double> rtts_ms;
  for (int id = 0; id < o.count; ++id) {
    const auto rtt_ns = radio::echo_round_trip(*link, static_cast<std::uint32_t>(id),
                                               request_options(o.timeout_ms));
    const double rtt_ms =
        rtt_ns ? static_cast<double>(*rtt_ns) / static_cast<double>(kNsPerMs) : 0.0;
    if (rtt_ns) {
      rtts_ms.push_back(rtt_ms);
    }
    if (o.json) {
      print_json({{"type", "echo"}, {"id", id}, {"rtt_ms", rtt_ns ? json(rtt_ms) : json(nullptr)}});
    } else if (rtt_ns) {
      std::printf("echo id=%d rtt_ms=%.3f\n", id, rtt_ms);
    } else {
      std::printf("echo id=%d timeout\n", id);
    }
  }
  const std::size_t received = rtts_ms.size();
  double sum = 0.0;
  for (double r : rtts_ms) {
    sum += r;
  }
  if (o.json) {
    json out = {{"type", "ping"},
                {"sent", o.count},
                {"received", received},
                {"loss_pct", 100.0 * (o.count - static_cast<double>(received)) / o.count},
                {"rtt_ms", nullptr}};
    if (received > 0) {
      out["rtt_ms"] = {{"min", *std::min_element(rtts_ms.begin(), rtts_ms.end())},
                       {"avg", sum / static_cast<double>(received)},
                       {"max", *std::max_element(rtts_ms.begin(), rtts_ms.end())}};
    }
    out["link"] = counters_json(link->counters());
    print_json(out);
    return received == static_cast<std::size_t>(o.count) ? 0 : 1;
  }
  std::printf("ping: sent=%d received=%zu loss_pct=%.1f", o.count, received,
              o.count == 0 ? 0.0 : 100.0 * (o.count - static_cast<double>(received)) / o.count);
  if (received > 0) {
    std::printf(" rtt_ms_min=%.3f rtt_ms_avg=%.3f rtt_ms_max=%.3f",
                *std::min_element(rtts_ms.begin(), rtts_ms.end()),
                sum / static_cast<double>(received),
                *std::max_element(rtts_ms.begin(), rtts_ms.end()));
  }
  std::printf("\n");
  print_counters(link->counters());
  return received == static_cast<std::size_t>(o.count) ? 0 : 1;
}

// ---- version

struct VersionOptions {
  CommonOptions common;
  int timeout_ms = 1000;
  bool json = false;
};

int run_version(const VersionOptions& o) {
  const auto link = open_from(o.common, o.json);
  if (!link) {
    return 1;
  }
  const radio::CrazyflieIdentity id = radio::probe_protocol(*link, request_options(o.timeout_ms));
  if (!id.crazyflie_banner) {
    spdlog::warn("no \"Bitcraze Crazyflie\" answer on the link source channel");
  }
  if (!id.protocol_version) {
    spdlog::error("no protocol version reply within {} ms", o.timeout_ms);
    if (o.json) {
      print_json({{"type", "version"},
                  {"protocol_version", nullptr},
                  {"link", counters_json(link->counters())}});
    } else {
      print_counters(link->counters());
    }
    return 1;
  }
  if (o.json) {
    print_json({{"type", "version"},
                {"protocol_version", *id.protocol_version},
                {"firmware", id.firmware ? json(*id.firmware) : json(nullptr)},
                {"device_type", id.device_type ? json(*id.device_type) : json(nullptr)},
                {"banner", id.crazyflie_banner},
                {"link", counters_json(link->counters())}});
    return 0;
  }
  std::printf("protocol_version=%d\n", *id.protocol_version);
  std::printf("firmware=%s\n", id.firmware.value_or("unknown").c_str());
  std::printf("device_type=%s\n", id.device_type.value_or("unknown").c_str());
  print_counters(link->counters());
  return 0;
}

// ---- setpoint

struct SetpointOptions {
  CommonOptions common;
  float roll_deg = 0.0F;
  float pitch_deg = 0.0F;
  float yaw_rate_dps = 0.0F;
  int thrust = 0;
  double rate_hz = 100.0;
  double duration_s = 1.0;
  bool json = false;
};

int run_setpoint(const SetpointOptions& o) {
  // Ctrl-C ends the streaming early, never the stop at its end (before the radio thread starts,
  // so that it inherits the blocked signals).
  const common::StopSignals stop;
  const std::stop_token interrupted = stop.token();
  config::DaemonConfig daemon;
  radio::RadioConfig config;
  auto link = open_from(o.common, o.json, config, &daemon);
  if (!link) {
    return 1;
  }
  radio::WorkerOptions worker_options = radio::worker_options(config);
  worker_options.thread = daemon.radio;
  radio::RadioWorker worker(std::move(link), worker_options);
  const auto started = worker.start();
  if (!started) {
    spdlog::error("{}", started.error().message);
    return 1;
  }
  drivers::platform::log_thread_report(*started);
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / o.rate_hz));
  const crtp::Packet unlock = crtp::encode_legacy_setpoint({.thrust = 0});
  const crtp::Packet command =
      crtp::encode_legacy_setpoint({.roll_right_down_deg = o.roll_deg,
                                    .pitch_nose_down_deg = o.pitch_deg,
                                    .yaw_rate_cw_dps = o.yaw_rate_dps,
                                    .thrust = static_cast<std::uint16_t>(o.thrust)});
  const auto unlock_ticks = static_cast<long>(std::ceil(kUnlockS * o.rate_hz));
  const auto max_unlock_ticks = static_cast<long>(std::ceil(kUnlockMaxS * o.rate_hz));
  const auto ticks = static_cast<long>(std::llround(o.duration_s * o.rate_hz));
  std::int64_t next_ns = drivers::platform::now_ns();
  long published = 0;
  long unlock_sent = 0;
  for (; !interrupted.stop_requested() && published < max_unlock_ticks &&
         (published < unlock_ticks || unlock_sent == 0);
       ++published) {
    worker.publish_setpoint(unlock, next_ns);
    next_ns += period_ns;
    drivers::platform::sleep_until_ns(next_ns);
    unlock_sent = static_cast<long>(worker.status().setpoints_sent);
  }
  if (unlock_sent == 0 && !interrupted.stop_requested()) {
    spdlog::error("no unlock setpoint was delivered in {} s: not sending thrust", kUnlockMaxS);
  }
  for (long tick = 0; !interrupted.stop_requested() && unlock_sent > 0 && tick < ticks;
       ++tick, ++published) {
    worker.publish_setpoint(command, next_ns);
    next_ns += period_ns;
    drivers::platform::sleep_until_ns(next_ns);
  }
  if (interrupted.stop_requested()) {
    spdlog::info("interrupted: sending the stop");
  }
  // End with an explicit stop rather than going silent (docs/crtp.md §3.6), interrupted or not.
  worker.publish_setpoint(crtp::encode_stop_setpoint(), drivers::platform::now_ns());
  (void)worker.enqueue(crtp::encode_notify_setpoints_stop());
  drivers::platform::sleep_until_ns(drivers::platform::now_ns() + 20 * period_ns);
  worker.stop();
  const radio::LinkStatus s = worker.status();
  if (o.json) {
    print_json({{"type", "setpoint"},
                {"interrupted", interrupted.stop_requested()},
                {"published", published + 1},
                {"sent", s.setpoints_sent},
                {"overwritten", s.setpoints_overwritten},
                {"superseded", s.setpoints_superseded},
                {"dropped", s.setpoints_dropped},
                {"link", counters_json(s.counters)}});
    return unlock_sent > 0 && s.setpoints_sent > 0 ? 0 : 1;
  }
  std::printf("setpoints: published=%ld sent=%llu overwritten=%llu superseded=%llu dropped=%llu\n",
              published + 1, static_cast<unsigned long long>(s.setpoints_sent),
              static_cast<unsigned long long>(s.setpoints_overwritten),
              static_cast<unsigned long long>(s.setpoints_superseded),
              static_cast<unsigned long long>(s.setpoints_dropped));
  print_counters(s.counters);
  return unlock_sent > 0 && s.setpoints_sent > 0 ? 0 : 1;
}

constexpr const char* kUriHelp =
    "radio://DONGLE/CHANNEL/RATE/ADDRESS[?safelink=0|1&autoping=0|1] (DONGLE an index, * or a "
    "serial; docs/crtp.md §9) or udp://HOST:PORT; left off: --config's [radio] uri";

// The link is named on the command line or by --config: false (after saying so) when neither.
bool names_a_link(const CommonOptions& o) {
  if (o.uri.empty() && o.config.empty()) {
    spdlog::error("no link: give a URI, or --config FILE whose [radio] uri names it");
    return false;
  }
  return true;
}

// The positionals of a command that takes an optional URI before others ("[URI] NAME VALUE"):
// the first, when it is a URI (it holds "://"), goes to `o.uri`.
std::vector<std::string> take_uri(std::vector<std::string> args, CommonOptions& o) {
  if (!args.empty() && args.front().find("://") != std::string::npos) {
    o.uri = args.front();
    args.erase(args.begin());
  }
  return args;
}

void add_config(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("--config", o.config, "Configuration file; its [radio] table sets the radio")
      ->check(CLI::ExistingFile);
}

void add_common(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("URI", o.uri, kUriHelp);
  add_config(cmd, o);
}

// ---- log and param

// The tool's log block id: high, so that it stays clear of the blocks a daemon or cfclient
// numbers from 0.
constexpr std::uint8_t kToolLogBlock = 200;
// How long one wait for downlink lasts while streaming (a radio link polls this often).
constexpr std::int64_t kStreamWaitNs = 2 * kNsPerMs;

struct TocOptions {
  CommonOptions common;
  int timeout_ms = 1000;
  std::string cache_dir;  // empty: $XDG_CACHE_HOME/fbpf/toc
  bool no_cache = false;
};

radio::LogParamOptions log_param_options(const TocOptions& o) {
  radio::LogParamOptions options;
  options.request = request_options(o.timeout_ms);
  options.request.resend_period_ns = 50 * kNsPerMs;
  return options;
}

std::optional<radio::TocCache> toc_cache(const TocOptions& o) {
  if (o.no_cache) {
    return std::nullopt;
  }
  if (!o.cache_dir.empty()) {
    return radio::TocCache(o.cache_dir);
  }
  if (auto dir = radio::TocCache::default_dir()) {
    return radio::TocCache(*dir);
  }
  return std::nullopt;
}

// The TOC of `port`, from the cache when its CRC is there; logs where it came from.
std::optional<crtp::Toc> load_toc(radio::Link& link, crtp::Port port, const TocOptions& o) {
  const std::optional<radio::TocCache> cache = toc_cache(o);
  auto fetched = radio::fetch_toc(link, port, cache ? &*cache : nullptr, log_param_options(o));
  if (!fetched) {
    spdlog::error("{}", fetched.error().message);
    return std::nullopt;
  }
  spdlog::info("{} TOC: {} entries, CRC {:08X}, {}", port == crtp::Port::kLog ? "log" : "param",
               fetched->toc.size(), fetched->toc.crc(),
               fetched->from_cache ? "from the cache" : "downloaded");
  return std::move(fetched->toc);
}

// The link the options name and the TOC of `port` on it; nothing (after logging why) when
// either fails.
struct LinkWithToc {
  std::unique_ptr<radio::Link> link;
  crtp::Toc toc;
};
std::optional<LinkWithToc> open_with_toc(const TocOptions& o, crtp::Port port, bool as_json) {
  LinkWithToc out{open_from(o.common, as_json), {}};
  if (!out.link) {
    return std::nullopt;
  }
  auto toc = load_toc(*out.link, port, o);
  if (!toc) {
    return std::nullopt;
  }
  out.toc = std::move(*toc);
  return out;
}

std::string format_value(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

// A JSON string of a TOC name (printable ASCII without quotes or backslashes: as it is).
std::string json_name(const std::string& name) {
  return "\"" + name + "\"";
}

struct LogOptions {
  TocOptions toc;
  std::vector<std::string> variables;
  int period_ms = 100;
  long count = 0;  // packets; 0: until Ctrl-C or --duration
  double duration_s = 0.0;
  bool json = false;
};

// The next downlink packet within about `wait_ns` (a radio link is polled with a null packet).
bool next_downlink(radio::Link& link, crtp::Packet& out, std::int64_t wait_ns) {
  if (!link.needs_polling()) {
    return link.receive(out, wait_ns);
  }
  const radio::Exchange e = link.exchange(crtp::null_packet(), drivers::platform::now_ns());
  if (e.has_downlink) {
    out = e.downlink;
    return true;
  }
  drivers::platform::sleep_for_ns(wait_ns / 2);
  return false;
}

int run_log(const LogOptions& o) {
  const common::StopSignals signals;
  auto connected = open_with_toc(o.toc, crtp::Port::kLog, o.json);
  if (!connected) {
    return 1;
  }
  radio::Link* const link = connected->link.get();
  auto block = radio::make_log_block(connected->toc, kToolLogBlock, o.variables);
  if (!block) {
    spdlog::error("{}", block.error().message);
    return 1;
  }
  const radio::LogParamOptions options = log_param_options(o.toc);
  // A block left by an earlier run that ended without its delete: delete it first (ENOENT when
  // there is none, which is the usual case).
  (void)radio::delete_log_block(*link, kToolLogBlock, options);
  for (const auto& step : {radio::create_log_block(*link, *block, options),
                           radio::start_log_block(*link, kToolLogBlock, o.period_ms, options)}) {
    if (!step) {
      spdlog::error("{}", step.error().message);
      return 1;
    }
  }
  crtp::LogTimestampUnwrapper unwrap;
  std::vector<double> values(block->types.size());
  const std::int64_t end_ns = o.duration_s > 0.0 ? drivers::platform::now_ns() +
                                                       static_cast<std::int64_t>(o.duration_s * 1e9)
                                                 : std::numeric_limits<std::int64_t>::max();
  long printed = 0;
  long bad = 0;
  while (!signals.token().stop_requested() && (o.count == 0 || printed < o.count) &&
         drivers::platform::now_ns() < end_ns) {
    crtp::Packet p;
    if (!next_downlink(*link, p, kStreamWaitNs)) {
      continue;
    }
    const auto data = crtp::decode_log_data(p);
    if (!data || data->block != kToolLogBlock) {
      continue;
    }
    if (!crtp::decode_log_values(*data, block->types, values)) {
      ++bad;
      continue;
    }
    const std::int64_t t_ms = unwrap.unwrap(data->timestamp_ms);
    std::string line =
        o.json ? "{\"t_ms\":" + std::to_string(t_ms) : "t_ms=" + std::to_string(t_ms);
    for (std::size_t i = 0; i < values.size(); ++i) {
      line += o.json ? "," + json_name(block->names[i]) + ":" + format_value(values[i])
                     : " " + block->names[i] + "=" + format_value(values[i]);
    }
    std::printf("%s%s\n", line.c_str(), o.json ? "}" : "");
    std::fflush(stdout);
    ++printed;
  }
  for (const auto& step : {radio::stop_log_block(*link, kToolLogBlock, options),
                           radio::delete_log_block(*link, kToolLogBlock, options)}) {
    if (!step) {
      spdlog::warn("{}", step.error().message);
    }
  }
  if (bad > 0) {
    spdlog::warn("{} log packets of another length than the block's", bad);
  }
  return printed > 0 ? 0 : 1;
}

struct ParamOptions {
  TocOptions toc;
  std::vector<std::string> args;  // the positionals: [URI] then the action's
  std::string action;             // list, get, set
  bool json = false;
  std::string name;
  std::string value;
};

int run_param(const ParamOptions& o) {
  auto connected = open_with_toc(o.toc, crtp::Port::kParam, o.json);
  if (!connected) {
    return 1;
  }
  radio::Link* const link = connected->link.get();
  const crtp::Toc* const toc = &connected->toc;
  if (o.action == "list") {
    for (const crtp::TocEntry& e : toc->entries()) {
      const auto type = crtp::decode_param_type(e.type);
      const char* type_name = type ? crtp::to_string(type->type) : "unknown";
      if (o.json) {
        print_json(
            {{"name", e.full_name()}, {"type", type_name}, {"read_only", type && type->read_only}});
      } else {
        std::printf("%s %s%s\n", e.full_name().c_str(), type_name,
                    type && type->read_only ? " ro" : "");
      }
    }
    return 0;
  }
  const auto param = radio::find_param(*toc, o.name);
  if (!param) {
    spdlog::error("{}", param.error().message);
    return 1;
  }
  const radio::LogParamOptions options = log_param_options(o.toc);
  Expected<crtp::ParamValue> result = make_error("no action");
  if (o.action == "get") {
    result = radio::read_param(*link, *param, options);
  } else {
    char* end = nullptr;
    const double v = std::strtod(o.value.c_str(), &end);
    if (o.value.empty() || end == nullptr || *end != '\0') {
      spdlog::error("set {}: '{}' is not a number", o.name, o.value);
      return 1;
    }
    result = radio::write_param(*link, *param, v, options);
  }
  if (!result) {
    spdlog::error("{}", result.error().message);
    return 1;
  }
  if (o.json) {
    print_json({{"name", o.name}, {"value", crtp::param_value_as_double(*result)}});
    return 0;
  }
  std::printf("%s=%s\n", o.name.c_str(),
              format_value(crtp::param_value_as_double(*result)).c_str());
  return 0;
}

void add_toc_options(CLI::App* cmd, TocOptions& o) {
  add_config(cmd, o.common);
  cmd->add_option("--timeout-ms", o.timeout_ms, "Wait per request, resent meanwhile (default 1000)")
      ->check(CLI::Range(1, 60000));
  cmd->add_option("--cache-dir", o.cache_dir,
                  "TOC cache directory (default $XDG_CACHE_HOME/fbpf/toc)");
  cmd->add_flag("--no-cache", o.no_cache, "Download the TOC even when the cache has it");
}

void add_log_param_commands(CLI::App* radio_cmd, int& exit_code) {
  auto log = std::make_shared<LogOptions>();
  CLI::App* l = radio_cmd->add_subcommand(
      "log", "Stream log variables (group.name, at most 26 bytes in all) until Ctrl-C");
  add_toc_options(l, log->toc);
  l->add_option("VARIABLE", log->variables,
                "[URI] then log variables, e.g. pm.vbat stateEstimate.z (URI: " +
                    std::string(kUriHelp) + ")")
      ->required();
  l->add_option("--period-ms", log->period_ms, "Period, 10-2550 ms in steps of 10 (default 100)")
      ->check(CLI::Range(10, 2550));
  l->add_option("--count", log->count, "Stop after N packets (default: never)")
      ->check(CLI::Range(0L, 1'000'000'000L));
  l->add_option("--duration", log->duration_s, "Stop after S seconds (default: never)")
      ->check(CLI::Range(0.0, 86400.0));
  l->add_flag("--json", log->json, "One JSON object per packet");
  l->callback([log, &exit_code] {
    log->variables = take_uri(log->variables, log->toc.common);
    if (!names_a_link(log->toc.common) || log->variables.empty()) {
      if (log->variables.empty()) {
        spdlog::error("no log variable given");
      }
      exit_code = common::kExitUsage;
      return;
    }
    exit_code = run_log(*log);
  });

  auto param = std::make_shared<ParamOptions>();
  CLI::App* p =
      radio_cmd->add_subcommand("param", "List, read or write the Crazyflie's parameters");
  p->require_subcommand(1);
  // Each action a subcommand with the TOC options and its positionals after an optional URI:
  // list none, get a parameter's name, set a name and a value.
  const auto action = [&](const char* name, const char* help, std::size_t names,
                          const char* positional_help) {
    CLI::App* sub = p->add_subcommand(name, help);
    add_toc_options(sub, param->toc);
    sub->add_option("ARGS", param->args, positional_help);
    sub->add_flag("--json", param->json,
                  "One JSON object per line: per parameter (list), the value (get, set)");
    sub->callback([param, &exit_code, name, names] {
      param->action = name;
      const std::vector<std::string> rest = take_uri(param->args, param->toc.common);
      if (!names_a_link(param->toc.common) || rest.size() != names) {
        if (rest.size() != names) {
          spdlog::error("expected {} after the URI, got {} argument(s)",
                        names == 0   ? "nothing"
                        : names == 1 ? "a parameter's name"
                                     : "a parameter's name and a value",
                        rest.size());
        }
        exit_code = common::kExitUsage;
        return;
      }
      param->name = names > 0 ? rest[0] : "";
      param->value = names > 1 ? rest[1] : "";
      exit_code = run_param(*param);
    });
    return sub;
  };
  action("list", "Every parameter: name, type, ro when read-only", 0, "[URI]");
  action("get", "Read one parameter", 1, "[URI] NAME (group.name)");
  action("set", "Write one parameter; its echo is checked", 2,
         "[URI] NAME VALUE (group.name, a number)");
}

}  // namespace

void add_radio_command(CLI::App& app, int& exit_code) {
  CLI::App* radio_cmd = app.add_subcommand(
      "radio",
      "Bench checks of the Crazyflie link (propellers off!): scan, ping, version, setpoint; "
      "log variables and parameters");
  radio_cmd->require_subcommand(1);

  auto scan = std::make_shared<ScanOptions>();
  CLI::App* s = radio_cmd->add_subcommand(
      "scan",
      "List Crazyradios, then Crazyflies answering on channels 0-125 and UDP ports 19850-19859");
  s->add_option("--rate", scan->rate, "Data rate to scan: 250K, 1M, 2M or all (default 2M)")
      ->check(CLI::IsMember({"250K", "1M", "2M", "all"}));
  s->add_option("--address", scan->address, "Radio address, 10 hex digits (default E7E7E7E7E7)");
  s->add_option("--udp-host", scan->udp_host, "Host for the UDP scan (default 127.0.0.1)");
  s->add_flag("--no-udp", scan->no_udp, "Skip the UDP scan");
  s->add_flag("--no-radio", scan->no_radio, "Skip the Crazyradio scan");
  s->add_flag("--json", scan->json,
              "One JSON object per line: each dongle (type dongle), each Crazyflie (type "
              "crazyflie, its URI)");
  s->callback([scan, &exit_code] { exit_code = run_scan(*scan); });

  auto ping = std::make_shared<PingOptions>();
  CLI::App* p = radio_cmd->add_subcommand(
      "ping",
      "Echo round trips on link port 15:0: times; on a radio also ack rate and link quality");
  add_common(p, ping->common);
  p->add_option("--count", ping->count, "Number of echoes (default 10)")
      ->check(CLI::Range(1, 100000));
  p->add_option("--timeout-ms", ping->timeout_ms, "Wait per echo (default 1000)")
      ->check(CLI::Range(1, 60000));
  p->add_flag("--json", ping->json, "One JSON object per echo, then the summary (type ping)");
  p->callback([ping, &exit_code] {
    exit_code = names_a_link(ping->common) ? run_ping(*ping) : common::kExitUsage;
  });

  auto version = std::make_shared<VersionOptions>();
  CLI::App* v =
      radio_cmd->add_subcommand("version", "CRTP protocol version and firmware of the Crazyflie");
  add_common(v, version->common);
  v->add_option("--timeout-ms", version->timeout_ms, "Wait per reply (default 1000)")
      ->check(CLI::Range(1, 60000));
  v->add_flag("--json", version->json, "One JSON object");
  v->callback([version, &exit_code] {
    exit_code = names_a_link(version->common) ? run_version(*version) : common::kExitUsage;
  });

  auto setpoint = std::make_shared<SetpointOptions>();
  CLI::App* sp = radio_cmd->add_subcommand(
      "setpoint",
      "Stream legacy roll/pitch/yaw-rate/thrust setpoints: first the thrust-zero unlock, last a "
      "stop (Ctrl-C ends the stream early, still with the stop). cflib's signs: +roll right side "
      "down, +pitch nose down, +yawrate clockwise.");
  add_common(sp, setpoint->common);
  sp->add_option("--roll", setpoint->roll_deg, "Roll, degrees")->check(CLI::Range(-90.0, 90.0));
  sp->add_option("--pitch", setpoint->pitch_deg, "Pitch, degrees")->check(CLI::Range(-90.0, 90.0));
  sp->add_option("--yawrate", setpoint->yaw_rate_dps, "Yaw rate, degrees/s")
      ->check(CLI::Range(-720.0, 720.0));
  sp->add_option("--thrust", setpoint->thrust, "Raw thrust 0-65535 (the firmware caps at 60000)")
      ->check(CLI::Range(0, 65535))
      ->required();
  sp->add_option("--rate", setpoint->rate_hz, "Setpoints per second (default 100)")
      ->check(CLI::Range(1.0, 1000.0));
  sp->add_option("--duration", setpoint->duration_s, "Seconds of streaming (default 1)")
      ->check(CLI::Range(0.0, 600.0));
  sp->add_flag("--json", setpoint->json, "The counts as one JSON object");
  sp->callback([setpoint, &exit_code] {
    exit_code = names_a_link(setpoint->common) ? run_setpoint(*setpoint) : common::kExitUsage;
  });

  add_log_param_commands(radio_cmd, exit_code);
}

}  // namespace fbpf::tool
