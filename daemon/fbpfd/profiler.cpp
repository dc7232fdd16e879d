#include "daemon/fbpfd/profiler.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fbpf::daemon {

namespace {

using nlohmann::json;

// A session's trace memory: beyond it events are dropped, counted (about 56 MB).
constexpr std::size_t kMaxDrainedEvents = 1'000'000;

constexpr std::array<StageInfo, kStageCount> kStages = {{
    {"capture.kernel", "vision", "kernel buffer stamp -> dequeued (capture thread)"},
    {"capture.queue", "vision", "dequeued -> taken by the vision thread"},
    {"vision", "vision", "taken -> result published"},
    {"vision.track", "vision", "pyramid + LK forward/backward"},
    {"vision.model", "vision", "undistortion + inlier test"},
    {"vision.detect", "vision", "Shi-Tomasi + selection"},
    {"control.wake", "control", "wake-up latency (woke - deadline)"},
    {"control.step", "control", "woke -> setpoint published"},
    {"control.frame_to_setpoint", "control", "frame stamp -> first setpoint from it published"},
    {"radio.publish_to_sent", "radio", "setpoint published -> exchange done"},
    {"radio.exchange", "radio", "one setpoint exchange (bulk OUT + ack, or UDP send)"},
    {"mocap.system", "control", "Motive's system latency (reported)"},
    {"mocap.software", "control", "Motive's software latency (reported)"},
    {"mocap.arrival_to_control", "control", "datagram arrival -> taken by the control tick"},
    {"e2e.frame", "radio", "frame stamp -> first setpoint from it sent"},
    {"e2e.mocap", "radio", "mocap mid-exposure -> first setpoint that used it sent"},
}};

double us(std::int64_t ns) {
  return std::round(static_cast<double>(ns) / 10.0) / 100.0;  // µs, two decimals
}

json stage_row(const StageInfo& info, const core::rt::LatencyHistogram* h) {
  const core::rt::LatencySummary s = h != nullptr ? h->summary() : core::rt::LatencySummary{};
  return {{"stage", info.name},     {"thread", info.thread},
          {"what", info.what},      {"count", s.count},
          {"p50_us", us(s.p50_ns)}, {"p90_us", us(s.p90_ns)},
          {"p99_us", us(s.p99_ns)}, {"p999_us", us(s.p999_ns)},
          {"max_us", us(s.max_ns)}, {"mean_us", std::round(s.mean_ns / 10.0) / 100.0}};
}

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale,
              const cv::Scalar& colour = {20, 20, 20}) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

std::string short_us(double v_us) {
  char text[32];
  if (v_us >= 1000.0) {
    std::snprintf(text, sizeof text, "%.2f ms", v_us / 1000.0);
  } else {
    std::snprintf(text, sizeof text, "%.0f us", v_us);
  }
  return text;
}

// One stage's distribution: the cumulative fraction over a logarithmic latency axis (1 µs to
// 100 ms), with p50, p99 and max marked.
cv::Mat cdf_panel(const StageInfo& info, const core::rt::LatencyHistogram* h) {
  constexpr int kW = 420;
  constexpr int kH = 180;
  constexpr int kLeft = 40;
  constexpr int kTop = 34;
  constexpr int kPw = kW - kLeft - 30;
  constexpr int kPh = kH - kTop - 30;
  constexpr double kLogMin = 0.0;  // 1 µs
  constexpr double kLogMax = 5.0;  // 100 ms
  cv::Mat panel(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto px = [&](double v_us, double fraction) {
    const double lx = std::clamp(std::log10(std::max(v_us, 1.0)), kLogMin, kLogMax);
    return cv::Point(
        kLeft + static_cast<int>(std::lround(kPw * (lx - kLogMin) / (kLogMax - kLogMin))),
        kTop + kPh - static_cast<int>(std::lround(kPh * fraction)));
  };
  cv::rectangle(panel, {kLeft, kTop}, {kLeft + kPw, kTop + kPh}, {120, 120, 120});
  const char* ticks[] = {"1us", "10us", "100us", "1ms", "10ms", "100ms"};
  for (int d = 0; d <= 5; ++d) {
    const double v = std::pow(10.0, d);
    cv::line(panel, px(v, 0.0), px(v, 1.0), {235, 235, 235});
    put_text(panel, ticks[d], px(v, 0.0) + cv::Point(-14, 16), 0.35);
  }
  put_text(panel, "1", px(1.0, 1.0) + cv::Point(-14, 4), 0.35);
  put_text(panel, "0", px(1.0, 0.0) + cv::Point(-14, 4), 0.35);
  const std::uint64_t count = h != nullptr ? h->count() : 0;
  std::string title = std::string(info.name) + "  (" + std::to_string(count) + ")";
  if (count == 0) {
    put_text(panel, title + "  no records", {8, 20}, 0.45, {60, 60, 200});
    return panel;
  }
  const core::rt::LatencySummary s = h->summary();
  cv::Point last = px(static_cast<double>(s.min_ns) / 1e3, 0.0);
  for (int i = 1; i <= 400; ++i) {
    const double q = static_cast<double>(i) / 400.0;
    const cv::Point p = px(static_cast<double>(h->quantile_ns(q)) / 1e3, q);
    cv::line(panel, last, {p.x, last.y}, {150, 110, 30}, 2, cv::LINE_AA);
    cv::line(panel, {p.x, last.y}, p, {150, 110, 30}, 2, cv::LINE_AA);
    last = p;
  }
  const auto mark = [&](double v_us, const cv::Scalar& colour) {
    cv::line(panel, px(v_us, 0.0), px(v_us, 1.0), colour, 1, cv::LINE_AA);
  };
  mark(static_cast<double>(s.p50_ns) / 1e3, {40, 160, 40});
  mark(static_cast<double>(s.p99_ns) / 1e3, {40, 120, 230});
  mark(static_cast<double>(s.max_ns) / 1e3, {60, 60, 200});
  put_text(panel, title, {8, 16}, 0.45);
  put_text(panel,
           "p50 " + short_us(static_cast<double>(s.p50_ns) / 1e3) + "   p99 " +
               short_us(static_cast<double>(s.p99_ns) / 1e3) + "   max " +
               short_us(static_cast<double>(s.max_ns) / 1e3),
           {8, 30}, 0.38, {90, 90, 90});
  return panel;
}

}  // namespace

