// The subcommands of the `fbpf` tool. Each add_*_command() registers its subcommand on `app`
// and sets `exit_code` when the subcommand runs. Thread context: main thread.
#pragma once

#include <CLI/CLI.hpp>

namespace fbpf::tool {

void add_field_command(CLI::App& app, int& exit_code);
void add_natnet_command(CLI::App& app, int& exit_code);
void add_radio_command(CLI::App& app, int& exit_code);
void add_camera_command(CLI::App& app, int& exit_code);
void add_track_command(CLI::App& app, int& exit_code);

}  // namespace fbpf::tool
