#include "daemon/fbpfd/command_server.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <map>
#include <utility>
#include <vector>

#include <grp.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/proto/command/line_assembler.hpp"

namespace fbpf::daemon {

namespace {

namespace cmd = core::proto::command;

constexpr int kListenBacklog = 16;
constexpr std::size_t kReadChunkBytes = 4096;
constexpr int kMaxEvents = 32;
constexpr std::size_t kMaxPeerGroups = 256;
constexpr double kNsPerSecond = 1e9;

std::string errno_text(const char* call, int error) {
  return std::string(call) + ": " + std::strerror(error);
}

// A file descriptor owned by one object.
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  void reset() {
    if (fd_ >= 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_ = -1;
};

Expected<sockaddr_un> unix_address(const std::filesystem::path& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  const std::string text = path.string();
  if (text.empty() || text.size() >= sizeof(address.sun_path)) {
    return make_error("command socket path '" + text + "' is empty or longer than " +
                      std::to_string(sizeof(address.sun_path) - 1) + " bytes");
  }
  std::memcpy(address.sun_path, text.c_str(), text.size() + 1);
  return address;
}

// Removes a socket file that nothing listens on; refuses any other file.
Expected<void> clear_stale_socket(const std::filesystem::path& path, const sockaddr_un& address) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) {
      return {};
    }
    return make_error("command socket " + path.string() + ": " + errno_text("lstat", errno));
  }
  if (!S_ISSOCK(st.st_mode)) {
    return make_error("command socket " + path.string() +
                      ": a file that is not a socket is in the way (not removed)");
  }
  const Fd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (probe.get() < 0) {
    return make_error("command socket: " + errno_text("socket", errno));
  }
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0) {
    return make_error("command socket " + path.string() +
                      ": another daemon is listening there (is fbpfd already running?)");
  }
  if (errno != ECONNREFUSED) {
    return make_error("command socket " + path.string() + ": " + errno_text("connect", errno));
  }
  if (::unlink(path.c_str()) != 0) {
    return make_error("command socket " + path.string() + ": stale, but " +
                      errno_text("unlink", errno));
  }
  return {};
}

struct Client {
  ClientId id = 0;
  Fd fd;
  Peer peer;
  cmd::LineAssembler lines;
  std::string out;  // queued bytes not yet written
  std::int64_t last_request_ns = 0;
  std::int64_t full_since_ns = -1;  // when telemetry last found the queue full (-1: not full)
  bool watching = false;
  std::uint64_t watch_id = 0;
  std::int64_t watch_period_ns = 0;
  std::int64_t next_sample_ns = 0;
  bool closing = false;  // flush what is queued, then close

  Client(ClientId client_id, Fd socket, Peer who, std::size_t max_line, std::int64_t t_ns)
      : id(client_id), fd(std::move(socket)), peer(who), lines(max_line), last_request_ns(t_ns) {}
};

}  // namespace

struct CommandServer::Impl {
  CommandServerOptions options;
  Handler handler;
  Fd listener;
  Fd epoll;
  bool group_resolved = false;
  gid_t group_gid = 0;
  std::string group_error;  // the socket could not be given the group (empty: it has it)
  ClientId next_id = 1;
  std::map<ClientId, Client> clients;
  CommandServerStats stats;
  std::vector<char> read_buffer = std::vector<char>(kReadChunkBytes);

