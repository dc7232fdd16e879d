// The flight log (docs/flight-log.md), flown: fbpfd in the live simulated world writes one MCAP
// file a flight, which the project's reader (core/log) and the reference reader (@mcap/core,
// when scripts/setup.sh installed it) both read, with every topic, every message matching its
// JSON Schema, the operator's uid and the outcome; and a fbpfd killed with SIGKILL in the air
// leaves a file that still reads, holding all but at most the last second.
#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <thread>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/log/mcap_reader.hpp"
#include "daemon/fbpfd/daemon.hpp"
#include "daemon/world/live_world.hpp"
#include "drivers/platform/clock.hpp"
#include "tests/integration/daemon/daemon_support.hpp"
#include "tests/integration/daemon/flight_support.hpp"

namespace fbpf::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string with_log_dir(std::string config, const fs::path& dir) {
  const std::string table = "[daemon]\n";
  config.insert(config.find(table) + table.size(), "log_dir = \"" + dir.string() + "\"\n");
  return config;
}

std::vector<fs::path> logs_in(const fs::path& dir) {
  std::vector<fs::path> files;
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".mcap") files.push_back(e.path());
    }
  }
  return files;
}

std::vector<std::uint8_t> bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::map<std::string, std::size_t> topic_counts(const core::log::McapFile& f) {
  std::map<std::string, std::size_t> counts;
  for (const auto& m : f.messages)
    counts[f.channel(m.channel_id)->topic]++;
  return counts;
}

std::vector<json> messages_on(const core::log::McapFile& f, const std::string& topic) {
  std::vector<json> out;
  for (const auto& m : f.messages) {
    if (f.channel(m.channel_id)->topic == topic) out.push_back(json::parse(m.data));
  }
  return out;
}

bool type_matches(const json& value, const json& type) {
  if (type.is_array()) {
    for (const json& t : type) {
      if (type_matches(value, t)) return true;
    }
    return false;
  }
  const std::string t = type;
  return (t == "number" && value.is_number()) || (t == "integer" && value.is_number_integer()) ||
         (t == "boolean" && value.is_boolean()) || (t == "string" && value.is_string()) ||
         (t == "array" && value.is_array()) || (t == "object" && value.is_object()) ||
         (t == "null" && value.is_null());
}

// Every channel is JSON with a JSON Schema; every message is an object whose fields the schema
// names with their type.
void expect_messages_match_schemas(const core::log::McapFile& f) {
  std::map<std::uint16_t, json> schemas;
  for (const auto& s : f.schemas) {
    EXPECT_EQ(s.encoding, "jsonschema");
    schemas[s.id] = json::parse(s.data);
  }
  for (const auto& c : f.channels) {
    EXPECT_EQ(c.message_encoding, "json") << c.topic;
    EXPECT_TRUE(schemas.contains(c.schema_id)) << c.topic;
  }
  for (const auto& m : f.messages) {
    const auto* c = f.channel(m.channel_id);
    const json& properties = schemas[c->schema_id]["properties"];
    const json msg = json::parse(m.data);
    ASSERT_TRUE(msg.is_object()) << c->topic;
    for (const auto& [key, value] : msg.items()) {
      ASSERT_TRUE(properties.contains(key)) << c->topic << ": " << key << " not in its schema";
      EXPECT_TRUE(type_matches(value, properties[key]["type"]))
          << c->topic << "." << key << " = " << value.dump();
    }
  }
}

// The reference reader's counts, or a reason to skip.
struct Reference {
  std::string skip;
  json result;
};

Reference reference_read(const fs::path& file) {
  const char* tools_env = std::getenv("FBPF_NODE_TOOLS");
  const fs::path tools =
      tools_env ? fs::path(tools_env) : fs::path(FBPF_SOURCE_DIR) / "build/tools";
  if (std::system("node --version >/dev/null 2>&1") != 0) {
    return {"node is not installed (scripts/setup.sh)", {}};
  }
  if (!fs::exists(tools / "node_modules/@mcap/core/package.json")) {
    return {"@mcap/core is not installed in " + tools.string() + " (scripts/setup.sh)", {}};
  }
  const std::string cmd = "node " FBPF_SOURCE_DIR "/tests/support/mcap_reference_read.cjs '" +
                          tools.string() + "' '" + file.string() + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p != nullptr && std::fgets(buf.data(), buf.size(), p) != nullptr)
    out += buf.data();
  const int rc = p != nullptr ? ::pclose(p) : -1;
  EXPECT_EQ(rc, 0) << cmd << "\n" << out;
  return {"", json::parse(out, nullptr, false)};
}

