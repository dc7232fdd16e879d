// Trace buffer and its Chrome trace-event JSON export; the RT event log and its drain.
#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "core/rt/event_log.hpp"
#include "core/rt/trace_buffer.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/platform/event_drain.hpp"
#include "drivers/platform/trace_scope.hpp"

namespace {

using fbpf::core::rt::EventLog;
using fbpf::core::rt::TraceBuffer;
using fbpf::core::rt::TraceKind;
using fbpf::core::rt::TraceTrack;
using fbpf::core::rt::write_chrome_trace;
using fbpf::drivers::platform::EventCatalog;
using fbpf::drivers::platform::EventDrain;
using fbpf::drivers::platform::TraceScope;
using nlohmann::json;

TEST(TraceBuffer, KeepsTheNewestEventsAndCountsTheOverwritten) {
  TraceBuffer trace(4);
  for (int i = 0; i < 10; ++i) {
    trace.instant("tick", i * 1000, i);
  }
  EXPECT_EQ(trace.recorded(), 10U);
  EXPECT_EQ(trace.overwritten(), 6U);
  const auto events = trace.snapshot();
  ASSERT_EQ(events.size(), 4U);
  for (std::size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].index, 6 + i);
    EXPECT_EQ(events[i].arg, static_cast<std::int64_t>(6 + i));
    EXPECT_EQ(events[i].kind, TraceKind::kInstant);
    EXPECT_STREQ(events[i].name, "tick");
  }
}

TEST(TraceBuffer, DisabledRecordsNothing) {
  TraceBuffer trace(8);
  trace.set_enabled(false);
  trace.slice("work", 0, 10);
  { TraceScope scope(&trace, "scoped"); }
  EXPECT_EQ(trace.recorded(), 0U);
  trace.set_enabled(true);
  { TraceScope scope(&trace, "scoped", 5); }
  { TraceScope null_scope(nullptr, "nowhere"); }
  ASSERT_EQ(trace.recorded(), 1U);
  const auto e = trace.snapshot().at(0);
  EXPECT_STREQ(e.name, "scoped");
  EXPECT_GE(e.dur_ns, 0);
  EXPECT_EQ(e.arg, 5);
}

json export_json(const std::vector<TraceTrack>& tracks, fbpf::core::rt::TraceExportStats* stats) {
  std::ostringstream out;
  const auto s = write_chrome_trace(out, tracks);
  if (stats != nullptr) {
    *stats = s;
  }
  return json::parse(out.str());
}

// Every pair of "X" slices on one tid is disjoint or nested: what Perfetto needs to draw them.
void expect_nested_per_thread(const json& events) {
  std::map<int, std::vector<std::pair<double, double>>> by_tid;
  for (const auto& e : events) {
    if (e["ph"] == "X") {
      const double ts = e["ts"];
      const double dur = e["dur"];
      by_tid[e["tid"].get<int>()].emplace_back(ts, ts + dur);
    }
  }
  for (const auto& [tid, slices] : by_tid) {
    for (const auto& a : slices) {
      for (const auto& b : slices) {
        const bool disjoint = a.second <= b.first || b.second <= a.first;
        const bool a_in_b = b.first <= a.first && a.second <= b.second;
        const bool b_in_a = a.first <= b.first && b.second <= a.second;
        EXPECT_TRUE(disjoint || a_in_b || b_in_a) << "tid " << tid << " overlaps partially";
      }
    }
  }
}

