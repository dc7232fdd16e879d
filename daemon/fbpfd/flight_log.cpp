// The flight log's writer on the log thread (daemon/fbpfd/flight_log.hpp; docs/flight-log.md):
// the topics, their JSON Schemas, the per-flight file. JSON is formatted into one reused buffer
// and the MCAP writer reuses its own, so a message costs no allocation once both have grown.
#include "daemon/fbpfd/flight_log.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <sstream>

#include <fcntl.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "core/log/mcap_writer.hpp"
#include "daemon/common/flight_log_topics.hpp"
#include "daemon/fbpfd/daemon_state.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::daemon {

namespace {

namespace control = core::control;
namespace log = core::log;
using nlohmann::json;
using namespace flightlog;  // NOLINT(google-build-using-namespace): the topic names

constexpr std::int64_t kLinkPeriodNs = core::kNsPerS;
constexpr std::size_t kJsonReserveBytes = 4096;
// Commands this much older than the take-off that opens a file are not the flight's.
constexpr std::int64_t kHeldCommandNs = 2 * core::kNsPerS;

// One JSON object at a time, into a buffer that keeps its capacity. Non-finite numbers are
// written as null (JSON has no NaN).
class JsonOut {
 public:
  JsonOut() { buf_.reserve(kJsonReserveBytes); }
  void begin() {
    buf_.clear();
    buf_.push_back('{');
    first_ = true;
  }
  std::string_view end() {
    buf_.push_back('}');
    return {buf_.data(), buf_.size()};
  }
  void num(std::string_view k, double v) {
    key(k);
    number(v);
  }
  void integer(std::string_view k, std::int64_t v) {
    key(k);
    fmt::format_to(std::back_inserter(buf_), "{}", v);
  }
  void uinteger(std::string_view k, std::uint64_t v) {
    key(k);
    fmt::format_to(std::back_inserter(buf_), "{}", v);
  }
  void boolean(std::string_view k, bool v) {
    key(k);
    put(v ? "true" : "false");
  }
  void str(std::string_view k, std::string_view v) {
    key(k);
    string(v);
  }
  void vec(std::string_view k, const double* v, int n) {
    key(k);
    buf_.push_back('[');
    for (int i = 0; i < n; ++i) {
      if (i > 0) {
        buf_.push_back(',');
      }
      number(v[i]);
    }
    buf_.push_back(']');
  }
  // A JSON array of the failsafes' names.
  void failsafes(std::string_view k, std::uint32_t bits) {
    key(k);
    buf_.push_back('[');
    bool first = true;
    for (std::size_t i = 0; i < control::kFailsafeCount; ++i) {
      const auto f = static_cast<control::Failsafe>(i);
      if ((bits & control::failsafe_bit(f)) != 0) {
        if (!first) {
          buf_.push_back(',');
        }
        first = false;
        string(control::to_string(f));
      }
    }
    buf_.push_back(']');
  }

 private:
  void key(std::string_view k) {
    if (!first_) {
      buf_.push_back(',');
    }
    first_ = false;
    string(k);
    buf_.push_back(':');
  }
  void number(double v) {
    if (std::isfinite(v)) {
      fmt::format_to(std::back_inserter(buf_), "{}", v);
    } else {
      put("null");
    }
  }
  void put(std::string_view s) { buf_.append(s.data(), s.data() + s.size()); }
  void string(std::string_view s) {
    buf_.push_back('"');
    for (const char c : s) {
      if (c == '"' || c == '\\') {
        buf_.push_back('\\');
        buf_.push_back(c);
      } else if (static_cast<unsigned char>(c) < 0x20) {
        fmt::format_to(std::back_inserter(buf_), "\\u{:04x}", static_cast<unsigned>(c));
      } else {
        buf_.push_back(c);
      }
    }
    buf_.push_back('"');
  }
  fmt::memory_buffer buf_;
  bool first_ = true;
};

std::string file_name_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "flight-%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

std::int64_t wall_offset_ns() {
  timespec real{};
  clock_gettime(CLOCK_REALTIME, &real);
  const std::int64_t mono = drivers::platform::now_ns();
  return real.tv_sec * core::kNsPerS + real.tv_nsec - mono;
}

}  // namespace

