// The tools' reference generated from their own command-line definitions, so that it cannot drift
// from `--help`: a man page (troff, man(7) macros) and a bash completion script, for an
// executable's whole CLI11 tree (every subcommand, option and positional, hidden ones left out).
// The build runs each executable with `--man-page` or `--bash-completion` (handled before any
// parsing, so neither needs a device or a configuration) and installs what it prints
// (cmake/FbpfReference.cmake).
// Thread context: the main thread, before anything else (allocates).
#pragma once

#include <string>
#include <string_view>

#include <CLI/CLI.hpp>

namespace fbpf::common {

// The man page of `app`, called `name`, in section 1. `see_also`: other pages, "fbpfd(1)" style.
[[nodiscard]] std::string man_page(const CLI::App& app, std::string_view name,
                                   std::string_view version, std::string_view see_also);

// A bash completion script for `name`: subcommands and options at each level, files after an
// option that takes a value.
[[nodiscard]] std::string bash_completion(const CLI::App& app, std::string_view name);

// When argv[1] is `--man-page` or `--bash-completion`: prints that reference to stdout and
// returns true (the caller exits 0). Otherwise false.
bool print_reference_if_asked(int argc, char** argv, const CLI::App& app, std::string_view name,
                              std::string_view see_also);

// The project's version (CMake's `project(VERSION)`): the one place the tools read it from.
inline constexpr std::string_view kVersion = FBPF_VERSION;

}  // namespace fbpf::common
