// fbpfctl — talks to fbpfd over its command socket (docs/command-protocol.md): one request, one
// reply, printed for people (or as the raw JSON with --json); `watch` streams telemetry.
// Exit codes: 0 done, 1 refused or failed (the daemon answered ok:false), 2 usage, 3 no daemon
// (nothing listens on the socket, it cannot be opened, or the daemon did not answer in time).
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/proto/command/command.hpp"
#include "core/proto/command/line_assembler.hpp"
#include "daemon/common/cli_parse.hpp"
#include "daemon/common/cli_reference.hpp"
#include "daemon/common/guarded_main.hpp"

namespace {

namespace cmd = fbpf::core::proto::command;
using nlohmann::json;

constexpr int kExitOk = 0;
constexpr int kExitRefused = 1;
constexpr int kExitNoDaemon = 3;
constexpr const char* kDefaultSocket = "/run/fbpf/fbpfd.sock";
constexpr std::size_t kReadChunkBytes = 4096;
constexpr std::size_t kMaxReplyBytes = 1 << 20;  // a status reply is a few KiB

struct Options {
  std::string socket;
  bool json = false;
  double timeout_s = 5.0;
  long watch_count = 0;  // 0: until interrupted
};

// Flattens a reply object into "key: value" lines ("a.b: 1"), id and ok left out.
void print_text(const json& value, const std::string& prefix, std::ostream& out) {
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) {
      if (prefix.empty() && (key == "id" || key == "ok" || key == "event")) {
        continue;
      }
      print_text(child, prefix.empty() ? key : prefix + "." + key, out);
    }
    return;
  }
  out << prefix << ": "
      << (value.is_string() ? value.get<std::string>()
                            : value.dump(-1, ' ', false, json::error_handler_t::replace))
      << '\n';
}

// One line for a telemetry sample: the top-level scalars as key=value.
std::string telemetry_line(const json& sample) {
  std::string line;
  for (const auto& [key, value] : sample.items()) {
    if (key == "id" || key == "event" || value.is_object() || value.is_array()) {
      continue;
    }
    if (!line.empty()) {
      line += ' ';
    }
    std::string text = value.is_string()
                           ? value.get<std::string>()
                           : value.dump(-1, ' ', false, json::error_handler_t::replace);
    if (value.is_number_float()) {
      char buffer[32];
      std::snprintf(buffer, sizeof(buffer), "%.3f", value.get<double>());
      text = buffer;
    }
    line += key + "=" + text;
  }
  return line;
}

