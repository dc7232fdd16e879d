// fbpf — offline and bench-side tools (docs/design.md §3).
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "daemon/common/cli_parse.hpp"
#include "daemon/common/cli_reference.hpp"
#include "daemon/common/guarded_main.hpp"
#include "daemon/fbpf/commands.hpp"

namespace {

// "error: " and "warning: " before messages of those levels, nothing before the others.
class LevelWord final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& message, const std::tm&,
              spdlog::memory_buf_t& out) override {
    const std::string_view word = message.level >= spdlog::level::err    ? "error: "
                                  : message.level == spdlog::level::warn ? "warning: "
                                                                         : "";
    out.append(word.data(), word.data() + word.size());
  }
  [[nodiscard]] std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<LevelWord>();
  }
};

// Every line the tools log goes to stderr (stdout carries their results: JSON, tables) as
// `fbpf radio: error: …`, the command's name first, as the option errors and the guarded main
// write theirs; with -v each line also has its time.
void set_up_logging(const std::string& name, int verbosity) {
  auto logger = std::make_shared<spdlog::logger>(
      name, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<LevelWord>('*').set_pattern(verbosity > 0 ? "%H:%M:%S.%e %n: %^%*%$%v"
                                                                : "%n: %^%*%$%v");
  logger->set_formatter(std::move(formatter));
  logger->set_level(verbosity >= 2   ? spdlog::level::trace
                    : verbosity == 1 ? spdlog::level::debug
                                     : spdlog::level::info);
  spdlog::set_default_logger(std::move(logger));
}

int run(int argc, char** argv) {
  set_up_logging("fbpf", 0);
  CLI::App app{
      "fbpf: offline and bench-side tools of the Feature Based Potential Field flight stack"};
  app.set_version_flag("--version", "fbpf " + std::string(fbpf::common::kVersion));
  app.footer("Exit codes: 0 done, 1 failed, 2 usage (an option error).");
  app.require_subcommand(1);
  // -v (and every option of a command) may come after the subcommand as well as before.
  app.fallthrough();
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
  // Before the subcommand's callback runs: its logs carry its name.
  app.parse_complete_callback([&] {
    const std::vector<CLI::App*> chosen = app.get_subcommands();
    set_up_logging(chosen.empty() ? "fbpf" : "fbpf " + chosen.front()->get_name(), verbosity);
  });
  if (fbpf::common::print_reference_if_asked(argc, argv, app, "fbpf", "fbpfd(1), fbpfctl(1)")) {
    return EXIT_SUCCESS;
  }
  if (const auto done = fbpf::common::parse_command_line(app, argc, argv, "fbpf")) {
    return *done;
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::common::guarded_main("fbpf", EXIT_FAILURE, [&] { return run(argc, argv); });
}
