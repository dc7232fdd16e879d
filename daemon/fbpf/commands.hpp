// The subcommands of the `fbpf` tool. Each add_*_command() registers its subcommand on `app`
// and sets `exit_code` when the subcommand runs. Thread context: main thread.
#pragma once

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

namespace fbpf::tool {

// A relative path that does not exist here is looked up in the source tree as well, so that the
// tools find config/ from any directory of a build tree.
inline std::filesystem::path resolve(const std::string& path) {
  std::filesystem::path p(path);
  if (p.is_absolute() || std::filesystem::exists(p)) {
    return p;
  }
  const std::filesystem::path in_source = std::filesystem::path(FBPF_SOURCE_DIR) / p;
  return std::filesystem::exists(in_source) ? in_source : p;
}

void add_field_command(CLI::App& app, int& exit_code);
void add_natnet_command(CLI::App& app, int& exit_code);
void add_radio_command(CLI::App& app, int& exit_code);
void add_camera_command(CLI::App& app, int& exit_code);
void add_track_command(CLI::App& app, int& exit_code);
void add_experiment_command(CLI::App& app, int& exit_code);
void add_sim_command(CLI::App& app, int& exit_code);
void add_log_command(CLI::App& app, int& exit_code);

}  // namespace fbpf::tool