void expect_reference_agrees(const fs::path& file, const core::log::McapFile& f, bool complete) {
  const Reference r = reference_read(file);
  if (!r.skip.empty()) {
    std::cout << "reference reader skipped: " << r.skip << "\n";
    return;
  }
  ASSERT_TRUE(r.result.is_object()) << r.result.dump();
  json ours = json::object();
  for (const auto& [topic, n] : topic_counts(f))
    ours[topic] = n;
  const json& stream = r.result["stream"];
  EXPECT_FALSE(stream.contains("error")) << stream.dump();
  EXPECT_EQ(stream["done"], complete) << stream.dump();
  EXPECT_EQ(stream["topics"], ours) << stream.dump();
  if (complete) {
    EXPECT_EQ(r.result["indexed"]["topics"], ours) << r.result["indexed"].dump();
  }
  std::cout << "@mcap/core " << r.result["version"] << ": " << stream["topics"].dump() << "\n";
}

TEST(FlightLog, AFlightWritesOneFileThatBothReadersRead) {
  SocketDir dir;
  const fs::path logs = dir.path() / "logs";
  auto started = world::LiveWorld::start(world_options(dir));
  ASSERT_TRUE(started) << started.error().message;
  auto w = std::move(*started);
  auto d = std::make_unique<InProcessDaemon>(
      with_log_dir(flight_config(w->radio_uri(), w->mocap_uri(), w->camera_uri(), dir), logs));
  ASSERT_TRUE(d->daemon);
  Client c(d->daemon->socket_path());
  ASSERT_TRUE(wait_until(
      [&] {
        const json s = status(c);
        return s["flight"].value("pose_valid", false) && s["vision"].value("frames", 0) > 5;
      },
      30.0))
      << status(c).dump(2);
  EXPECT_TRUE(logs_in(logs).empty());
  EXPECT_EQ(status(c)["flight_log"]["dir"], logs.string());
  take_off(c, *w);
  const json set = command(c, {{"cmd", "set"}, {"key", "fbpf.lambda"}, {"value", 0.5}});
  EXPECT_TRUE(set.value("ok", false)) << set.dump();
  EXPECT_TRUE(status(c)["flight_log"].value("recording", false)) << status(c).dump(2);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  land(c, *w);
  ASSERT_TRUE(wait_until([&] { return !status(c)["flight_log"].value("recording", true); }, 5.0));
  const json st = status(c)["flight_log"];
  d.reset();

  const auto files = logs_in(logs);
  ASSERT_EQ(files.size(), 1U);
  EXPECT_EQ(st["file"], files[0].string());
  EXPECT_EQ(st["flights"], 1);
  EXPECT_EQ(st["samples_dropped"], 0);
  const auto bytes = bytes_of(files[0]);
  EXPECT_EQ(st["bytes"], bytes.size());
  auto f = core::log::read_mcap(bytes);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_TRUE(f->complete) << f->end_note;
  EXPECT_EQ(st["messages"], f->messages.size());
  EXPECT_GE(f->chunks, 4U);  // > 2 s of flight, a chunk at least every 0.5 s
  const auto counts = topic_counts(*f);
  EXPECT_EQ(counts.at("/config"), 1U);
  EXPECT_EQ(counts.at("/flight"), 1U);
  EXPECT_GT(counts.at("/control"), 300U);  // take-off, 2 s of hover, landing at 100 Hz
  EXPECT_EQ(counts.at("/setpoint"), counts.at("/control"));
  EXPECT_GT(counts.at("/pose"), 100U);
  EXPECT_GT(counts.at("/vision"), 10U);
  EXPECT_GE(counts.at("/link"), 2U);
  expect_messages_match_schemas(*f);

  // The operator's commands, with this process's uid, each accepted by the controller.
  const auto commands = messages_on(*f, "/command");
  std::vector<std::string> names;
  for (const json& m : commands) {
    names.push_back(m["command"]);
    EXPECT_EQ(m["uid"], ::getuid());
    EXPECT_EQ(m["pid"], ::getpid());
  }
  EXPECT_EQ(names, (std::vector<std::string>{"takeoff", "set", "land"}));
  EXPECT_EQ(commands[1]["key"], "fbpf.lambda");
  EXPECT_EQ(commands[1]["value"], 0.5);
  std::vector<std::string> changes, accepted;
  for (const json& e : messages_on(*f, "/event")) {
    if (e["kind"] == "state_changed") changes.push_back(e["to"]);
    if (e["kind"] == "command_accepted") accepted.push_back(e["command"]);
  }
  EXPECT_EQ(accepted, (std::vector<std::string>{"takeoff", "land"}));
  ASSERT_FALSE(changes.empty());
  EXPECT_EQ(changes.back(), "idle");
  EXPECT_NE(std::find(changes.begin(), changes.end(), "hovering"), changes.end());
  const json outcome = messages_on(*f, "/flight")[0];
  EXPECT_EQ(outcome["outcome"], "idle") << outcome.dump();
  EXPECT_EQ(outcome["reason"], "touchdown") << outcome.dump();
  const json config = messages_on(*f, "/config")[0];
  EXPECT_EQ(config["radio_uri"], w->radio_uri());
  EXPECT_EQ(config["tuning"]["fbpf.lambda"], 0.0 + config["tuning"]["fbpf.lambda"].get<double>());
  expect_reference_agrees(files[0], *f, true);

  // `fbpf log info` reads the same file.
  const std::string cmd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf log info --json '" +
                          files[0].string() + "'";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (pipe != nullptr && std::fgets(buf.data(), buf.size(), pipe) != nullptr)
    out += buf.data();
  ASSERT_EQ(pipe != nullptr ? ::pclose(pipe) : -1, 0) << out;
  const json info = json::parse(out);
  EXPECT_TRUE(info["complete"].get<bool>());
  EXPECT_EQ(info["outcome"]["reason"], "touchdown");
  EXPECT_EQ(info["topics"]["/control"], counts.at("/control"));
}

