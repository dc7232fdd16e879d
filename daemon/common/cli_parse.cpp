#include "daemon/common/cli_parse.hpp"

#include <iostream>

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
    const std::string where = command_path(app, program);
    std::cerr << where << ": " << e.what() << "\n"
              << where << ": run '" << where << " --help' for the options\n";
    return kExitUsage;
  }
  return std::nullopt;
}

}  // namespace fbpf::common
