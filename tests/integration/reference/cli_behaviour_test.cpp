// One command-line behaviour for fbpf, fbpfd and fbpfctl (issue 19, point 5): option errors exit
// 2 with one line naming the command, whatever CLI11 calls the error; logs carry the command's
// name, not spdlog's timestamp; -v and a command's --config come after the subcommand; --config
// fills a URI left off; --help is true; results go to stdout, JSON where asked.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/run_command.hpp"

namespace {

std::string tool(const std::string& name) {
  return std::string(FBPF_BINARY_DIR) + "/daemon/" + name + "/" + name;
}

struct Outcome {
  int status = -1;
  std::string out;
};

Outcome run(const std::string& command, bool with_stderr = true) {
  Outcome o;
  o.out = fbpf::test::run_command(command, o.status, with_stderr);
  return o;
}

// Each kind of option error CLI11 has its own exit code for (105 conversion, 106 validation,
// 109 extras, 2 required...): all are the usage status 2, told on one line with the command.
TEST(CliBehaviour, EveryOptionErrorExitsTwoNamingTheCommand) {
  const std::string fbpf = tool("fbpf");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {fbpf + " radio ping udp://127.0.0.1:1 --bogus", "fbpf radio ping: "},
      {fbpf + " radio ping udp://127.0.0.1:1 --count x", "fbpf radio ping: "},
      {fbpf + " radio ping udp://127.0.0.1:1 --count 0", "fbpf radio ping: "},
      {fbpf + " field --synthetic", "fbpf field: "},
      {fbpf + " natnet listen --up-axis q", "fbpf natnet listen: "},
      {fbpf + " camera probe v4l2:///dev/video0 --config /nonexistent.toml", "fbpf camera probe: "},
      {fbpf + " radio", "fbpf radio: "},
      {fbpf, "fbpf: "},
      {tool("fbpfd") + " --bogus", "fbpfd: "},
      {tool("fbpfd") + " --config", "fbpfd: "},
      {tool("fbpfctl") + " goto 1", "fbpfctl goto: "},
      {tool("fbpfctl") + " --timeout x status", "fbpfctl status: "},
  };
  for (const auto& [command, prefix] : cases) {
    const Outcome o = run(command);
    EXPECT_EQ(o.status, 2) << command << "\n" << o.out;
    EXPECT_EQ(o.out.rfind(prefix, 0), 0U) << command << "\n" << o.out;
    EXPECT_NE(o.out.find("--help"), std::string::npos) << command << "\n" << o.out;
  }
}

// A word where a command is expected that names none is named, with the commands there are.
TEST(CliBehaviour, AnUnknownCommandIsNamed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {tool("fbpf") + " bogus", "fbpf: unknown command 'bogus'; the commands: "},
      {tool("fbpf") + " radio bogus udp://127.0.0.1:1", "fbpf radio: unknown command 'bogus'"},
      {tool("fbpf") + " -v natnet bogus", ""},  // an option first: CLI11's own message
  };
  for (const auto& [command, prefix] : cases) {
    const Outcome o = run(command);
    EXPECT_EQ(o.status, 2) << command << "\n" << o.out;
    if (!prefix.empty()) {
      EXPECT_EQ(o.out.rfind(prefix, 0), 0U) << command << "\n" << o.out;
      EXPECT_NE(o.out.find("radio"), std::string::npos) << o.out;
    }
    EXPECT_NE(o.out.find("--help"), std::string::npos) << command << "\n" << o.out;
  }
}

TEST(CliBehaviour, HelpAndVersionExitZeroOnStdout) {
  for (const std::string name : {"fbpf", "fbpfd", "fbpfctl"}) {
    const Outcome version = run(tool(name) + " --version", false);
    EXPECT_EQ(version.status, 0);
    EXPECT_EQ(version.out, name + " " + FBPF_VERSION_TEXT + "\n");
    const Outcome help = run(tool(name) + " --help", false);
    EXPECT_EQ(help.status, 0);
    EXPECT_NE(help.out.find("Usage"), std::string::npos) << help.out;
  }
  // Negated flags are not shown as CLI11 writes them ("--no-udp{false}").
  const Outcome scan = run(tool("fbpf") + " radio scan --help", false);
  EXPECT_NE(scan.out.find("--no-udp"), std::string::npos) << scan.out;
  EXPECT_EQ(scan.out.find("{false}"), std::string::npos) << scan.out;
  const Outcome record = run(tool("fbpf") + " camera record --help", false);
  EXPECT_NE(record.out.find("width_px, height_px"), std::string::npos) << record.out;
}

