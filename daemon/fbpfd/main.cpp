// fbpfd — the flight-control daemon (daemon/fbpfd/daemon.hpp; docs/design.md §1).
//   fbpfd [--config FILE] [--check-config] [--socket PATH] [--profile DIR] [-v]
// Exit codes: 0 stopped cleanly (or the configuration is valid), 1 a start-up failure (the socket
// cannot be bound, a thread cannot be created), 2 the configuration is invalid (the message names
// the file, the line and the key).
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "daemon/common/cli_parse.hpp"
#include "daemon/common/cli_reference.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/guarded_main.hpp"
#include "daemon/common/stop_signals.hpp"
#include "daemon/fbpfd/daemon.hpp"
#include "daemon/fbpfd/journal_sink.hpp"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitBadConfig = 2;
constexpr const char* kDefaultConfig = "/etc/fbpf/fbpf.toml";

int run(int argc, char** argv) {
  CLI::App app{
      "fbpfd: flies a Crazyflie through feature-rich regions with the Feature Based Potential "
      "Field (camera, motion capture, radio), commanded over a UNIX socket with fbpfctl.\n"
      "Devices that are not there yet (dongle, Motive, camera) are waited for. SIGTERM or "
      "SIGINT lands first when airborne; a second one stops the motors at once.",
      "fbpfd"};
  std::string config_path = kDefaultConfig;
  bool check_only = false;
  std::string socket;
  int verbosity = 0;
  app.add_option("-c,--config", config_path,
                 "Configuration file (TOML; config/fbpf.toml documents every key)")
      ->capture_default_str();
  app.add_flag("--check-config", check_only,
               "Validate the whole configuration (keys, ranges, URIs, the camera model) without "
               "opening a device, then exit 0 (valid) or 2 (invalid)");
  app.add_option("--socket", socket, "Command socket path (overrides [daemon] socket)");
  std::string profile_dir;
  app.add_option("--profile", profile_dir,
                 "Profile the latencies of the whole run into DIR (created if missing): per-stage "
                 "table latency.json, distributions latency.png, Perfetto trace trace.json, "
                 "written when fbpfd stops (docs/profiling.md)");
  app.add_flag("-v,--verbose", verbosity, "More log output (-vv: trace)");
  app.set_version_flag("--version", std::string("fbpfd ") + FBPF_VERSION);
  if (fbpf::common::print_reference_if_asked(argc, argv, app, "fbpfd", "fbpfctl(1), fbpf(1)")) {
    return 0;
  }
  if (const auto done = fbpf::common::parse_command_line(app, argc, argv, "fbpfd")) {
    return *done;  // help or version (0), an option error (2, as a bad configuration)
  }

  // Under systemd straight to the journal with structured fields, else readable lines.
  fbpf::daemon::set_up_logging(verbosity >= 2   ? spdlog::level::trace
                               : verbosity == 1 ? spdlog::level::debug
                                                : spdlog::level::info);
  auto config = fbpf::config::load_config(config_path);
  if (!config) {
    std::cerr << "fbpfd: " << config.error().message << '\n';
    return kExitBadConfig;
  }
  if (!socket.empty()) {
    config->daemon.socket = socket;
  }
  if (check_only) {
    if (auto ok = fbpf::daemon::check_config(*config); !ok) {
      std::cerr << "fbpfd: " << config_path << ": " << ok.error().message << '\n';
      return kExitBadConfig;
    }
    std::cout << "fbpfd: " << config_path << ": configuration valid\n";
    return EXIT_SUCCESS;
  }

  // Before any thread starts, so that every thread inherits the blocked SIGINT and SIGTERM.
  fbpf::common::StopSignals signals;
  auto daemon = fbpf::daemon::Daemon::create(
      {.config = std::move(*config),
       .config_path = std::filesystem::path(config_path),
       .profile_dir =
           profile_dir.empty() ? std::filesystem::path() : std::filesystem::absolute(profile_dir)});
  if (!daemon) {
    std::cerr << "fbpfd: " << daemon.error().message << '\n';
    return daemon.error().field.empty() ? kExitFailure : kExitBadConfig;
  }
  if (auto started = (*daemon)->start(); !started) {
    std::cerr << "fbpfd: " << started.error().message << '\n';
    return kExitFailure;
  }
  const int status = (*daemon)->run(signals.token(), signals.urgent_token());
  daemon->reset();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::common::guarded_main("fbpfd", kExitFailure, [&] { return run(argc, argv); });
}
