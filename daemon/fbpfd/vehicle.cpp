// fbpfd's view of the vehicle's own telemetry (daemon/fbpfd/daemon_state.hpp; docs/daemon.md,
// "The vehicle's telemetry"; docs/crtp.md §8), on the log thread. On connect, before the radio
// worker owns the link (the log and param client is thread-bound to the link's thread and
// blocks; the worker's thread is RT): reset the firmware's log blocks, read the log and param
// TOCs (cached by CRC), write the parameters the configuration asks for (each confirmed by the
// firmware's echo) and start one log block of the battery, the supervisor and the onboard
// estimate. Afterwards the worker's downlink ring (the log thread is its one consumer) carries
// the block's packets, decoded here into DaemonCore::vehicle_cell. Nothing here stops the
// daemon: failures are recorded in vehicle_setup (status) and logged; a variable or parameter
// the firmware lacks is a warning.
#include <cmath>
#include <cstdlib>
#include <numbers>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/radio/toc_cache.hpp"

namespace fbpf::daemon {

namespace {

namespace radio = drivers::radio;
namespace crtp = core::proto::crtp;

constexpr std::uint8_t kBlockId = 0;  // the daemon's one block (reset on connect frees every id)

// The TOC cache: the configured directory, else systemd's CacheDirectory= ($CACHE_DIRECTORY,
// the first of a colon-separated list), else the user's cache directory.
std::optional<std::filesystem::path> cache_dir(const config::Config& c) {
  if (!c.radio.toc_cache_dir.empty()) {
    return std::filesystem::path(c.radio.toc_cache_dir);
  }
  if (const char* dir = std::getenv("CACHE_DIRECTORY"); dir != nullptr && dir[0] == '/') {
    const std::string_view all(dir);
    return std::filesystem::path(all.substr(0, all.find(':'))) / "toc";
  }
  return radio::TocCache::default_dir();
}

// One parameter write: confirmed (params_set), absent (a warning) or failed (an error).
void set_param(radio::Link& link, const crtp::Toc& toc, const char* name, double value,
               VehicleSetup& out) {
  const auto param = radio::find_param(toc, name);
  if (!param) {
    out.warnings.push_back(std::string("the firmware has no parameter ") + name);
    return;
  }
  const auto written = radio::write_param(link, *param, value);
  if (!written) {
    out.errors.push_back(written.error().message);
    return;
  }
  out.params_set.push_back(fmt::format("{}={}", name, value));
}

void set_params(const config::Config& c, radio::Link& link, const crtp::Toc& toc,
                VehicleSetup& out) {
  const radio::RadioConfig& r = c.radio;
  if (r.estimator >= 0) {
    set_param(link, toc, "stabilizer.estimator", static_cast<double>(r.estimator), out);
  }
  if (r.ext_pos_std_dev_m > 0.0) {
    set_param(link, toc, "locSrv.extPosStdDev", r.ext_pos_std_dev_m, out);
  }
  if (r.ext_quat_std_dev_rad > 0.0) {
    set_param(link, toc, "locSrv.extQuatStdDev", r.ext_quat_std_dev_rad, out);
  }
}

// The block's variables the firmware has, each one's place recorded in `log`.
std::vector<std::string> block_variables(const crtp::Toc& toc, VehicleLog& log, VehicleSetup& out) {
  struct Wanted {
    const char* name;
    int* index;
  };
  const Wanted wanted[] = {{"pm.vbat", &log.vbat},
                           {"pm.state", &log.pm_state},
                           {"supervisor.info", &log.supervisor},
                           {"stateEstimate.x", &log.x},
                           {"stateEstimate.y", &log.y},
                           {"stateEstimate.z", &log.z},
                           {"stateEstimate.yaw", &log.yaw}};
  std::vector<std::string> names;
  for (const Wanted& w : wanted) {
    *w.index = -1;
    if (toc.find(w.name) == nullptr) {
      out.warnings.push_back(std::string("the firmware has no log variable ") + w.name);
      continue;
    }
    *w.index = static_cast<int>(names.size());
    names.emplace_back(w.name);
  }
  return names;
}

// The log block: created and started, or an error.
Expected<void> start_block(const config::Config& c, radio::Link& link, const crtp::Toc& toc,
                           VehicleLog& log, VehicleSetup& out) {
  const std::vector<std::string> names = block_variables(toc, log, out);
  if (names.empty()) {
    return make_error("none of the log variables fbpfd reads is in the firmware's TOC");
  }
  auto block = radio::make_log_block(toc, kBlockId, names);
  if (!block) {
    return Unexpected(block.error());
  }
  if (auto ok = radio::create_log_block(link, *block); !ok) {
    return ok;
  }
  if (auto ok = radio::start_log_block(link, kBlockId, static_cast<int>(c.radio.log_period_ms));
      !ok) {
    return ok;
  }
  out.variables = names;
  log.block = std::move(*block);
  log.running = true;
  log.clock.reset();
  return {};
}

void report(const std::string& uri, const VehicleSetup& s) {
  for (const std::string& w : s.warnings) {
    spdlog::warn("vehicle {}: {}", uri, w);
  }
  for (const std::string& e : s.errors) {
    spdlog::error("vehicle: {} (flying on without it)", e);  // each error names the URI
  }
  if (s.state == "off") {
    spdlog::info("vehicle {}: telemetry off ([radio] telemetry)", uri);
    return;
  }
  if (s.state == "failed") {
    spdlog::error("vehicle {}: no telemetry: no battery failsafe, no onboard estimate", uri);
    return;
  }
  spdlog::info("vehicle {}: log TOC {} ({}), param TOC {} ({}); logging {}; set {}", uri, s.log_toc,
               s.log_toc_cached ? "cached" : "downloaded", s.param_toc,
               s.param_toc_cached ? "cached" : "downloaded",
               s.variables.empty() ? "nothing" : fmt::format("{}", fmt::join(s.variables, ", ")),
               s.params_set.empty() ? "nothing" : fmt::format("{}", fmt::join(s.params_set, ", ")));
}

}  // namespace

Expected<void> setup_vehicle(DaemonCore& d, radio::Link& link) {
  VehicleSetup s;
  VehicleLog& log = d.vehicle_log;
  log.running = false;
  if (!d.config.radio.telemetry) {
    s.state = "off";
  } else {
    // First a short question: a Crazyflie that is off, out of range or not started yet (a
    // simulator) answers nothing, and the log thread must not wait the whole setup out for it.
    radio::LogParamOptions probe;
    probe.request.timeout_ns = kVehicleProbeNs;
    if (auto reset = radio::reset_log(link, probe); !reset) {
      const std::string why =
          d.radio_uri + ": the Crazyflie does not answer (" + reset.error().message + ")";
      s.state = "waiting";
      s.errors.push_back(why);
      const std::scoped_lock lock(d.devices_mutex);
      d.vehicle_setup = std::move(s);
      return make_error(why);
    }
    const auto dir = cache_dir(d.config);
    std::optional<radio::TocCache> cache;
    if (dir) {
      cache.emplace(*dir);
      s.cache_dir = dir->string();
    }
    const radio::TocCache* cache_ptr = cache ? &*cache : nullptr;
    // (The reset also frees the blocks another host, or an earlier run, left behind: they would
    // take ids and bandwidth.)
    auto log_toc = radio::fetch_toc(link, crtp::Port::kLog, cache_ptr);
    if (!log_toc) {
      s.errors.push_back(d.radio_uri + ": " + log_toc.error().message);
    } else {
      s.log_toc = log_toc->toc.size();
      s.log_toc_cached = log_toc->from_cache;
      if (auto ok = start_block(d.config, link, log_toc->toc, log, s); !ok) {
        s.errors.push_back(d.radio_uri + ": log block: " + ok.error().message);
      }
    }
    auto param_toc = radio::fetch_toc(link, crtp::Port::kParam, cache_ptr);
    if (!param_toc) {
      s.errors.push_back(d.radio_uri + ": " + param_toc.error().message);
    } else {
      s.param_toc = param_toc->toc.size();
      s.param_toc_cached = param_toc->from_cache;
      set_params(d.config, link, param_toc->toc, s);
    }
    s.state = !s.errors.empty()    ? (log.running ? "partial" : "failed")
              : s.warnings.empty() ? "ok"
                                   : "partial";
  }
  report(d.radio_uri, s);
  const std::scoped_lock lock(d.devices_mutex);
  d.vehicle_setup = std::move(s);
  return {};
}

void read_vehicle_downlink(DaemonCore& d, std::int64_t now_ns) {
  radio::RadioWorker* worker = d.radio_ptr.load(std::memory_order_acquire);
  if (worker == nullptr) {
    return;
  }
  VehicleLog& log = d.vehicle_log;
  crtp::Packet p;
  bool fresh = false;
  VehicleTelemetry& t = log.last;
  while (worker->pop_downlink(p)) {
    fresh = true;
    if (!log.running || !p.is(crtp::Port::kLog, crtp::kLogDataChannel)) {
      ++t.other_packets;
      continue;
    }
    const auto data = crtp::decode_log_data(p);
    if (!data || data->block != log.block.id) {
      ++t.other_packets;
      continue;
    }
    double values[crtp::kLogMaxValueBytes];
    if (!crtp::decode_log_values(*data, log.block.types, values)) {
      ++t.bad_packets;  // a block of the right id but not of our variables: counted
      continue;
    }
    ++t.packets;
    const auto at = [&values](int i) { return values[i]; };
    t.t_ns = now_ns;
    t.vehicle_ms = log.clock.unwrap(data->timestamp_ms);
    t.battery = log.vbat >= 0 && log.pm_state >= 0;
    if (t.battery) {
      t.vbat_v = at(log.vbat);
      t.pm_state = static_cast<std::int8_t>(at(log.pm_state));
    }
    t.supervisor = log.supervisor >= 0;
    if (t.supervisor) {
      t.supervisor_info = static_cast<std::uint16_t>(at(log.supervisor));
    }
    t.estimate = log.x >= 0 && log.y >= 0 && log.z >= 0 && log.yaw >= 0;
    if (t.estimate) {
      t.estimate_m[0] = at(log.x);
      t.estimate_m[1] = at(log.y);
      t.estimate_m[2] = at(log.z);
      t.estimate_yaw_rad = at(log.yaw) * std::numbers::pi / 180.0;  // the firmware logs degrees
    }
  }
  if (fresh) {
    d.vehicle_cell.publish(log.last);
  }
}

nlohmann::json vehicle_status(const DaemonCore& d) {
  VehicleSetup s;
  {
    const std::scoped_lock lock(d.devices_mutex);
    s = d.vehicle_setup;
  }
  nlohmann::json o = {{"state", s.state},
                      {"log_toc", s.log_toc},
                      {"log_toc_cached", s.log_toc_cached},
                      {"param_toc", s.param_toc},
                      {"param_toc_cached", s.param_toc_cached},
                      {"cache_dir", s.cache_dir},
                      {"variables", s.variables},
                      {"params_set", s.params_set},
                      {"warnings", s.warnings},
                      {"errors", s.errors}};
  VehicleTelemetry t;
  if (d.vehicle_cell.read(t) != 0) {
    o["packets"] = t.packets;
    o["bad_packets"] = t.bad_packets;
    o["other_packets"] = t.other_packets;
    o["vehicle_ms"] = t.vehicle_ms;
    if (t.supervisor) {
      o["supervisor_info"] = t.supervisor_info;
    }
  }
  return o;
}

}  // namespace fbpf::daemon