const StageInfo& stage_info(Stage stage) {
  return kStages.at(static_cast<std::size_t>(stage));
}

Profiler::Profiler(std::size_t trace_capacity)
    : capture_trace(trace_capacity),
      vision_trace(trace_capacity),
      control_trace(trace_capacity),
      mocap_trace(trace_capacity),
      radio_trace(trace_capacity) {
  for (auto& h : stages_) {
    h.bind(&session_);
  }
  for (core::rt::SessionHistogram* h :
       {&radio.publish_to_sent, &radio.exchange, &radio.frame_to_sent, &radio.mocap_to_sent}) {
    h->bind(&session_);
  }
  radio.trace = &radio_trace;
  drained_ = {{{&capture_trace, "capture"},
               {&vision_trace, "vision"},
               {&control_trace, "control"},
               {&mocap_trace, "mocap"},
               {&radio_trace, "radio"}}};
  for (Drained& t : drained_) {
    t.buffer->set_enabled(false);
  }
}

template <class Self>
auto& Profiler::stage_of(Self& self, Stage stage) {
  switch (stage) {
    case Stage::kRadioPublish:
      return self.radio.publish_to_sent;
    case Stage::kRadioExchange:
      return self.radio.exchange;
    case Stage::kE2eFrame:
      return self.radio.frame_to_sent;
    case Stage::kE2eMocap:
      return self.radio.mocap_to_sent;
    default:
      return self.stages_.at(static_cast<std::size_t>(stage));
  }
}

core::rt::SessionHistogram& Profiler::at(Stage stage) {
  return stage_of(*this, stage);
}

const core::rt::SessionHistogram& Profiler::at(Stage stage) const {
  return stage_of(*this, stage);
}

bool Profiler::active() const {
  const std::scoped_lock lock(mutex_);
  return active_;
}

Expected<json> Profiler::start(const std::filesystem::path& dir, std::uint64_t overruns_now,
                               std::int64_t now_ns) {
  const std::scoped_lock lock(mutex_);
  if (active_) {
    return make_error("a profile is already running (into " + dir_.string() +
                      "); `fbpfctl profile stop` ends it");
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return make_error(dir.string() + ": cannot create the profile directory: " +
                      (ec ? ec.message() : "not a directory"));
  }
  active_ = true;
  dir_ = dir;
  start_ns_ = now_ns;
  end_ns_ = 0;
  overruns_start_ = overruns_now;
  trace_dropped_ = 0;
  for (Drained& t : drained_) {
    t.events.clear();
    t.lost = 0;
    t.next_index = t.buffer->recorded();
  }
  // Release: an owner that sees the new session also sees nothing older needs keeping.
  session_.fetch_add(1, std::memory_order_acq_rel);
  for (Drained& t : drained_) {
    t.buffer->set_enabled(true);
  }
  tracing_.store(true, std::memory_order_relaxed);
  return json{{"profiling", true}, {"dir", dir_.string()}};
}

void Profiler::drain() {
  const std::scoped_lock lock(mutex_);
  if (active_) {
    drain_locked();
  }
}