  Peer credentials(int fd) const {
    Peer peer;
    ucred cred{};
    socklen_t length = sizeof(cred);
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &length) != 0) {
      return peer;  // unknown peer: may read, never mutate
    }
    peer.pid = cred.pid;
    peer.uid = cred.uid;
    peer.gid = cred.gid;
    peer.may_mutate = cred.uid == 0 || (options.owner_may_mutate && cred.uid == ::geteuid()) ||
                      (group_resolved && cred.gid == group_gid);
    if (!peer.may_mutate && group_resolved) {
      std::vector<gid_t> groups(kMaxPeerGroups);
      socklen_t bytes = static_cast<socklen_t>(groups.size() * sizeof(gid_t));
      if (::getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups.data(), &bytes) == 0) {
        groups.resize(bytes / sizeof(gid_t));
        for (const gid_t g : groups) {
          peer.may_mutate = peer.may_mutate || g == group_gid;
        }
      }
    }
    return peer;
  }

  // Queues a reply; a client whose queue cannot take it is closed (replies are never dropped).
  bool queue_reply(Client& client, std::string_view line) {
    if (client.out.size() + line.size() > options.max_queued_bytes) {
      ++stats.closed_overflow;
      close_client(client.id);
      return false;
    }
    client.out.append(line);
    flush(client);
    return true;
  }

  void flush(Client& client) {
    while (!client.out.empty()) {
      const ssize_t n = ::send(client.fd.get(), client.out.data(), client.out.size(),
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        client.out.erase(0, static_cast<std::size_t>(n));
        continue;
      }
      if (n < 0 && errno == EINTR) {
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        break;
      }
      client.closing = true;  // EPIPE, ECONNRESET: the peer has gone
      client.out.clear();
      break;
    }
    watch_events(client);
  }

  // Reading stops once a client is closing (its peer shut down or failed): a half-closed peer
  // must not wake every poll while its last replies drain.
  void watch_events(const Client& client) {
    epoll_event event{};
    event.events = client.closing ? 0U : static_cast<unsigned>(EPOLLIN | EPOLLRDHUP);
    if (!client.out.empty()) {
      event.events |= static_cast<unsigned>(EPOLLOUT);
    }
    event.data.u64 = client.id;
    ::epoll_ctl(epoll.get(), EPOLL_CTL_MOD, client.fd.get(), &event);
  }

  void close_client(ClientId id) {
    const auto it = clients.find(id);
    if (it == clients.end()) {
      return;
    }
    ::epoll_ctl(epoll.get(), EPOLL_CTL_DEL, it->second.fd.get(), nullptr);
    clients.erase(it);
    ++stats.closed;
  }

  void accept_all(std::int64_t t_ns) {
    for (;;) {
      Fd fd(::accept4(listener.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
      if (fd.get() < 0) {
        return;  // EAGAIN: none left; other errors (EMFILE...) are retried on the next poll
      }
      if (clients.size() >= options.max_clients) {
        ++stats.refused_too_many;
        const std::string line = cmd::encode_error(
            std::nullopt, cmd::ErrorCode::kTooManyClients,
            "too many clients (" + std::to_string(options.max_clients) + "); try again later");
        (void)::send(fd.get(), line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        continue;
      }
      const Peer peer = credentials(fd.get());
      const ClientId id = next_id++;
      epoll_event event{};
      event.events = EPOLLIN | EPOLLRDHUP;
      event.data.u64 = id;
      if (::epoll_ctl(epoll.get(), EPOLL_CTL_ADD, fd.get(), &event) != 0) {
        continue;
      }
      clients.try_emplace(id, id, std::move(fd), peer, options.max_line_bytes, t_ns);
      ++stats.accepted;
    }
  }

  void serve_line(Client& client, std::string_view line, std::int64_t t_ns) {
    client.last_request_ns = t_ns;
    if (line.empty() || line == "\r") {
      return;  // blank lines are keep-alives
    }
    auto request = cmd::parse_request(line);
    if (!request) {
      ++stats.bad_requests;
      queue_reply(client, cmd::encode_error(request.error().id, request.error().code,
                                            request.error().message));
      return;
    }
    ++stats.requests;
    if (cmd::is_mutating(request->kind) && !client.peer.may_mutate) {
      ++stats.forbidden;
      queue_reply(client,
                  cmd::encode_error(
                      request->id, cmd::ErrorCode::kForbidden,
                      std::string(cmd::command_name(request->kind)) + " needs root or group '" +
                          (options.group.empty() ? std::string("(none set)") : options.group) +
                          "' (peer uid " + std::to_string(client.peer.uid) + ")"));
      return;
    }
    if (request->kind == cmd::CommandKind::kWatch) {
      client.watching = true;
      client.watch_id = request->id;
      client.watch_period_ns = static_cast<std::int64_t>(kNsPerSecond / request->rate_hz);
      client.next_sample_ns = t_ns;
      queue_reply(client,
                  cmd::encode_ok(request->id, {{"watching", true}, {"rate_hz", request->rate_hz}}));
      return;
    }
    const ClientId id = client.id;
    std::optional<std::string> reply = handler(*request, client.peer, id);
    if (reply) {
      // The handler may have sent to other clients; look this one up again.
      const auto it = clients.find(id);
      if (it != clients.end()) {
        queue_reply(it->second, *reply);
      }
    }
  }

  void read_client(ClientId id, std::int64_t t_ns) {
    for (;;) {
      auto it = clients.find(id);
      if (it == clients.end()) {
        return;
      }
      Client& client = it->second;
      const ssize_t n = ::recv(client.fd.get(), read_buffer.data(), read_buffer.size(), 0);
      if (n == 0) {
        client.closing = true;
        watch_events(client);
        return;
      }
      if (n < 0) {
        if (errno == EINTR) {
          continue;
        }
        if (errno != EAGAIN && errno != EWOULDBLOCK) {
          client.closing = true;
          client.out.clear();
          watch_events(client);
        }
        return;
      }
      // Lines are served one by one; a line's reply may close this client (overflow).
      std::vector<std::string> lines;
      bool overflowed = false;
      client.lines.feed(
          std::span<const char>(read_buffer.data(), static_cast<std::size_t>(n)),
          [&](std::string_view line) { lines.emplace_back(line); }, [&] { overflowed = true; });
      if (overflowed) {
        ++stats.lines_too_long;
        queue_reply(client, cmd::encode_error(std::nullopt, cmd::ErrorCode::kLineTooLong,
                                              "request longer than " +
                                                  std::to_string(options.max_line_bytes) +
                                                  " bytes (discarded up to its newline)"));
      }
      for (const std::string& line : lines) {
        const auto again = clients.find(id);
        if (again == clients.end()) {
          return;
        }
        serve_line(again->second, line, t_ns);
      }
    }
  }

  void expire(std::int64_t t_ns) {
    std::vector<ClientId> idle;
    std::vector<ClientId> done;
    for (auto& [id, client] : clients) {
      if (client.closing &&
          (client.out.empty() || t_ns - client.last_request_ns >= options.idle_timeout_ns)) {
        done.push_back(id);
      } else if (client.watching && client.full_since_ns >= 0 &&
                 t_ns - client.full_since_ns >= options.idle_timeout_ns) {
        ++stats.closed_stalled;
        done.push_back(id);
      } else if (!client.watching && !client.closing &&
                 t_ns - client.last_request_ns >= options.idle_timeout_ns) {
        idle.push_back(id);
      }
    }
    for (const ClientId id : idle) {
      auto& client = clients.at(id);
      ++stats.closed_idle;
      const std::string line =
          cmd::encode_error(std::nullopt, cmd::ErrorCode::kIdle, "idle too long; closing");
      (void)::send(client.fd.get(), line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      done.push_back(id);
    }
    for (const ClientId id : done) {
      close_client(id);
    }
  }
};

Expected<std::unique_ptr<CommandServer>> CommandServer::open(CommandServerOptions options,
                                                             Handler handler) {
  if (!handler) {
    return make_error("command server: no handler");
  }
  if (options.max_clients == 0 || options.max_line_bytes == 0 || options.idle_timeout_ns <= 0 ||
      options.max_queued_bytes < options.max_line_bytes) {
    return make_error("command server: limits must be positive (queue at least one line)");
  }
  auto address = unix_address(options.socket_path);
  if (!address) {
    return Unexpected<Error>(address.error());
  }
  if (auto stale = clear_stale_socket(options.socket_path, *address); !stale) {
    return Unexpected<Error>(stale.error());
  }
  auto impl = std::make_unique<Impl>();
  if (!options.group.empty()) {
    // getgrnam_r: the buffer size the system suggests, grown on ERANGE.
    std::vector<char> buffer(4096);
    group entry{};
    group* found = nullptr;
    int rc = 0;
    while ((rc = ::getgrnam_r(options.group.c_str(), &entry, buffer.data(), buffer.size(),
                              &found)) == ERANGE &&
           buffer.size() < (std::size_t{1} << 20U)) {
      buffer.resize(buffer.size() * 2);
    }
    if (rc == 0 && found != nullptr) {
      impl->group_resolved = true;
      impl->group_gid = found->gr_gid;
    }
  }
  impl->listener = Fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (impl->listener.get() < 0) {
    return make_error("command socket: " + errno_text("socket", errno));
  }
  // The file is created with the requested mode (never wider for a moment): umask around bind.
  const mode_t previous = ::umask(static_cast<mode_t>(~options.mode & 0777U));
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
  const int bound =
      ::bind(impl->listener.get(), reinterpret_cast<const sockaddr*>(&*address), sizeof(*address));
  const int bind_errno = errno;
  ::umask(previous);
  if (bound != 0) {
    return make_error("command socket " + options.socket_path.string() + ": " +
                      errno_text("bind", bind_errno) +
                      (bind_errno == ENOENT ? " (does its directory exist?)" : ""));
  }
  if (impl->group_resolved) {
    // The socket has our effective group (fbpf under fbpfd.service): no chown when that is the
    // one asked for, since the unit's syscall filter denies chown. Otherwise best effort (it
    // needs membership of the group or CAP_CHOWN); a failure is reported, the socket kept.
    struct stat st {};
    const bool have = ::stat(options.socket_path.c_str(), &st) == 0;
    if (!have || st.st_gid != impl->group_gid) {
      if (::chown(options.socket_path.c_str(), static_cast<uid_t>(-1), impl->group_gid) != 0) {
        const int error = errno;
        impl->group_error = "command socket " + options.socket_path.string() +
                            ": cannot give it group \"" + options.group + "\" (" +
                            errno_text("chown", error) + "); it keeps gid " +
                            (have ? std::to_string(st.st_gid) : std::string("?")) +
                            ", so members of \"" + options.group + "\" may not connect";
      }
    }
  }
  if (::listen(impl->listener.get(), kListenBacklog) != 0) {
    const int error = errno;
    ::unlink(options.socket_path.c_str());
    return make_error("command socket " + options.socket_path.string() + ": " +
                      errno_text("listen", error));
  }
  impl->epoll = Fd(::epoll_create1(EPOLL_CLOEXEC));
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.u64 = 0;  // client ids start at 1
  if (impl->epoll.get() < 0 ||
      ::epoll_ctl(impl->epoll.get(), EPOLL_CTL_ADD, impl->listener.get(), &event) != 0) {
    const int error = errno;
    ::unlink(options.socket_path.c_str());
    return make_error("command socket: " + errno_text("epoll", error));
  }
  impl->options = std::move(options);
  impl->handler = std::move(handler);
  return std::unique_ptr<CommandServer>(new CommandServer(std::move(impl)));
}

CommandServer::CommandServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

CommandServer::~CommandServer() {
  if (impl_) {
    impl_->clients.clear();
    impl_->listener.reset();
    ::unlink(impl_->options.socket_path.c_str());
  }
}

void CommandServer::poll(int timeout_ms, std::int64_t t_ns) {
  std::array<epoll_event, kMaxEvents> events{};
  const int n = ::epoll_wait(impl_->epoll.get(), events.data(), kMaxEvents, timeout_ms);
  for (int i = 0; i < n; ++i) {
    const epoll_event& event = events.at(static_cast<std::size_t>(i));
    const ClientId id = event.data.u64;
    if (id == 0) {
      impl_->accept_all(t_ns);
      continue;
    }
    if ((event.events & (EPOLLIN | EPOLLRDHUP | EPOLLHUP | EPOLLERR)) != 0U) {
      impl_->read_client(id, t_ns);
    }
    const auto it = impl_->clients.find(id);
    if (it != impl_->clients.end() && (event.events & EPOLLOUT) != 0U) {
      impl_->flush(it->second);
      if (it->second.out.size() < impl_->options.max_queued_bytes / 2) {
        it->second.full_since_ns = -1;
      }
    }
  }
  impl_->expire(t_ns);
}

bool CommandServer::send(ClientId client, std::string_view line) {
  const auto it = impl_->clients.find(client);
  if (it == impl_->clients.end() || it->second.closing) {
    ++impl_->stats.deferred_lost;
    return false;
  }
  return impl_->queue_reply(it->second, line);
}

void CommandServer::publish(const nlohmann::json& sample, std::int64_t t_ns) {
  for (auto& [id, client] : impl_->clients) {
    if (!client.watching || client.closing || t_ns < client.next_sample_ns) {
      continue;
    }
    // The next sample is due one period on; a late publish does not bunch the following ones.
    client.next_sample_ns = std::max(client.next_sample_ns + client.watch_period_ns, t_ns);
    const std::string line = cmd::encode_event(client.watch_id, "telemetry", sample);
    if (client.out.size() + line.size() > impl_->options.max_queued_bytes) {
      ++impl_->stats.telemetry_dropped;
      if (client.full_since_ns < 0) {
        client.full_since_ns = t_ns;
      }
      continue;
    }
    client.out.append(line);
    ++impl_->stats.telemetry_sent;
    impl_->flush(client);
  }
}

int CommandServer::fd() const {
  return impl_->epoll.get();
}

CommandServerStats CommandServer::stats() const {
  CommandServerStats stats = impl_->stats;
  stats.clients = impl_->clients.size();
  stats.watchers = 0;
  for (const auto& [id, client] : impl_->clients) {
    stats.watchers += client.watching ? 1U : 0U;
  }
  return stats;
}

const CommandServerOptions& CommandServer::options() const {
  return impl_->options;
}

bool CommandServer::group_resolved() const {
  return impl_->group_resolved;
}

const std::string& CommandServer::group_error() const {
  return impl_->group_error;
}

}  // namespace fbpf::daemon
