#include "daemon/fbpfd/journal_sink.hpp"

#include <array>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <syslog.h>
#include <systemd/sd-journal.h>
#include <unistd.h>

namespace fbpf::daemon {
namespace {

// Parses a decimal unsigned number that runs to `end` or to `stop`; advances `text`.
bool parse_number(std::string_view& text, char stop, unsigned long long& out) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, out);
  if (ec != std::errc{} || ptr == first || (ptr != last && *ptr != stop)) {
    return false;
  }
  text.remove_prefix(static_cast<std::size_t>(ptr - first));
  return true;
}

struct Subject {
  std::string_view prefix;
  std::string_view event;
};

// The daemon's log lines by the words they start with (daemon/fbpfd: command_handler.cpp,
// devices.cpp, daemon.cpp; drivers/platform/rt_thread.cpp). "command socket" before "command ".
constexpr std::array<Subject, 13> kSubjects = {{
    {"failsafe ", "failsafe"},
    {"flight: goal reached", "state"},
    {"command socket", "socket"},
    {"command ", "command"},
    {"set ", "command"},
    {"radio ", "device"},
    {"mocap ", "device"},
    {"camera ", "device"},
    {"thread ", "thread"},
    {"memory: ", "memory"},
    {"control: ", "control"},
    {"stopping: ", "lifecycle"},
    {"fbpfd ", "lifecycle"},
}};

constexpr const char* kJournalSocket = "/run/systemd/journal/socket";  // sd-journal's
constexpr std::string_view kFlight = "flight: ";
constexpr std::string_view kArrow = " -> ";

// "flight: A -> B (reason)": B; empty when the line is no state change.
std::string_view new_state(std::string_view message) {
  if (!message.starts_with(kFlight)) {
    return {};
  }
  const auto arrow = message.find(kArrow);
  if (arrow == std::string_view::npos) {
    return {};
  }
  std::string_view to = message.substr(arrow + kArrow.size());
  return to.substr(0, to.find(' '));
}

std::string_view first_word_after(std::string_view message, std::string_view prefix) {
  std::string_view rest = message.substr(prefix.size());
  return rest.substr(0, rest.find_first_of(" :"));
}

}  // namespace

bool journal_stream_matches(const char* journal_stream, int fd) {
  if (journal_stream == nullptr) {
    return false;
  }
  std::string_view text(journal_stream);
  unsigned long long device = 0;
  unsigned long long inode = 0;
  if (!parse_number(text, ':', device) || text.empty()) {
    return false;
  }
  text.remove_prefix(1);
  if (!parse_number(text, '\0', inode) || !text.empty()) {
    return false;
  }
  struct stat st {};
  return ::fstat(fd, &st) == 0 && static_cast<unsigned long long>(st.st_dev) == device &&
         static_cast<unsigned long long>(st.st_ino) == inode;
}

int journal_priority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
    case spdlog::level::debug:
      return LOG_DEBUG;
    case spdlog::level::info:
      return LOG_INFO;
    case spdlog::level::warn:
      return LOG_WARNING;
    case spdlog::level::err:
      return LOG_ERR;
    case spdlog::level::critical:
      return LOG_CRIT;
    default:
      return LOG_INFO;
  }
}

std::string_view event_of(std::string_view message) {
  if (message.starts_with(kFlight)) {
    if (!new_state(message).empty()) {
      return "state";
    }
    if (message.ends_with(" accepted") || message.find(" rejected") != std::string_view::npos) {
      return "command";
    }
  }
  for (const Subject& s : kSubjects) {
    if (message.starts_with(s.prefix)) {
      return s.event;
    }
  }
  return {};
}

JournalSink::JournalSink(Send send) : send_(std::move(send)) {}

int JournalSink::send_to_journal(const std::vector<std::string>& fields) {
  std::vector<iovec> iov(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-const-cast): iovec's field is not const
    iov[i].iov_base = const_cast<char*>(fields[i].data());
    iov[i].iov_len = fields[i].size();
  }
  return ::sd_journal_sendv(iov.data(), static_cast<int>(iov.size()));
}

void JournalSink::sink_it_(const spdlog::details::log_msg& msg) {
  const std::string_view message(msg.payload.data(), msg.payload.size());
  const std::string_view event = event_of(message);
  if (event == "state") {
    if (const std::string_view to = new_state(message); !to.empty()) {
      state_ = to;
    }
  }
  fields_.clear();
  fields_.push_back("MESSAGE=" + std::string(message));
  fields_.push_back("PRIORITY=" + std::to_string(journal_priority(msg.level)));
  fields_.emplace_back("SYSLOG_IDENTIFIER=fbpfd");
  fields_.push_back("FBPF_STATE=" + state_);
  if (!event.empty()) {
    fields_.push_back("FBPF_EVENT=" + std::string(event));
  }
  if (event == "failsafe") {
    fields_.push_back("FBPF_FAILSAFE=" + std::string(first_word_after(message, "failsafe ")));
  } else if (event == "device") {
    fields_.push_back("FBPF_DEVICE=" + std::string(message.substr(0, message.find(' '))));
  }
  if (send_(fields_) < 0) {
    spdlog::memory_buf_t line;
    formatter_->format(msg, line);
    (void)std::fwrite(line.data(), 1, line.size(), stderr);
  }
}

void set_up_logging(spdlog::level::level_enum level) {
  // sd_journal_sendv() drops entries silently when journald's socket is not there.
  if (journal_stream_matches(std::getenv("JOURNAL_STREAM"), STDERR_FILENO) &&
      ::access(kJournalSocket, F_OK) == 0) {
    spdlog::set_default_logger(
        std::make_shared<spdlog::logger>("fbpfd", std::make_shared<JournalSink>()));
  }
  spdlog::set_level(level);
}

}  // namespace fbpf::daemon
