// fbpf — offline and bench-side tools (docs/design.md §3).
#include <cstdlib>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "daemon/common/cli_reference.hpp"
#include "daemon/common/guarded_main.hpp"
#include "daemon/fbpf/commands.hpp"

namespace {

int run(int argc, char** argv) {
  // Logs go to stderr: stdout carries the tools' results (JSON, tables).
  spdlog::set_default_logger(spdlog::stderr_color_mt("fbpf"));
  CLI::App app{
      "fbpf: offline and bench-side tools of the Feature Based Potential Field flight stack"};
  app.set_version_flag("--version", "fbpf " + std::string(fbpf::common::kVersion));
  app.require_subcommand(1);
  int verbosity = 0;
  app.add_flag("-v,--verbose", verbosity, "More log output (-v debug, -vv trace)");
  int exit_code = EXIT_SUCCESS;
  fbpf::tool::add_field_command(app, exit_code);
  fbpf::tool::add_natnet_command(app, exit_code);
  fbpf::tool::add_radio_command(app, exit_code);
  fbpf::tool::add_camera_command(app, exit_code);
  fbpf::tool::add_track_command(app, exit_code);
  fbpf::tool::add_experiment_command(app, exit_code);
  fbpf::tool::add_sim_command(app, exit_code);
  fbpf::tool::add_log_command(app, exit_code);
  app.parse_complete_callback([&] {
    spdlog::set_level(verbosity >= 2   ? spdlog::level::trace
                      : verbosity == 1 ? spdlog::level::debug
                                       : spdlog::level::info);
  });
  if (fbpf::common::print_reference_if_asked(argc, argv, app, "fbpf", "fbpfd(1), fbpfctl(1)")) {
    return EXIT_SUCCESS;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::common::guarded_main("fbpf", EXIT_FAILURE, [&] { return run(argc, argv); });
}
