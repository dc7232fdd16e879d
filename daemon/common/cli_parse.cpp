#include "daemon/common/cli_parse.hpp"

#include <iostream>
#include <string>
#include <vector>

namespace fbpf::common {

std::string command_path(const CLI::App& app, const std::string& program) {
  std::string path = program;
  for (const CLI::App* at = &app;;) {
    const std::vector<CLI::App*> parsed = at->get_subcommands();
    if (parsed.empty()) {
      return path;
    }
    at = parsed.front();
    path += " " + at->get_name();
  }
}

namespace {

// Where a command word is expected (under an app that requires one) and argv has a word that
// names none: "unknown command 'X'; the commands: a, b" and the path it was under. Options end
// the walk (their values cannot be told from words without the parser).
std::optional<std::string> unknown_command(CLI::App& app, int argc, char** argv,
                                           std::string& where) {
  CLI::App* at = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];  // NOLINT(cppcoreguidelines-pro-bounds-pointer-arithmetic)
    if (word.empty() || word.front() == '-') {
      return std::nullopt;
    }
    std::vector<CLI::App*> subs = at->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty() || at->get_require_subcommand_min() == 0) {
      return std::nullopt;
    }
    CLI::App* next = nullptr;
    std::string names;
    for (CLI::App* sub : subs) {
      if (sub->check_name(word)) {
        next = sub;
      }
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (next == nullptr) {
      return "unknown command '" + word + "'; the commands: " + names;
    }
    where += " " + next->get_name();
    at = next;
  }
  return std::nullopt;
}

}  // namespace

std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv,
                                      const std::string& program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --help-all, --version: printed to stdout, status 0
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      return app.exit(e);
    }
    std::string where = program;
    if (const auto unknown = unknown_command(app, argc, argv, where)) {
      std::cerr << where << ": " << *unknown << "\n"
                << where << ": run '" << where << " --help' for what each does\n";
      return kExitUsage;
    }
    where = command_path(app, program);
    std::cerr << where << ": " << e.what() << "\n"
              << where << ": run '" << where << " --help' for the options\n";
    return kExitUsage;
  }
  return std::nullopt;
}

}  // namespace fbpf::common