class FlightLog {
 public:
  FlightLog(std::filesystem::path dir, json config)
      : dir_(std::move(dir)), config_(std::move(config)) {}

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] bool open() const { return writer_ != nullptr; }

  void sample(const FlightSample& s) {
    bool takeoff = false;
    for (std::size_t i = 0; i < s.event_count; ++i) {
      const control::Event& e = s.events[i];
      takeoff = takeoff || (e.kind == control::EventKind::kCommandAccepted &&
                            e.command == control::CommandKind::kTakeOff);
    }
    if (!open() && (takeoff || control::airborne(s.snapshot.state))) {
      start(s.snapshot.t_ns);
    }
    if (!open()) {
      return;
    }
    write_sample(s);
    if (s.snapshot.state != control::FlightState::kIdle &&
        s.snapshot.state != control::FlightState::kEmergency) {
      active_ = true;
    } else if (active_ || !takeoff) {
      finish(s.snapshot.t_ns, control::to_string(s.snapshot.state), last_reason_);
    }
  }

  void command(const OperatorCommand& c) {
    if (!open()) {
      // The take-off command comes before the step that accepts it opens the file: the last
      // few are held for the next file.
      held_[held_next_++ % held_.size()] = c;
      return;
    }
    namespace command = core::proto::command;
    json_.begin();
    json_.integer("t_ns", c.t_ns);
    json_.str("command", command::command_name(c.kind));
    json_.uinteger("uid", c.uid);
    json_.integer("pid", c.pid);
    json_.uinteger("command_id", c.command_id);
    if (c.kind == command::CommandKind::kGoTo) {
      json_.num("x_m", c.x_m);
      json_.num("y_m", c.y_m);
    }
    if (c.has_z) {
      json_.num("z_m", c.z_m);
    }
    if (c.has_height) {
      json_.num("height_m", c.height_m);
    }
    if (c.kind == command::CommandKind::kSet) {
      json_.str("key", std::string_view(c.key.data()));
      json_.num("value", c.value);
    }
    put(kCommand, c.t_ns);
  }

  void link(const DaemonCore& d, std::int64_t now) {
    if (!open() || now - last_link_ns_ < kLinkPeriodNs) {
      return;
    }
    last_link_ns_ = now;
    json_.begin();
    json_.integer("t_ns", now);
    drivers::radio::RadioWorker* radio = d.radio_ptr.load(std::memory_order_acquire);
    json_.boolean("connected", radio != nullptr);
    if (radio != nullptr) {
      const drivers::radio::LinkStatus s = radio->status();
      json_.uinteger("setpoints_sent", s.setpoints_sent);
      json_.uinteger("setpoints_dropped", s.setpoints_dropped);
      json_.uinteger("poses_sent", s.poses_sent);
      json_.uinteger("packets_sent", s.packets_sent);
      json_.uinteger("packets_dropped", s.packets_dropped);
      json_.integer("setpoint_age_ns", s.setpoint_age_ns);
    }
    Rates r;
    {
      const std::scoped_lock lock(d.devices_mutex);
      r = d.rates;
    }
    json_.num("control_hz", r.control_hz);
    json_.num("vision_hz", r.vision_hz);
    json_.num("camera_hz", r.camera_hz);
    json_.num("mocap_hz", r.mocap_hz);
    json_.num("setpoints_hz", r.setpoints_hz);
    put(kLink, now);
  }

  // Closes a chunk that has been open long enough and writes what is ready.
  void turn(std::int64_t now) {
    if (!open()) {
      return;
    }
    if (writer_->chunk_open() && now - chunk_opened_ns_ >= kChunkPeriodNs) {
      writer_->close_chunk();
    }
    flush();
  }

  void finish(std::int64_t t_ns, const char* outcome, const char* reason) {
    if (!open()) {
      return;
    }
    json_.begin();
    json_.integer("t_ns", t_ns);
    json_.str("outcome", outcome);
    json_.str("reason", reason);
    json_.num("duration_s", static_cast<double>(t_ns - start_ns_) / 1e9);
    json_.uinteger("navigations", navigations_);
    json_.uinteger("goals_reached", goals_reached_);
    json_.failsafes("failsafes_raised", failsafes_raised_);
    json_.uinteger("samples_dropped", status_.samples_dropped - dropped_at_start_);
    json_.uinteger("commands_dropped", status_.commands_dropped - commands_dropped_at_start_);
    put(kFlight, t_ns);
    writer_->finish();
    flush();
    ::close(fd_);
    fd_ = -1;
    spdlog::info("flight log {}: {} messages, {} bytes ({})", status_.file, status_.messages,
                 status_.bytes, outcome);
    writer_.reset();
    status_.recording = false;
  }

  FlightLogStatus& status() { return status_; }

 private:
  void start(std::int64_t t_ns) {
    std::string base = file_name_now();
    std::filesystem::path path = dir_ / (base + ".mcap");
    int fd = -1;
    for (int n = 2; n < 100; ++n) {
      fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
      if (fd >= 0 || errno != EEXIST) {
        break;
      }
      path = dir_ / (base + "-" + std::to_string(n) + ".mcap");
    }
    if (fd < 0) {
      status_.error = path.string() + ": " + std::strerror(errno);
      spdlog::error("flight log: cannot create {}: this flight is not logged", status_.error);
      failed_start_ = true;
      return;
    }
    fd_ = fd;
    writer_ = std::make_unique<log::McapWriter>(
        log::McapWriterOptions{.profile = "", .library = "fbpfd " FBPF_VERSION});
    channels_ = add_flight_channels(*writer_);
    status_.file = path.string();
    status_.recording = true;
    status_.messages = 0;
    status_.bytes = 0;
    ++status_.flights;
    start_ns_ = t_ns;
    wall_offset_ns_ = wall_offset_ns();
    active_ = false;
    navigations_ = goals_reached_ = 0;
    failsafes_raised_ = 0;
    last_reason_ = "none";
    last_link_ns_ = 0;
    dropped_at_start_ = status_.samples_dropped;
    commands_dropped_at_start_ = status_.commands_dropped;
    json c = config_;
    c["wall_offset_ns"] = wall_offset_ns_;
    const std::string text = c.dump();
    put_text(kConfig, t_ns, text);
    for (std::size_t i = 0; i < held_.size(); ++i) {
      const OperatorCommand& held = held_[(held_next_ + i) % held_.size()];
      if (held.t_ns != 0 && t_ns - held.t_ns < kHeldCommandNs) {
        command(held);
      }
    }
    held_ = {};
    spdlog::info("flight log: writing {}", status_.file);
  }

  void write_sample(const FlightSample& s) {
    for (std::size_t i = 0; i < s.event_count; ++i) {
      event(s.events[i]);
    }
    if (s.new_pose) {
      const core::MocapPose& p = s.pose;
      json_.begin();
      json_.integer("t_ns", s.snapshot.t_ns);
      json_.integer("frame", p.frame_number);
      json_.boolean("tracking_valid", p.tracking_valid);
      json_.vec("position_m", p.p_world_m, 3);
      json_.vec("orientation_xyzw", p.q_world_body, 4);
      json_.integer("t_receive_ns", p.t_receive_ns);
      json_.num("mean_error_m", p.mean_error_m);
      put(kPose, s.snapshot.t_ns);
    }
    if (s.new_vision) {
      json_.begin();
      json_.integer("t_ns", s.snapshot.t_ns);
      json_.integer("stamp_ns", s.vision_stamp_ns);
      json_.uinteger("frame_index", s.vision_frame_index);
      json_.uinteger("sequence", s.vision_sequence);
      json_.integer("inliers", s.inliers);
      json_.integer("tracked", s.tracked);
      json_.integer("detected", s.detected);
      json_.boolean("lost", s.vision_lost);
      json_.integer("process_ns", s.vision_process_ns);
      json_.integer("age_ns", s.snapshot.t_ns - s.vision_stamp_ns);
      put(kVision, s.snapshot.t_ns);
    }
    json_.begin();
    json_.integer("t_ns", s.snapshot.t_ns);
    json_.str("state", control::to_string(s.snapshot.state));
    json_.str("sub_state", control::to_string(s.snapshot.sub_state));
    json_.failsafes("failsafes", s.snapshot.failsafes);
    json_.boolean("pose_valid", s.snapshot.pose_valid);
    json_.vec("position_m", s.snapshot.position_m, 3);
    json_.vec("velocity_mps", s.snapshot.velocity_mps, 3);
    json_.num("yaw_rad", s.snapshot.yaw_rad);
    json_.vec("position_sp_m", s.snapshot.position_sp_m, 3);
    json_.vec("velocity_sp_mps", s.snapshot.velocity_sp_mps, 3);
    json_.vec("v_g_mps", s.snapshot.goal_velocity_mps, 2);
    json_.vec("v_f", s.feature_action, 2);
    json_.boolean("v_f_present", s.feature_present);
    json_.vec("v_bar", s.snapshot.blended, 2);
    json_.num("lambda", s.snapshot.lambda);
    json_.num("goal_distance_m", s.snapshot.goal_distance_m);
    json_.integer("step_ns", s.snapshot.step_ns);
    put(kControl, s.snapshot.t_ns);

    json_.begin();
    json_.integer("t_ns", s.snapshot.t_ns);
    json_.str("kind", s.snapshot.setpoint_kind == control::SetpointKind::kRpyt ? "rpyt"
                      : s.snapshot.setpoint_kind == control::SetpointKind::kVelocityWorld
                          ? "velocity"
                          : "stop");
    json_.num("roll_rad", s.snapshot.roll_rad);
    json_.num("pitch_rad", s.snapshot.pitch_rad);
    json_.num("yaw_rate_rad_s", s.snapshot.yaw_rate_rad_s);
    json_.integer("thrust", s.snapshot.thrust);
    json_.vec("velocity_mps", s.snapshot.velocity_cmd_mps, 3);
    put(kSetpoint, s.snapshot.t_ns);
  }

  void event(const control::Event& e) {
    using K = control::EventKind;
    json_.begin();
    json_.integer("t_ns", e.t_ns);
    json_.str("kind", control::to_string(e.kind));
    switch (e.kind) {
      case K::kStateChanged:
        json_.str("from", control::to_string(e.from));
        json_.str("to", control::to_string(e.to));
        json_.str("reason", control::to_string(e.reason));
        last_reason_ = control::to_string(e.reason);
        break;
      case K::kCommandAccepted:
        json_.str("command", control::to_string(e.command));
        json_.uinteger("command_id", e.command_id);
        navigations_ += e.command == control::CommandKind::kGoTo ? 1 : 0;
        break;
      case K::kCommandRejected:
        json_.str("command", control::to_string(e.command));
        json_.uinteger("command_id", e.command_id);
        json_.str("reason", control::to_string(e.reason));
        break;
      case K::kFailsafeRaised:
        json_.str("failsafe", control::to_string(e.failsafe));
        json_.str("reason", control::to_string(e.reason));
        failsafes_raised_ |= control::failsafe_bit(e.failsafe);
        break;
      case K::kFailsafeCleared:
        json_.str("failsafe", control::to_string(e.failsafe));
        break;
      case K::kGoalReached:
        ++goals_reached_;
        break;
      case K::kStepGap:
        break;
      case K::kInputRejected:
        json_.str("reason", control::to_string(e.reason));
        break;
    }
    put(kEvent, e.t_ns != 0 ? e.t_ns : start_ns_);
  }

  void put(FlightTopic topic, std::int64_t t_ns) { put_text(topic, t_ns, json_.end()); }

  void put_text(FlightTopic topic, std::int64_t t_ns, std::string_view text) {
    if (!writer_->chunk_open()) {
      chunk_opened_ns_ = drivers::platform::now_ns();
    }
    const auto t = static_cast<std::uint64_t>(t_ns + wall_offset_ns_);
    writer_->add_message(channels_[topic], t, t, text);
    ++status_.messages;
  }

  void flush() {
    const auto bytes = writer_->pending();
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        status_.error = status_.file + ": " + std::strerror(errno);
        spdlog::error("flight log: writing {}: the rest of this flight is not logged",
                      status_.error);
        ::close(fd_);
        fd_ = -1;
        writer_.reset();
        status_.recording = false;
        return;
      }
      done += static_cast<std::size_t>(n);
    }
    status_.bytes = writer_->bytes();
    writer_->clear_pending();
  }

  std::filesystem::path dir_;
  json config_;
  std::array<std::uint16_t, kTopicCount> channels_{};
  std::unique_ptr<log::McapWriter> writer_;
  int fd_ = -1;
  JsonOut json_;
  FlightLogStatus status_;
  std::int64_t start_ns_ = 0, wall_offset_ns_ = 0, chunk_opened_ns_ = 0, last_link_ns_ = 0;
  bool active_ = false;
  bool failed_start_ = false;
  std::uint64_t navigations_ = 0, goals_reached_ = 0;
  std::uint32_t failsafes_raised_ = 0;
  const char* last_reason_ = "none";
  std::array<OperatorCommand, 4> held_{};
  std::size_t held_next_ = 0;
  std::uint64_t dropped_at_start_ = 0, commands_dropped_at_start_ = 0;
};