// Logs are `fbpf radio: error: …` (no timestamp unless -v), and -v works after the subcommand.
TEST(CliBehaviour, LogLinesNameTheCommandAndVerboseComesAnywhere) {
  const Outcome missing = run(tool("fbpf") + " radio ping");
  EXPECT_EQ(missing.status, 2) << missing.out;
  EXPECT_EQ(missing.out.rfind("fbpf radio: error: no link: give a URI, or --config", 0), 0U)
      << missing.out;
  for (const std::string& args : {std::string(" -v radio scan --no-radio --no-udp"),
                                  std::string(" radio scan --no-radio --no-udp -v")}) {
    const Outcome o = run(tool("fbpf") + args);
    EXPECT_EQ(o.status, 0) << args << "\n" << o.out;
    EXPECT_NE(o.out.find("0 Crazyflie link(s) found"), std::string::npos) << o.out;
  }
}

// A command's --config fills the link URI left off (issue 19, point 5): here [radio] uri names
// a UDP port nobody answers on, so the ping is sent there and lost.
TEST(CliBehaviour, ConfigFillsTheUriLeftOff) {
  const std::string config = std::string(FBPF_BINARY_DIR) + "/cli_behaviour_radio.toml";
  ASSERT_EQ(std::system(("printf '[radio]\\nuri = \"udp://127.0.0.1:9\"\\n' > " + config).c_str()),
            0);
  const Outcome o = run(
      tool("fbpf") + " radio ping --config " + config + " --count 1 --timeout-ms 50 --json", false);
  EXPECT_EQ(o.status, 1) << o.out;
  ASSERT_FALSE(o.out.empty());
  const std::string body = o.out.substr(0, o.out.size() - 1);  // without the last newline
  const auto last = nlohmann::json::parse(body.substr(body.rfind('\n') + 1));
  EXPECT_EQ(last["type"], "ping");
  EXPECT_EQ(last["sent"], 1);
  EXPECT_EQ(last["received"], 0);
  EXPECT_EQ(last["link"]["kind"], "udp") << "the configuration's udp:// URI was used";
  std::remove(config.c_str());
}

// Without a dongle every radio:// form says there is none (not "number -1" for radio://*): the
// finding on stdout (one JSON object with --json), the error on stderr, exit 1; every command
// that opens a link.
TEST(CliBehaviour, WithoutADongleTheRadioCommandsSaySo) {
  for (const char* uri :
       {"radio://*/80/2M/E7E7E7E7E7", "radio://0", "radio://0/80/2m/e7e7e7e7e7"}) {
    const Outcome o =
        run("(" + tool("fbpf") + " radio version '" + uri + "' 2>&1 >/dev/null)", false);
    if (o.status == 0) {
      continue;  // a Crazyradio is plugged in
    }
    EXPECT_EQ(o.status, 1) << uri << "\n" << o.out;
    EXPECT_EQ(o.out, "fbpf radio: error: no Crazyradio (1915:7777) found\n") << uri;
  }
  const std::string uri = " radio://0/80/2M/E7E7E7E7E7";
  for (const std::string command :
       {"radio version", "radio ping --count 1", "radio setpoint --thrust 0 --duration 0.1",
        "radio log", "radio param list"}) {
    const std::string line =
        tool("fbpf") + " " + command + uri + (command == "radio log" ? " pm.vbat" : "");
    const Outcome text = run(line, false);
    if (text.status == 0) {
      continue;  // a Crazyradio is plugged in
    }
    EXPECT_EQ(text.status, 1) << line << "\n" << text.out;
    EXPECT_EQ(text.out, "no Crazyradio (1915:7777) found\n") << line;
    const Outcome json = run(line + " --json", false);
    EXPECT_EQ(json.status, 1) << line;
    const auto object = nlohmann::json::parse(json.out, nullptr, false);
    EXPECT_TRUE(object.is_object() && object["device"].is_null()) << line << "\n" << json.out;
  }
}

// Without hardware a probe says on stdout what it found; a scan prints one JSON object per
// device (none here) and its text summary otherwise.
TEST(CliBehaviour, WithoutHardwareTheFindingIsOnStdout) {
  const Outcome probe = run(tool("fbpf") + " camera probe v4l2:///dev/fbpf-no-such-video", false);
  EXPECT_EQ(probe.status, 1);
  EXPECT_EQ(probe.out, "no /dev/fbpf-no-such-video\n");
  const Outcome record = run(tool("fbpf") +
                                 " camera record v4l2:///dev/fbpf-no-such-video "
                                 "--frames 1 --out /tmp/fbpf-no-such-video-record",
                             false);
  EXPECT_EQ(record.status, 1);
  EXPECT_EQ(record.out, "no /dev/fbpf-no-such-video\n");
  const Outcome scan = run(tool("fbpf") + " radio scan --no-udp --json", false);
  EXPECT_EQ(scan.status, 0);
  for (std::size_t at = 0; at < scan.out.size();) {
    const std::size_t end = scan.out.find('\n', at);
    EXPECT_TRUE(nlohmann::json::accept(scan.out.substr(at, end - at))) << scan.out;
    at = end == std::string::npos ? scan.out.size() : end + 1;
  }
}

}  // namespace
