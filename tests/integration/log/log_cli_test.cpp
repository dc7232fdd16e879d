// `fbpf log` end to end on a small flight log written with core/log's writer and the topics of
// fbpfd's flight log (docs/flight-log.md §3): what info prints (text and JSON), the CSV export,
// the figures, a file cut short, and the errors (not an MCAP file, a damaged chunk).
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "core/log/mcap_writer.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int status = -1;
  std::string out;
};

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("fbpf_log_" + std::to_string(getpid()) + "_" + name);
}

CliRun run(const std::string& args) {
  const std::string cmd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf " + args + " 2>&1";
  CliRun r;
  FILE* pipe = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (pipe != nullptr && std::fgets(buf.data(), buf.size(), pipe) != nullptr)
    r.out += buf.data();
  const int status = pipe != nullptr ? pclose(pipe) : -1;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A 3 s flight at 100 Hz: /config, /control, /vision (30 Hz), state changes, the outcome.
std::vector<std::uint8_t> flight(bool closed) {
  fbpf::core::log::McapWriter w({.library = "test"});
  auto channel = [&](const char* topic) {
    const auto s = w.add_schema(topic, "jsonschema", R"({"type":"object"})");
    return w.add_channel(s, topic, "json");
  };
  const auto config = channel("/config"), control = channel("/control"),
             vision = channel("/vision"), event = channel("/event"), outcome = channel("/flight");
  const std::uint64_t t0 = std::uint64_t{1'700'000'000'000'000'000};
  w.add_message(config, t0, t0, json{{"config_toml", "[localization]\nmin_inliers = 25\n"}}.dump());
  w.add_message(event, t0, t0, json{{"kind", "state_changed"}, {"to", "taking_off"}}.dump());
  for (int i = 0; i < 300; ++i) {
    const std::uint64_t t = t0 + static_cast<std::uint64_t>(i) * std::uint64_t{10'000'000};
    w.add_message(control, t, t,
                  json{{"state", i < 100 ? "taking_off" : "hovering"},
                       {"position_m", {0.01 * i, 0.5, 0.4}},
                       {"velocity_mps", {1.0, 0.0, 0.0}},
                       {"velocity_sp_mps", {1.1, 0.0, 0.0}},
                       {"lambda", 0.1}}
                      .dump());
    if (i % 3 == 0) w.add_message(vision, t, t, json{{"inliers", 40 + i % 7}}.dump());
    if (i % 50 == 49) w.close_chunk();
  }
  const std::uint64_t end = t0 + std::uint64_t{3'000'000'000};
  w.add_message(event, end, end, json{{"kind", "state_changed"}, {"to", "idle"}}.dump());
  if (closed) {
    w.add_message(outcome, end, end,
                  json{{"outcome", "idle"},
                       {"reason", "touchdown"},
                       {"navigations", 1},
                       {"goals_reached", 1},
                       {"failsafes_raised", json::array()}}
                      .dump());
    w.finish();
  } else {
    w.close_chunk();
  }
  const auto p = w.pending();
  return {p.begin(), p.end()};
}

fs::path write(const std::string& name, const std::vector<std::uint8_t>& bytes) {
  const fs::path path = scratch(name);
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  return path;
}

TEST(LogCli, InfoPrintsTopicsCountsAndOutcome) {
  const fs::path file = write("flight.mcap", flight(true));
  const CliRun text = run("log info " + file.string());
  EXPECT_EQ(text.status, 0) << text.out;
  EXPECT_NE(text.out.find("complete"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("/control        300"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("outcome:  idle (touchdown)"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("taking_off > idle"), std::string::npos) << text.out;
  const CliRun j = run("log info --json " + file.string());
  ASSERT_EQ(j.status, 0) << j.out;
  const json o = json::parse(j.out);
  EXPECT_TRUE(o["complete"].get<bool>());
  EXPECT_EQ(o["topics"]["/control"], 300);
  EXPECT_EQ(o["topics"]["/vision"], 100);
  EXPECT_EQ(o["topics"]["/flight"], 1);
  EXPECT_NEAR(o["duration_s"].get<double>(), 3.0, 1e-9);
  EXPECT_EQ(o["outcome"]["reason"], "touchdown");
  fs::remove(file);
}

TEST(LogCli, InfoReadsAFileCutShortAndSaysSo) {
  const fs::path file = write("cut.mcap", flight(false));
  const CliRun j = run("log info --json " + file.string());
  ASSERT_EQ(j.status, 0) << j.out;
  const json o = json::parse(j.out);
  EXPECT_FALSE(o["complete"].get<bool>());
  EXPECT_TRUE(o["outcome"].is_null());
  EXPECT_NE(o["end_note"].get<std::string>().find("cut short"), std::string::npos);
  EXPECT_EQ(o["topics"]["/control"], 300);
  const CliRun text = run("log info " + file.string());
  EXPECT_NE(text.out.find("outcome:  unknown"), std::string::npos) << text.out;
  fs::remove(file);
}

TEST(LogCli, ExportWritesOneCsvATopicWithArraysSplit) {
  const fs::path file = write("export.mcap", flight(true));
  const fs::path dir = scratch("csv");
  const CliRun r = run("log export " + file.string() + " --csv " + dir.string());
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* name : {"config.csv", "control.csv", "vision.csv", "event.csv", "flight.csv"}) {
    EXPECT_TRUE(fs::exists(dir / name)) << name;
  }
  std::ifstream in(dir / "control.csv");
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header,
            "log_time_ns,lambda,position_m_0,position_m_1,position_m_2,state,velocity_mps_0,"
            "velocity_mps_1,velocity_mps_2,velocity_sp_mps_0,velocity_sp_mps_1,velocity_sp_mps_2");
  EXPECT_EQ(first.substr(0, first.find(',')), "1700000000000000000");
  std::size_t rows = 1;
  for (std::string line; std::getline(in, line);)
    ++rows;
  EXPECT_EQ(rows, 300U);
  // The TOML text's newline is quoted.
  std::ifstream config(dir / "config.csv");
  const std::string all((std::istreambuf_iterator<char>(config)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("\"[localization]\nmin_inliers = 25\n\""), std::string::npos) << all;
  fs::remove_all(dir);
  fs::remove(file);
}

TEST(LogCli, PlotWritesTheFiguresAndTheTopViewWithAnArena) {
  const fs::path file = write("plot.mcap", flight(true));
  const fs::path dir = scratch("plot");
  const CliRun r = run("log plot " + file.string() + " -o " + dir.string() + " --arena " +
                       FBPF_SOURCE_DIR "/config/arenas/paper.toml");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* name : {"inliers.png", "velocity.png", "lambda.png", "top_view.png"}) {
    EXPECT_GT(fs::exists(dir / name) ? fs::file_size(dir / name) : 0U, 1000U) << name;
  }
  fs::remove_all(dir);
  fs::remove(file);
}

TEST(LogCli, BadFilesAreClearErrors) {
  const fs::path text = scratch("not.mcap");
  std::ofstream(text) << "hello";
  CliRun r = run("log info " + text.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find(text.string() + ": not an MCAP file"), std::string::npos) << r.out;
  auto bytes = flight(true);
  bytes[bytes.size() / 2] ^= 0x55;  // inside a chunk's records
  const fs::path damaged = write("damaged.mcap", bytes);
  r = run("log info " + damaged.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("CRC"), std::string::npos) << r.out;
  r = run("log info");
  EXPECT_NE(r.status, 0) << r.out;  // usage: CLI11's code, as every fbpf subcommand
  fs::remove(text);
  fs::remove(damaged);
}

}  // namespace