void FlightLogDeleter::operator()(FlightLog* log) const {
  delete log;
}

Expected<std::filesystem::path> resolve_log_dir(const std::string& log_dir) {
  std::filesystem::path dir;
  if (log_dir == "off") {
    return dir;
  }
  if (log_dir == "auto") {
    const char* env = std::getenv("LOGS_DIRECTORY");  // systemd: one or more, ':'-separated
    if (env == nullptr || *env == '\0') {
      return dir;
    }
    const std::string first(env, std::strcspn(env, ":"));
    dir = first;
  } else {
    dir = log_dir;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return make_error("[daemon] log_dir: cannot create the directory " + dir.string() + ": " +
                          (ec ? ec.message() : "not a directory"),
                      "log_dir");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    return make_error(
        "[daemon] log_dir: " + dir.string() + " is not writable: " + std::strerror(errno),
        "log_dir");
  }
  return dir;
}

FlightLogPtr make_flight_log(const DaemonCore& d, std::filesystem::path dir) {
  if (dir.empty()) {
    return nullptr;
  }
  json config = {{"version", FBPF_VERSION},          {"config_file", d.config_path.string()},
                 {"config_toml", d.config_text},     {"radio_uri", d.radio_uri},
                 {"mocap_uri", d.mocap_uri},         {"camera_uri", d.camera_uri},
                 {"tuning", tuning_object(d.tuning)}};
  auto* log = new FlightLog(std::move(dir), std::move(config));
  log->status().dir = log->dir().string();
  return FlightLogPtr(log);
}

void flight_log_turn(DaemonCore& d, std::int64_t now_ns) {
  FlightLog* log = d.flight_log.get();
  if (log == nullptr) {
    return;
  }
  FlightLogStatus& st = log->status();
  st.samples_dropped = d.flight_samples_dropped.load();
  st.commands_dropped = d.operator_commands_dropped.load();
  OperatorCommand c;
  while (d.operator_commands.try_pop(c)) {
    log->command(c);
  }
  while (const FlightSample* s = d.flight_samples.front()) {
    log->sample(*s);
    d.flight_samples.pop();
  }
  log->link(d, now_ns);
  log->turn(now_ns);
  const std::scoped_lock lock(d.devices_mutex);
  d.flight_log_status = st;
}

void flight_log_stop(DaemonCore& d) {
  if (d.flight_log == nullptr) {
    return;
  }
  flight_log_turn(d, drivers::platform::now_ns());
  d.flight_log->finish(drivers::platform::now_ns(), "daemon stopped", "shutdown");
  const std::scoped_lock lock(d.devices_mutex);
  d.flight_log_status = d.flight_log->status();
}

}  // namespace fbpf::daemon
