// The command socket of fbpfd (docs/command-protocol.md): a UNIX stream socket served by one
// thread (the command thread) with epoll. It frames lines, parses requests with the codec of
// core/proto/command, checks each peer's credentials (SO_PEERCRED, SO_PEERGROUPS) before a
// mutating command, keeps `watch` subscriptions and streams telemetry to them, and bounds
// everything a peer can make it hold: line length, clients, idle time, queued output.
//
// Requests other than `watch` go to the Handler, which answers at once (a reply line) or later
// (nullopt, then send() with the same ClientId: a flight command waits for the control thread's
// accept or reject). A client that stops reading loses telemetry lines, counted, and is closed
// when its queue stays full for the idle time; replies are never dropped silently: a client whose
// queue cannot take a reply is closed and counted.
//
// Thread context: thread-bound (the command thread): open(), poll(), send(), publish(). It never
// blocks but in poll()'s epoll_wait, and never touches another thread's data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <sys/types.h>

#include "core/common/expected.hpp"
#include "core/proto/command/command.hpp"

namespace fbpf::daemon {

struct CommandServerOptions {
  std::filesystem::path socket_path = "/run/fbpf/fbpfd.sock";
  unsigned mode = 0660;  // of the socket file
  // Peers in this group (by name) may send mutating commands; root always may, and so does the
  // daemon's own user when owner_may_mutate (a developer's fbpfd under their own account, the
  // service's user `fbpf`). Empty group: root (and the owner) only.
  std::string group;
  bool owner_may_mutate = true;
  std::size_t max_clients = 16;
  std::int64_t idle_timeout_ns = 60'000'000'000;  // no request (and not watching) for this long
  std::size_t max_line_bytes = core::proto::command::kMaxLineBytes;
  std::size_t max_queued_bytes = 256 * 1024;  // per client, replies and telemetry
};

// A connected peer's credentials, as the kernel reported them at connect time.
struct Peer {
  pid_t pid = 0;
  uid_t uid = 0;
  gid_t gid = 0;
  bool may_mutate = false;  // root, or the configured group is its primary or a supplementary one
};

// Identifies a connection for a deferred reply; never reused while the server lives.
using ClientId = std::uint64_t;

// Counters of everything refused or lost; every one is a stream count since open().
struct CommandServerStats {
  std::uint64_t accepted = 0;
  std::uint64_t refused_too_many = 0;  // connections turned away at max_clients
  std::uint64_t closed = 0;
  std::uint64_t closed_idle = 0;      // no request for idle_timeout_ns
  std::uint64_t closed_stalled = 0;   // a watcher whose queue stayed full for idle_timeout_ns
  std::uint64_t closed_overflow = 0;  // a reply did not fit the client's queue
  std::uint64_t requests = 0;         // lines parsed as valid requests
  std::uint64_t bad_requests = 0;     // lines refused by the codec (bad JSON, fields, ...)
  std::uint64_t lines_too_long = 0;
  std::uint64_t forbidden = 0;          // mutating commands from peers outside the group
  std::uint64_t telemetry_sent = 0;     // telemetry lines queued to watchers
  std::uint64_t telemetry_dropped = 0;  // lines a slow watcher lost
  std::uint64_t deferred_lost = 0;      // send() to a client that had gone
  std::size_t clients = 0;              // connected now
  std::size_t watchers = 0;             // of which watching
};

class CommandServer {
 public:
  using Request = core::proto::command::Request;
  // Called on the command thread for each valid request (watch excepted) the peer may send.
  using Handler = std::function<std::optional<std::string>(const Request&, const Peer&, ClientId)>;

  // Binds and listens. An existing socket file is replaced only when nothing answers on it (a
  // stale one from a crash); any other file at the path is an error, never removed. The parent
  // directory must exist. Errors name the path and the system call.
  static Expected<std::unique_ptr<CommandServer>> open(CommandServerOptions options,
                                                       Handler handler);
  ~CommandServer();  // closes every client and removes the socket file
  CommandServer(const CommandServer&) = delete;
  CommandServer& operator=(const CommandServer&) = delete;

  // Serves whatever is ready, waiting up to timeout_ms (0: do not wait); t_ns is the caller's
  // monotonic time, for idle timeouts.
  void poll(int timeout_ms, std::int64_t t_ns);
  // A deferred reply (a line ending in '\n'); false when the client has gone (counted).
  bool send(ClientId client, std::string_view line);
  // One telemetry sample for every watcher whose rate allows one at t_ns; `sample` is a JSON
  // object without "id"/"event" (they are added per watcher).
  void publish(const nlohmann::json& sample, std::int64_t t_ns);
  // The fd to wait on (epoll's), for a caller that multiplexes it with other fds.
  [[nodiscard]] int fd() const;

  [[nodiscard]] CommandServerStats stats() const;
  [[nodiscard]] const CommandServerOptions& options() const;
  // Whether the group was found (false: only root may mutate, and status says why).
  [[nodiscard]] bool group_resolved() const;
  // Why the socket does not have the group (a failed chown: fbpfd.service's syscall filter, or
  // a group this process is not in); empty when it has it or no group is set.
  [[nodiscard]] const std::string& group_error() const;

 private:
  struct Impl;
  explicit CommandServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbpf::daemon
