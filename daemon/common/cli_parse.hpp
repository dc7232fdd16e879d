// One command-line behaviour for fbpf, fbpfd and fbpfctl (README "Exit codes"): help and
// --version print to stdout and exit 0; every option error (unknown option, missing or bad
// value, failed check, whatever CLI11 calls it internally) prints one line
// `PROGRAM SUBCOMMAND: message` and a hint to stderr and exits 2, the usage status.
// Thread context: the main thread.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace fbpf::common {

// The exit status of usage errors, the same for every executable.
inline constexpr int kExitUsage = 2;

// `program` and the subcommands given on the command line so far ("fbpf radio ping").
[[nodiscard]] std::string command_path(const CLI::App& app, const std::string& program);

// Parses the command line. Returns the status to exit with now (0 after help or the version,
// kExitUsage after an error), or nothing when the program goes on.
[[nodiscard]] std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv,
                                                    const std::string& program);

}  // namespace fbpf::common