class Connection {
 public:
  ~Connection() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  // Empty on success, else the reason.
  std::string open(const std::string& path) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path.empty() || path.size() >= sizeof(address.sun_path)) {
      return "socket path '" + path + "' is empty or too long";
    }
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
      return std::string("socket: ") + std::strerror(errno);
    }
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
      const int error = errno;
      std::string why = "cannot connect to " + path + ": " + std::strerror(error);
      if (error == ENOENT || error == ECONNREFUSED) {
        why += " (is fbpfd running? --socket or FBPF_SOCKET names another socket)";
      } else if (error == EACCES) {
        why += " (mode 0660: are you in the daemon's group?)";
      }
      return why;
    }
    return {};
  }
  bool write_all(const std::string& bytes) const {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n <= 0) {
        return false;
      }
      done += static_cast<std::size_t>(n);
    }
    return true;
  }
  // The next line, waiting up to timeout_ms (-1: forever); nullopt on timeout, close or error.
  std::optional<std::string> read_line(int timeout_ms) {
    for (;;) {
      std::optional<std::string> line;
      // Lines already buffered come first.
      if (const auto newline = buffer_.find('\n'); newline != std::string::npos) {
        line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (buffer_.size() > kMaxReplyBytes) {
        return std::nullopt;
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, timeout_ms);
      if (ready < 0 && errno == EINTR) {
        continue;
      }
      if (ready <= 0) {
        return std::nullopt;
      }
      char chunk[kReadChunkBytes];
      const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
      if (n <= 0) {
        return std::nullopt;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  std::string buffer_;
};

// A profile reply (stop, report) for people: the table, one row a stage, then the files.
void print_profile(const json& body, std::ostream& out) {
  if (!body.contains("stages")) {
    print_text(body, "", out);
    return;
  }
  char line[256];
  std::snprintf(line, sizeof line, "%-26s %-8s %9s %10s %10s %10s %10s %10s\n", "stage", "thread",
                "count", "p50_us", "p90_us", "p99_us", "p99.9_us", "max_us");
  out << line;
  for (const json& r : body.at("stages")) {
    std::snprintf(line, sizeof line, "%-26s %-8s %9llu %10.2f %10.2f %10.2f %10.2f %10.2f\n",
                  r.value("stage", "?").c_str(), r.value("thread", "?").c_str(),
                  static_cast<unsigned long long>(r.value("count", std::uint64_t{0})),
                  r.value("p50_us", 0.0), r.value("p90_us", 0.0), r.value("p99_us", 0.0),
                  r.value("p999_us", 0.0), r.value("max_us", 0.0));
    out << line;
  }
  json rest = body;
  rest.erase("stages");
  print_text(rest, "", out);
}

int report_failure(const cmd::Request& request, const cmd::Reply& reply, const Options& options,
                   const std::string& raw) {
  if (options.json) {
    std::cout << raw << '\n';
  }
  std::cerr << "fbpfctl: " << cmd::command_name(request.kind) << " refused ("
            << (reply.code_name.empty() ? "error" : reply.code_name) << "): " << reply.message
            << '\n';
  return kExitRefused;
}

int run(const cmd::Request& request, const Options& options) {
  Connection connection;
  if (const std::string why = connection.open(options.socket); !why.empty()) {
    std::cerr << "fbpfctl: " << why << '\n';
    return kExitNoDaemon;
  }
  if (!connection.write_all(cmd::encode_request(request))) {
    std::cerr << "fbpfctl: the daemon closed the connection\n";
    return kExitNoDaemon;
  }
  const int timeout_ms = static_cast<int>(std::lround(options.timeout_s * 1000.0));
  std::optional<std::string> line = connection.read_line(timeout_ms);
  if (!line) {
    std::cerr << "fbpfctl: no reply from the daemon within " << options.timeout_s << " s\n";
    return kExitNoDaemon;
  }
  auto reply = cmd::parse_reply(*line);
  if (!reply) {
    std::cerr << "fbpfctl: unreadable reply: " << reply.error().message << '\n';
    return kExitRefused;
  }
  if (!reply->ok) {
    return report_failure(request, *reply, options, *line);
  }
  if (request.kind != cmd::CommandKind::kWatch) {
    if (options.json) {
      std::cout << *line << '\n';
    } else {
      if (request.kind == cmd::CommandKind::kProfile) {
        print_profile(reply->body, std::cout);
      } else {
        print_text(reply->body, "", std::cout);
      }
    }
    return kExitOk;
  }
  // watch: one line per sample; on a terminal the same line is rewritten.
  const bool terminal = ::isatty(STDOUT_FILENO) == 1 && !options.json;
  for (long seen = 0; options.watch_count == 0 || seen < options.watch_count;) {
    line = connection.read_line(-1);
    if (!line) {
      if (terminal) {
        std::cout << '\n';
      }
      std::cerr << "fbpfctl: the daemon closed the watch\n";
      return kExitNoDaemon;
    }
    auto sample = cmd::parse_reply(*line);
    if (!sample) {
      continue;
    }
    if (sample->body.contains("ok") && !sample->ok) {
      return report_failure(request, *sample, options, *line);
    }
    ++seen;
    if (options.json) {
      std::cout << *line << '\n' << std::flush;
    } else if (terminal) {
      std::cout << '\r' << telemetry_line(sample->body) << "\033[K" << std::flush;
    } else {
      std::cout << telemetry_line(sample->body) << '\n' << std::flush;
    }
  }
  if (terminal) {
    std::cout << '\n';
  }
  return kExitOk;
}

// "true"/"false" → bool, a number → double, anything else → string.
cmd::ParamValue parse_value(const std::string& text) {
  if (text == "true") {
    return true;
  }
  if (text == "false") {
    return false;
  }
  char* end = nullptr;
  const double number = std::strtod(text.c_str(), &end);
  if (!text.empty() && end == text.c_str() + text.size() && std::isfinite(number)) {
    return number;
  }
  return text;
}

int run(int argc, char** argv) {
  CLI::App app{"fbpfctl: command-line client of the fbpfd flight daemon"};
  app.set_version_flag("--version", "fbpfctl " + std::string(fbpf::common::kVersion));
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 done, 1 refused or failed, 2 usage, 3 no daemon (or no answer in time).");
  Options options;
  const char* env_socket = std::getenv("FBPF_SOCKET");
  options.socket = env_socket != nullptr ? env_socket : kDefaultSocket;
  app.add_option("--socket", options.socket, "The daemon's command socket (env FBPF_SOCKET)")
      ->capture_default_str();
  app.add_flag("--json", options.json, "Print the daemon's replies as raw JSON lines");
  app.add_option("--timeout", options.timeout_s, "Seconds to wait for a reply")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 600.0));

  cmd::Request request;
  auto simple = [&](const char* name, const char* help, cmd::CommandKind kind) {
    app.add_subcommand(name, help)->callback([&request, kind] { request.kind = kind; });
  };
  simple("status", "Flight state, failsafes, threads, devices, rates, link quality, flight log",
         cmd::CommandKind::kStatus);
  simple("hold", "Hold the current position", cmd::CommandKind::kHold);
  simple("land", "Land where the vehicle is, then stop the motors", cmd::CommandKind::kLand);
  simple("stop", "Motors off now (emergency; the vehicle falls)", cmd::CommandKind::kStop);
  simple("version", "The daemon's version", cmd::CommandKind::kVersion);

  double height = 0.0;
  auto* takeoff = app.add_subcommand("takeoff", "Take off to H metres (default: configured)");
  takeoff->add_option("H", height, "Height above ground, m")->check(CLI::PositiveNumber);
  takeoff->callback([&] {
    request.kind = cmd::CommandKind::kTakeOff;
    if (takeoff->count("H") > 0) {
      request.height_m = height;
    }
  });

  double z = 0.0;
  auto* go = app.add_subcommand("goto", "Navigate to (X, Y[, Z]) with the potential field");
  go->add_option("X", request.x_m, "World x, m")->required();
  go->add_option("Y", request.y_m, "World y, m")->required();
  go->add_option("Z", z, "World height, m (default: keep)");
  go->callback([&] {
    request.kind = cmd::CommandKind::kGoTo;
    if (go->count("Z") > 0) {
      request.z_m = z;
    }
  });

  auto* watch = app.add_subcommand("watch", "Stream telemetry (Ctrl-C to end)");
  watch->add_option("--rate", request.rate_hz, "Samples per second, up to 100")
      ->capture_default_str()
      ->check(CLI::Range(0.1, cmd::kMaxWatchRateHz));
  watch->add_option("--count", options.watch_count, "Stop after N samples (0: never)")
      ->check(CLI::NonNegativeNumber);
  watch->callback([&] { request.kind = cmd::CommandKind::kWatch; });

  auto* get = app.add_subcommand("get", "Parameters that can change in flight (all, or KEY)");
  get->add_option("KEY", request.key, "e.g. fbpf.lambda");
  get->callback([&] { request.kind = cmd::CommandKind::kGet; });

  std::string value;
  auto* set = app.add_subcommand("set", "Change a parameter in flight (validated as the config)");
  set->add_option("KEY", request.key, "e.g. fbpf.lambda")->required();
  set->add_option("VALUE", value, "A number, true/false, or a word")->required();
  set->callback([&] {
    request.kind = cmd::CommandKind::kSet;
    request.value = parse_value(value);
  });

  std::string action;
  std::string profile_dir;
  auto* profile = app.add_subcommand(
      "profile",
      "Latency profiling (docs/profiling.md): start [DIR] a session, report its table so far (and "
      "write its files), stop it (writing latency.json, latency.png and trace.json into DIR)");
  profile->add_option("ACTION", action, "start, stop or report")
      ->required()
      ->check(CLI::IsMember({"start", "stop", "report"}));
  profile->add_option("DIR", profile_dir,
                      "start only: where the daemon writes the files (default: fbpfd --profile's "
                      "DIR, else $TMPDIR/fbpf-profile-PID of the daemon)");
  profile->callback([&] {
    if (!profile_dir.empty() && action != "start") {
      throw CLI::ValidationError("DIR", "only profile start takes a directory");
    }
    if (!profile_dir.empty()) {
      request.profile_dir = std::filesystem::absolute(profile_dir).string();
    }
    request.kind = cmd::CommandKind::kProfile;
    request.profile = action == "start"  ? cmd::ProfileAction::kStart
                      : action == "stop" ? cmd::ProfileAction::kStop
                                         : cmd::ProfileAction::kReport;
  });

  if (fbpf::common::print_reference_if_asked(argc, argv, app, "fbpfctl", "fbpfd(1), fbpf(1)")) {
    return 0;
  }
  if (const auto done = fbpf::common::parse_command_line(app, argc, argv, "fbpfctl")) {
    return *done;  // help or version (0), an option error (2, common::kExitUsage)
  }
  request.id = 1;
  return run(request, options);
}

}  // namespace

int main(int argc, char** argv) {
  return fbpf::common::guarded_main("fbpfctl", kExitRefused, [&] { return run(argc, argv); });
}