TEST(ChromeTrace, ExportsTracksSlicesInstantsAndFlowsPerfettoCanRead) {
  // A frame followed from capture to vision to control, each stage a slice with a child.
  TraceBuffer capture(64);
  TraceBuffer vision(64);
  TraceBuffer control(64);
  const std::int64_t t0 = 1'000'000'000;  // 1 s
  capture.flow_begin("frame", 42, t0 + 500);
  capture.slice("dqbuf", t0 + 100, t0 + 400);
  capture.slice("capture", t0, t0 + 1'000, 42);
  vision.flow_step("frame", 42, t0 + 2'500);
  vision.slice("lk", t0 + 2'100, t0 + 2'900);
  vision.slice("detect", t0 + 3'000, t0 + 3'500);
  vision.slice("vision", t0 + 2'000, t0 + 4'000, 42);
  control.instant("setpoint", t0 + 5'500, 7);
  control.flow_end("frame", 42, t0 + 5'200);
  control.slice("control", t0 + 5'000, t0 + 6'000);
  control.slice("bad", t0 + 5'900, t0 + 6'100);  // overlaps "control" partially: dropped
  const std::vector<TraceTrack> tracks{
      {"capture", 11, &capture}, {"vision", 12, &vision}, {"control", 13, &control}};

  fbpf::core::rt::TraceExportStats stats;
  const json doc = export_json(tracks, &stats);
  EXPECT_EQ(stats.unnested_dropped, 1U);
  EXPECT_EQ(stats.events, 10U);
  const auto& events = doc.at("traceEvents");
  ASSERT_TRUE(events.is_array());

  std::map<int, std::string> thread_names;
  std::map<std::string, json> slices;
  std::vector<json> flows;
  for (const auto& e : events) {
    ASSERT_TRUE(e.contains("ph") && e.contains("pid") && e.contains("tid") && e.contains("name"));
    if (e["ph"] == "M" && e["name"] == "thread_name") {
      thread_names[e["tid"].get<int>()] = e["args"]["name"];
    } else if (e["ph"] == "X") {
      slices[e["name"]] = e;
    } else if (e["ph"] == "s" || e["ph"] == "t" || e["ph"] == "f") {
      flows.push_back(e);
    }
  }
  EXPECT_EQ(thread_names[11], "capture");
  EXPECT_EQ(thread_names[13], "control");
  EXPECT_EQ(slices.count("bad"), 0U);
  ASSERT_EQ(slices.count("capture"), 1U);
  EXPECT_DOUBLE_EQ(slices["capture"]["ts"].get<double>(), 1'000'000.0) << "µs";
  EXPECT_DOUBLE_EQ(slices["capture"]["dur"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(slices["dqbuf"]["ts"].get<double>(), 1'000'000.1) << "ns kept as decimals";
  EXPECT_EQ(slices["vision"]["args"]["arg"], 42);
  EXPECT_EQ(slices["lk"]["tid"], 12);
  expect_nested_per_thread(events);

  // One flow, three threads, each event inside a slice of its own thread.
  ASSERT_EQ(flows.size(), 3U);
  std::set<int> flow_tids;
  for (const auto& f : flows) {
    EXPECT_EQ(f["id"], 42);
    EXPECT_EQ(f["bp"], "e");
    flow_tids.insert(f["tid"].get<int>());
    bool enclosed = false;
    for (const auto& [name, s] : slices) {
      const double ts = s["ts"];
      enclosed |= s["tid"] == f["tid"] && ts <= f["ts"].get<double>() &&
                  f["ts"].get<double>() <= ts + s["dur"].get<double>();
    }
    EXPECT_TRUE(enclosed) << f.dump();
  }
  EXPECT_EQ(flow_tids.size(), 3U);
}

TEST(ChromeTrace, EscapesNamesAndWritesEmptyTracks) {
  TraceBuffer trace(4);
  trace.instant("say \"hi\"\\\n", 1000);
  const json doc = export_json({{"odd \"thread\"", 1, &trace}, {"empty", 2, nullptr}}, nullptr);
  bool found = false;
  for (const auto& e : doc["traceEvents"]) {
    found |= e["name"] == "say \"hi\"\\\n";
  }
  EXPECT_TRUE(found);
}

TEST(ChromeTrace, WritesDrainedEventsOfATrackWithoutABuffer) {
  TraceBuffer trace(8);
  trace.slice("step", 1000, 5000, 7);
  trace.flow_end("frame", 3, 2000);
  const std::vector<fbpf::core::rt::TraceEvent> drained = trace.snapshot();
  EXPECT_EQ(trace.snapshot(1).size(), 1U);  // a drain that took the first event already
  EXPECT_TRUE(trace.snapshot(2).empty());
  TraceTrack track{"control", 4, nullptr};
  track.events = &drained;
  std::ostringstream out;
  const auto stats = write_chrome_trace(out, std::span<const TraceTrack>(&track, 1));
  EXPECT_EQ(stats.events, 2U);
  const json doc = json::parse(out.str());
  std::set<std::string> phases;
  for (const auto& e : doc["traceEvents"]) {
    phases.insert(e["ph"].get<std::string>());
  }
  EXPECT_EQ(phases, (std::set<std::string>{"M", "X", "f"}));
}

TEST(ChromeTrace, ScopesNestByConstruction) {
  TraceBuffer trace(256);
  for (int i = 0; i < 20; ++i) {
    TraceScope outer(&trace, "outer", i);
    {
      TraceScope inner(&trace, "inner");
      TraceScope innermost(&trace, "innermost");
    }
    TraceScope second(&trace, "second");
  }
  fbpf::core::rt::TraceExportStats stats;
  const json doc = export_json({{"t", 1, &trace}}, &stats);
  EXPECT_EQ(stats.unnested_dropped, 0U);
  EXPECT_EQ(stats.events, 80U);
  expect_nested_per_thread(doc["traceEvents"]);
}

// ---------------------------------------------------------------------------------------------

struct CapturedLogger {
  std::ostringstream text;
  std::shared_ptr<spdlog::logger> logger;
  CapturedLogger() {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text);
    sink->set_pattern("%l %v");
    logger = std::make_shared<spdlog::logger>("rt-test", sink);
    logger->set_level(spdlog::level::trace);
  }
};

constexpr std::uint32_t kOverrun = 1;
constexpr std::uint32_t kPose = 2;
constexpr std::uint32_t kSilent = 3;

EventCatalog test_catalog() {
  EventCatalog catalog;
  EXPECT_TRUE(catalog.add(kOverrun, spdlog::level::warn, "overrun in cycle {} by {} ns", "ui"));
  EXPECT_TRUE(catalog.add(kPose, spdlog::level::info, "pose x={:.3f} y={:.3f} valid={}", "ffu"));
  EXPECT_TRUE(catalog.add(kSilent, spdlog::level::trace, "no arguments", ""));
  return catalog;
}

TEST(EventCatalog, RejectsDuplicatesBadKindsAndBadFormats) {
  EventCatalog catalog = test_catalog();
  auto dup = catalog.add(kOverrun, spdlog::level::info, "x", "");
  ASSERT_FALSE(dup);
  EXPECT_EQ(dup.error().field, "id");
  auto kinds = catalog.add(10, spdlog::level::info, "{}", "s");
  ASSERT_FALSE(kinds);
  EXPECT_NE(kinds.error().message.find("'s'"), std::string::npos);
  auto many = catalog.add(11, spdlog::level::info, "{}", "iiiii");
  ASSERT_FALSE(many);
  auto bad = catalog.add(12, spdlog::level::info, "value {} and {}", "i");
  ASSERT_FALSE(bad) << "two placeholders, one argument";
  EXPECT_EQ(bad.error().field, "format");
  auto bad_spec = catalog.add(13, spdlog::level::info, "{:.3f}", "i");
  EXPECT_FALSE(bad_spec) << "a float spec on an integer";
  EXPECT_EQ(catalog.find(12), nullptr);
  ASSERT_NE(catalog.find(kPose), nullptr);
}

// One thread's log drained into a captured logger.
struct DrainRig {
  EventCatalog catalog = test_catalog();
  CapturedLogger captured;
  EventLog log;
  EventDrain drain{catalog, captured.logger};
  DrainRig(const char* thread, std::size_t capacity) : log(capacity) {
    drain.add_source(thread, log);
  }
};

TEST(EventLog, DrainFormatsRecordsWithTheirTypesAndThreadName) {
  DrainRig rig("control", 16);
  auto& [catalog, captured, control, drain] = rig;
  EXPECT_TRUE(control.log(kOverrun, 100, std::uint64_t{17}, std::int64_t{-250}));
  EXPECT_TRUE(control.log(kPose, 200, 1.25, -0.5, 1U));
  EXPECT_TRUE(control.log(kSilent, 300));
  EXPECT_EQ(drain.drain(), 3U);
  const std::string text = captured.text.str();
  EXPECT_NE(text.find("warning [control] overrun in cycle 17 by -250 ns"), std::string::npos)
      << text;
  EXPECT_NE(text.find("info [control] pose x=1.250 y=-0.500 valid=1"), std::string::npos) << text;
  EXPECT_NE(text.find("trace [control] no arguments"), std::string::npos) << text;
  EXPECT_EQ(drain.drain(), 0U) << "nothing pending";
}

TEST(EventLog, DropsWhenFullAndTheDrainReportsThemOnce) {
  DrainRig rig("radio", 4);
  auto& [catalog, captured, radio, drain] = rig;
  int accepted = 0;
  for (int i = 0; i < 10; ++i) {
    accepted += radio.log(kSilent, i) ? 1 : 0;
  }
  EXPECT_EQ(accepted, 4);
  EXPECT_EQ(radio.dropped(), 6U);
  EXPECT_EQ(drain.drain(), 4U);
  EXPECT_EQ(drain.dropped_reported(), 6U);
  EXPECT_NE(captured.text.str().find("[radio] 6 RT log records dropped (ring full), 6 in total"),
            std::string::npos)
      << captured.text.str();
  captured.text.str("");
  drain.drain();
  EXPECT_EQ(captured.text.str().find("dropped"), std::string::npos) << "reported once";
}

TEST(EventLog, UnknownIdsAndWrongArgumentCountsAreReportedNotThrown) {
  DrainRig rig("vision", 8);
  auto& [catalog, captured, log, drain] = rig;
  EXPECT_TRUE(log.log(999, 0, 1, 2));
  EXPECT_TRUE(log.log(kOverrun, 0, 5U));  // one argument short
  EXPECT_EQ(drain.drain(), 2U);
  EXPECT_EQ(drain.unknown_events(), 1U);
  const std::string text = captured.text.str();
  EXPECT_NE(text.find("error [vision] unknown RT event id 999 (args 0x1 0x2 0x0 0x0)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("cannot format"), std::string::npos) << text;
}

TEST(EventLog, LinesCarryTheRecordsOwnTime) {
  DrainRig rig("x", 4);
  auto& [catalog, captured, log, drain] = rig;
  captured.logger->sinks().at(0)->set_pattern("%Y-%m-%d %v");
  const auto& text = captured.text;
  // Stamped with the monotonic clock, shown on the wall clock: today's date, not 1970.
  EXPECT_TRUE(log.log(kSilent, fbpf::drivers::platform::now_ns()));
  drain.drain();
  EXPECT_EQ(text.str().find("1970"), std::string::npos) << text.str();
}

}  // namespace
