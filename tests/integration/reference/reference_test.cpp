// The man pages and bash completion the build generates from the tools' own CLI definitions:
// every subcommand `--help` lists is in the page, groff reads the page without a warning, the
// installed files are what the tools print, and bash completes subcommands and options.
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/run_command.hpp"

namespace {

std::string tool(const std::string& name) {
  const std::string dir = name == "fbpf" ? "fbpf" : name;
  return std::string(FBPF_BINARY_DIR) + "/daemon/" + dir + "/" + name;
}

std::string run(const std::string& command, int& status, bool with_stderr = false) {
  return fbpf::test::run_command(command, status, with_stderr);
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The subcommand names a CLI11 `--help` lists under "Subcommands:".
std::vector<std::string> help_subcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool in_list = false;
  while (std::getline(in, line)) {
    if (line.starts_with("Subcommands:")) {
      in_list = true;
    } else if (in_list && line.starts_with("  ")) {
      std::istringstream words(line);
      std::string name;
      words >> name;
      names.push_back(name);
    } else if (in_list && !line.empty()) {
      in_list = false;
    }
  }
  return names;
}

// What bash completes for the words typed so far (the last one being completed).
std::string complete(const std::string& name, const std::string& words) {
  const std::string script = "source <(" + tool(name) + " --bash-completion); COMP_WORDS=(" +
                             words + "); COMP_CWORD=$((${#COMP_WORDS[@]} - 1)); _" + name +
                             "; printf '%s\\n' \"${COMPREPLY[@]}\"";
  int status = 0;
  std::string quoted;  // the script inside single quotes
  for (const char c : script) {
    quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  }
  std::string out = run("bash -c '" + quoted + "'", status);
  EXPECT_EQ(status, 0) << script;
  return out;
}

}  // namespace

TEST(CliReference, ManPagesListEverySubcommandAndGroffReadsThem) {
  for (const std::string name : {"fbpf", "fbpfd", "fbpfctl"}) {
    int status = 0;
    const std::string page = run(tool(name) + " --man-page", status);
    ASSERT_EQ(status, 0) << name;
    EXPECT_EQ(page, read(std::string(FBPF_BINARY_DIR) + "/reference/man1/" + name + ".1"))
        << "the built page is what " << name << " prints";
    EXPECT_NE(page.find(".TH " +
                        std::string(name == "fbpf"    ? "FBPF"
                                    : name == "fbpfd" ? "FBPFD"
                                                      : "FBPFCTL") +
                        " 1"),
              std::string::npos);
    const std::string help = run(tool(name) + " --help", status);
    for (const std::string& sub : help_subcommands(help)) {
      EXPECT_NE(page.find(".SS \"" + name + " " + sub), std::string::npos)
          << name << " " << sub << " is in --help but not in the man page";
    }
    // Every long option --help shows is in the page (hyphens escaped as \-).
    std::istringstream in(help);
    std::string word;
    while (in >> word) {
      if (word.starts_with("--") && word.size() > 2 && word.find('{') == std::string::npos) {
        std::string escaped;
        for (const char c : word.substr(0, word.find_first_of(",=:"))) {
          escaped += c == '-' ? std::string("\\-") : std::string(1, c);
        }
        EXPECT_NE(page.find(escaped), std::string::npos) << name << ": " << word;
      }
    }
    const std::string warnings = run("groff -man -Tutf8 -ww -z " + std::string(FBPF_BINARY_DIR) +
                                         "/reference/man1/" + name + ".1",
                                     status, true);
    EXPECT_EQ(status, 0) << warnings;
    EXPECT_EQ(warnings, "") << name << ": groff warns";
  }
}

TEST(CliReference, BashCompletesSubcommandsOptionsAndFiles) {
  EXPECT_NE(complete("fbpf", "fbpf ra").find("radio"), std::string::npos);
  const std::string radio = complete("fbpf", "fbpf radio ''");
  for (const char* sub : {"scan", "ping", "version", "setpoint"}) {
    EXPECT_NE(radio.find(sub), std::string::npos) << sub << " in: " << radio;
  }
  const std::string ping = complete("fbpf", "fbpf radio ping --c");
  EXPECT_NE(ping.find("--count"), std::string::npos) << ping;
  EXPECT_NE(ping.find("--config"), std::string::npos) << ping;
  EXPECT_EQ(ping.find("--rate"), std::string::npos) << "setpoint's option, not ping's: " << ping;
  // After an option that takes a value, and for a leaf's positionals: files.
  const std::string files =
      complete("fbpf", "fbpf radio ping --config " + std::string(FBPF_SOURCE_DIR) + "/config/fb");
  EXPECT_NE(files.find("fbpf.toml"), std::string::npos) << files;
  const std::string ctl = complete("fbpfctl", "fbpfctl ''");
  for (const char* sub : {"status", "takeoff", "goto", "land", "stop", "watch"}) {
    EXPECT_NE(ctl.find(sub), std::string::npos) << sub << " in: " << ctl;
  }
  EXPECT_NE(complete("fbpfd", "fbpfd --ch").find("--check-config"), std::string::npos);
}
