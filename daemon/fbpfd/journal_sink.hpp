// fbpfd's log output under systemd: straight to journald (sd_journal_sendv(3)) with a PRIORITY=
// and structured fields, so that `journalctl -u fbpfd -p warning` and
// `journalctl FBPF_EVENT=failsafe` work; in a terminal the readable lines it always wrote.
//
// Fields of every entry: MESSAGE=, PRIORITY= (syslog's: debug 7 ... critical 2),
// SYSLOG_IDENTIFIER=fbpfd, FBPF_STATE= (the flight state as of that line: the last
// "flight: A -> B" the sink passed on, "idle" before any), and, when the line names one,
// FBPF_EVENT= (event_of()) with FBPF_FAILSAFE= or FBPF_DEVICE= for failsafe and device lines.
//
// spdlog's own systemd_sink sends MESSAGE, PRIORITY and SYSLOG_IDENTIFIER only, hence this sink.
// Threads: fbpfd logs from its non-RT threads only (the RT threads' events are drained by the
// log thread); spdlog's base_sink serialises calls with its mutex.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <spdlog/common.h>
#include <spdlog/sinks/base_sink.h>

namespace fbpf::daemon {

// Whether `fd` is the stream systemd connected to the journal: `journal_stream` (the
// JOURNAL_STREAM variable, "DEVICE:INODE" in decimal, systemd.exec(5)) names fd's device and
// inode. False for nullptr, a malformed value, or another file (stderr redirected by hand).
[[nodiscard]] bool journal_stream_matches(const char* journal_stream, int fd);

// syslog(3)'s priority for an spdlog level (trace and debug 7, info 6, warn 4, err 3,
// critical 2).
[[nodiscard]] int journal_priority(spdlog::level::level_enum level);

// What a daemon log line is about, from the subject it starts with: "failsafe", "state"
// ("flight: A -> B", "flight: goal reached"), "command" (a client's command or set, a flight
// command accepted or rejected), "device" ("radio ...", "mocap ...", "camera ..."), "thread",
// "memory", "socket", "control", "lifecycle" (running, stopping, stopped); "" for others.
[[nodiscard]] std::string_view event_of(std::string_view message);

class JournalSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  // Sends one entry, each field "KEY=value"; returns 0 or a negative errno (sd_journal_sendv).
  using Send = std::function<int(const std::vector<std::string>& fields)>;

  // The journal itself; `send` only for tests. An entry the journal refuses (a full socket
  // buffer, an entry too large) is written to stderr instead, which systemd connects to the
  // journal too, in the terminal's format.
  explicit JournalSink(Send send = send_to_journal);

  static int send_to_journal(const std::vector<std::string>& fields);

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override;
  void flush_() override {}

 private:
  Send send_;
  std::string state_ = "idle";
  std::vector<std::string> fields_;  // reused for every entry
};

// fbpfd's default logger at `level`: the journal when stderr is the journal's stream (started
// by systemd) and journald listens, else spdlog's readable colour lines on stdout as before.
void set_up_logging(spdlog::level::level_enum level);

}  // namespace fbpf::daemon