TEST(FlightLog, SigkillInTheAirLeavesAFileThatReadsUpToTheLastSecond) {
  DaemonProcess p;
  const fs::path logs = p.dir.path() / "logs";
  ASSERT_NO_FATAL_FAILURE(
      p.start_hovering([&](std::string text) { return with_log_dir(std::move(text), logs); }));
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const std::int64_t killed_ns = drivers::platform::now_ns();
  ASSERT_EQ(::kill(p.pid, SIGKILL), 0);
  p.wait_exit(10.0);

  const auto files = logs_in(logs);
  ASSERT_EQ(files.size(), 1U);
  auto f = core::log::read_mcap(bytes_of(files[0]));
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_FALSE(f->complete);
  std::cout << "killed: " << f->end_note << "; " << f->chunks << " chunks\n";
  const auto control = messages_on(*f, "/control");
  ASSERT_FALSE(control.empty());
  EXPECT_EQ(messages_on(*f, "/config").size(), 1U);
  EXPECT_TRUE(messages_on(*f, "/flight").empty());
  // Everything but at most the last second: the newest step logged is that recent.
  const std::int64_t last_ns = control.back()["t_ns"];
  EXPECT_GE(last_ns, killed_ns - 1'000'000'000)
      << static_cast<double>(killed_ns - last_ns) / 1e6 << " ms";
  // Killed in the air (hovering, or descending if a failsafe of the loaded machine struck).
  EXPECT_NE(control.back()["state"], "idle");
  expect_messages_match_schemas(*f);
  expect_reference_agrees(files[0], *f, false);
}

}  // namespace
}  // namespace fbpf::test