void Profiler::drain_locked() {
  std::size_t total = 0;
  for (const Drained& t : drained_) {
    total += t.events.size();
  }
  for (Drained& t : drained_) {
    const std::uint64_t head = t.buffer->recorded();
    if (head <= t.next_index) {
      continue;
    }
    std::vector<core::rt::TraceEvent> fresh = t.buffer->snapshot(t.next_index);
    const std::uint64_t first = fresh.empty() ? head : fresh.front().index;
    t.lost += first - t.next_index;
    for (const core::rt::TraceEvent& e : fresh) {
      if (total >= kMaxDrainedEvents) {
        ++trace_dropped_;
        continue;
      }
      t.events.push_back(e);
      ++total;
    }
    t.next_index = fresh.empty() ? head : fresh.back().index + 1;
  }
}

json Profiler::table(std::uint64_t overruns_now, std::int64_t now_ns) const {
  const std::uint64_t session = session_.load(std::memory_order_acquire);
  json rows = json::array();
  for (int i = 0; i < kStageCount; ++i) {
    const Stage stage = static_cast<Stage>(i);
    rows.push_back(stage_row(stage_info(stage), at(stage).of_session(session)));
  }
  const std::int64_t end = active_ || end_ns_ == 0 ? now_ns : end_ns_;
  const std::uint64_t overruns_end = active_ || end_ns_ == 0 ? overruns_now : overruns_end_;
  return {{"session", session},
          {"active", active_},
          {"duration_s", std::round(static_cast<double>(end - start_ns_) / 1e6) / 1e3},
          {"control_overruns", overruns_end - overruns_start_},
          {"stages", rows}};
}

Expected<json> Profiler::write_files(std::uint64_t overruns_now, std::int64_t now_ns) {
  drain_locked();
  json out = table(overruns_now, now_ns);
  const std::filesystem::path table_path = dir_ / "latency.json";
  const std::filesystem::path trace_path = dir_ / "trace.json";
  const std::filesystem::path png_path = dir_ / "latency.png";
  // The trace: one track per writer, tids in pipeline order.
  std::vector<core::rt::TraceTrack> tracks;
  std::uint64_t lost = 0;
  int tid = 1;
  for (const Drained& t : drained_) {
    core::rt::TraceTrack track{t.thread, tid++, nullptr};
    track.events = &t.events;
    tracks.push_back(track);
    lost += t.lost;
  }
  {
    std::ofstream trace(trace_path);
    if (!trace) {
      return make_error(trace_path.string() + ": cannot write the trace");
    }
    const core::rt::TraceExportStats stats = core::rt::write_chrome_trace(trace, tracks);
    trace.flush();
    if (!trace) {
      return make_error(trace_path.string() + ": write failed");
    }
    out["trace"] = {{"events", stats.events},
                    {"lost", lost},
                    {"dropped", trace_dropped_},
                    {"unnested_dropped", stats.unnested_dropped}};
  }
  // The distributions: one panel a stage, two columns.
  constexpr int kColumns = 2;
  std::vector<cv::Mat> panels;
  const std::uint64_t session = session_.load(std::memory_order_acquire);
  for (int i = 0; i < kStageCount; ++i) {
    const Stage stage = static_cast<Stage>(i);
    panels.push_back(cdf_panel(stage_info(stage), at(stage).of_session(session)));
  }
  const int rows = (kStageCount + kColumns - 1) / kColumns;
  cv::Mat figure(rows * panels[0].rows, kColumns * panels[0].cols, CV_8UC3,
                 cv::Scalar(255, 255, 255));
  for (int i = 0; i < kStageCount; ++i) {
    const cv::Mat& panel = panels[static_cast<std::size_t>(i)];
    panel.copyTo(figure(cv::Rect((i % kColumns) * panel.cols, (i / kColumns) * panel.rows,
                                 panel.cols, panel.rows)));
  }
  if (!cv::imwrite(png_path.string(), figure)) {
    return make_error(png_path.string() + ": cannot write the figure");
  }
  out["files"] = {{"table", table_path.string()},
                  {"trace", trace_path.string()},
                  {"figure", png_path.string()}};
  std::ofstream table_file(table_path);
  table_file << out.dump(2) << '\n';
  table_file.flush();
  if (!table_file) {
    return make_error(table_path.string() + ": cannot write the table");
  }
  return out;
}

Expected<json> Profiler::stop(std::uint64_t overruns_now, std::int64_t now_ns) {
  const std::scoped_lock lock(mutex_);
  if (!active_) {
    return make_error("no profile is running; `fbpfctl profile start` starts one");
  }
  tracing_.store(false, std::memory_order_relaxed);
  for (Drained& t : drained_) {
    t.buffer->set_enabled(false);
  }
  active_ = false;
  end_ns_ = now_ns;
  overruns_end_ = overruns_now;
  return write_files(overruns_now, now_ns);
}

Expected<json> Profiler::report(std::uint64_t overruns_now, std::int64_t now_ns) {
  const std::scoped_lock lock(mutex_);
  if (dir_.empty()) {
    return table(overruns_now, now_ns);  // no session yet: the run so far, no files
  }
  return write_files(overruns_now, now_ns);
}

}  // namespace fbpf::daemon
