// The command socket server against real UNIX-socket clients, single-threaded: the test polls the
// server itself between its clients' sends and reads, so every step is deterministic.
#include "daemon/fbpfd/command_server.hpp"

#include <cstddef>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <grp.h>
#include <gtest/gtest.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>

#include "tests/integration/command/socket_client.hpp"

namespace fbpf::daemon {
namespace {

namespace cmd = core::proto::command;
using nlohmann::json;
using test::Client;
using test::SocketDir;

constexpr std::int64_t kSecond = 1'000'000'000;

struct Served {
  std::vector<cmd::Request> requests;
  std::vector<Peer> peers;
  std::vector<ClientId> clients;
};

std::unique_ptr<CommandServer> open_server(const CommandServerOptions& options, Served& served,
                                           bool defer = false) {
  auto server = CommandServer::open(
      options,
      [&served, defer](const cmd::Request& request, const Peer& peer,
                       ClientId client) -> std::optional<std::string> {
        served.requests.push_back(request);
        served.peers.push_back(peer);
        served.clients.push_back(client);
        if (defer) {
          return std::nullopt;
        }
        return cmd::encode_ok(request.id,
                              json{{"cmd", std::string(cmd::command_name(request.kind))}});
      });
  EXPECT_TRUE(server.has_value()) << (server ? "" : server.error().message);
  return server ? std::move(*server) : nullptr;
}

// Polls the server until `client` has a line or `tries` polls passed.
std::optional<std::string> exchange(CommandServer& server, Client& client, std::int64_t t_ns,
                                    int tries = 20) {
  for (int i = 0; i < tries; ++i) {
    server.poll(10, t_ns);
    if (auto line = client.line(0)) {
      return line;
    }
  }
  return std::nullopt;
}

// Sends more than a socket buffer holds: the server is polled while the kernel buffer is full
// (the test is single-threaded, so a blocking send would wait for itself).
void send_while_polling(CommandServer& server, Client& client, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n =
        ::send(client.fd(), bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else {
      ASSERT_TRUE(errno == EAGAIN || errno == EWOULDBLOCK) << std::strerror(errno);
      server.poll(1, 0);
    }
  }
}

json reply_of(const std::optional<std::string>& line) {
  EXPECT_TRUE(line.has_value());
  return line ? json::parse(*line) : json();
}

CommandServerOptions options_in(const SocketDir& dir) {
  CommandServerOptions options;
  options.socket_path = dir.path() / "fbpfd.sock";
  options.group = "root";
  return options;
}

// A server on a fresh socket: a test may change `options` before start().
class CommandServerTest : public ::testing::Test {
 protected:
  [[nodiscard]] bool start(bool defer = false) {
    server = open_server(options, served, defer);
    return server != nullptr;
  }
  [[nodiscard]] std::filesystem::path socket() const { return options.socket_path; }

 public:  // the tests' own fields, read and set as a struct's
  SocketDir dir;
  Served served;
  CommandServerOptions options = options_in(dir);
  std::unique_ptr<CommandServer> server;
};

// What fbpfd.service's SystemCallFilter=~@privileged does to chown: this process's chown calls
// fail with EPERM from now on (a seccomp filter; no privilege needed after NO_NEW_PRIVS).
bool deny_chown() {
  std::vector<sock_filter> code = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
  };
  for (const long nr : {
#ifdef SYS_chown
           static_cast<long>(SYS_chown), static_cast<long>(SYS_lchown),
#endif
           static_cast<long>(SYS_fchown), static_cast<long>(SYS_fchownat)}) {
    code.push_back(BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, static_cast<__u32>(nr), 0, 1));
    code.push_back(BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA)));
  }
  code.push_back(BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW));
  const sock_fprog program{.len = static_cast<unsigned short>(code.size()), .filter = code.data()};
  return ::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) == 0 &&
         ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) == 0;
}

// A group this process is not in as its effective group (nullopt: the system has none).
std::optional<std::string> other_group() {
  ::setgrent();
  std::optional<std::string> name;
  while (const group* g = ::getgrent()) {
    if (g->gr_gid != ::getegid()) {
      name = g->gr_name;
      break;
    }
  }
  ::endgrent();
  return name;
}

// Opens a server in a child whose chown is denied; returns its exit status: 0 the socket has
// the group and no error is reported, 1 an error naming the group and EPERM, 2 open failed,
// 3 no seccomp, 4 the socket has the group but an error was reported, 5 it lacks it silently.
int open_without_chown(const SocketDir& dir, const std::string& group_name) {
  const pid_t child = ::fork();
  if (child == 0) {
    if (!deny_chown()) {
      ::_exit(3);
    }
    CommandServerOptions options;
    options.socket_path = dir.path() / "fbpfd.sock";
    options.group = group_name;
    auto server = CommandServer::open(options, [](auto&&...) { return std::nullopt; });
    if (!server) {
      ::_exit(2);
    }
    struct stat st {};
    const group* wanted = ::getgrnam(group_name.c_str());
    const bool has = ::stat(options.socket_path.c_str(), &st) == 0 && wanted != nullptr &&
                     st.st_gid == wanted->gr_gid;
    const std::string& error = (*server)->group_error();
    if (has) {
      ::_exit(error.empty() ? 0 : 4);
    }
    const bool named = error.find('"' + group_name + '"') != std::string::npos &&
                       error.find(std::strerror(EPERM)) != std::string::npos;
    ::_exit(named ? 1 : 5);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

// Under fbpfd.service the socket is made by user fbpf with group fbpf, and chown is denied: when
// the socket already has [daemon] group there is nothing to change and nothing to report.
TEST(CommandServerGroup, NoChownWhenTheSocketHasTheGroupAlready) {
  SocketDir dir;
  const group* own = ::getgrgid(::getegid());
  ASSERT_NE(own, nullptr);
  EXPECT_EQ(open_without_chown(dir, own->gr_name), 0);
}

// Another group, chown denied: the server still opens, and says why the group is not the one
// asked for (the daemon logs it as a warning).
TEST(CommandServerGroup, ReportsAChownThatFails) {
  const auto other = other_group();
  if (!other) {
    GTEST_SKIP() << "no group besides this process's own";
  }
  SocketDir dir;
  EXPECT_EQ(open_without_chown(dir, *other), 1);
}

TEST_F(CommandServerTest, AnswersRequestsWithTheirIdAndThePeersCredentials) {
  ASSERT_TRUE(start());
  struct stat st {};
  ASSERT_EQ(::stat((dir.path() / "fbpfd.sock").c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777U, 0660U);

  Client client(socket());
  ASSERT_TRUE(client.connected());
  ASSERT_TRUE(client.send("{\"id\":41,\"cmd\":\"status\"}\n{\"id\":42,\"cmd\":\"version\"}\n"));
  const json first = reply_of(exchange(*server, client, 0));
  EXPECT_EQ(first["id"], 41);
  EXPECT_EQ(first["ok"], true);
  EXPECT_EQ(first["cmd"], "status");
  const json second = reply_of(exchange(*server, client, 0));
  EXPECT_EQ(second["id"], 42);
  ASSERT_EQ(served.peers.size(), 2U);
  EXPECT_EQ(served.peers[0].uid, ::getuid());
  EXPECT_EQ(served.peers[0].pid, ::getpid());
  EXPECT_EQ(server->stats().requests, 2U);
}

TEST_F(CommandServerTest, BadLinesGetErrorRepliesAndTheConnectionLives) {
  ASSERT_TRUE(start());
  Client client(socket());
  ASSERT_TRUE(client.send("not json\n"));
  json reply = reply_of(exchange(*server, client, 0));
  EXPECT_EQ(reply["ok"], false);
  EXPECT_EQ(reply["error"]["code"], "bad_json");
  EXPECT_TRUE(reply["id"].is_null());
  ASSERT_TRUE(client.send("{\"id\":3,\"cmd\":\"fly\"}\n"));
  reply = reply_of(exchange(*server, client, 0));
  EXPECT_EQ(reply["id"], 3);
  EXPECT_EQ(reply["error"]["code"], "unknown_command");
  // A 1 MiB line: one error, memory bounded, and the next request is served.
  send_while_polling(*server, client,
                     std::string(1 << 20, 'x') + "\n{\"id\":4,\"cmd\":\"status\"}\n");
  reply = reply_of(exchange(*server, client, 0, 200));
  EXPECT_EQ(reply["error"]["code"], "line_too_long");
  reply = reply_of(exchange(*server, client, 0, 200));
  EXPECT_EQ(reply["id"], 4);
  EXPECT_EQ(reply["ok"], true);
  const auto stats = server->stats();
  EXPECT_EQ(stats.bad_requests, 2U);
  EXPECT_EQ(stats.lines_too_long, 1U);
  EXPECT_EQ(served.requests.size(), 1U);
}

TEST_F(CommandServerTest, RefusesClientsOverTheLimitAndClosesIdleOnes) {
  options.max_clients = 2;
  options.idle_timeout_ns = 5 * kSecond;
  ASSERT_TRUE(start());
  Client a(options.socket_path);
  Client b(options.socket_path);
  server->poll(10, 0);
  Client c(options.socket_path);
  const json refused = reply_of(exchange(*server, c, 0));
  EXPECT_EQ(refused["error"]["code"], "too_many_clients");
  EXPECT_TRUE(c.closed_by_peer(1000));
  EXPECT_EQ(server->stats().refused_too_many, 1U);
  EXPECT_EQ(server->stats().clients, 2U);
  // a keeps talking, b says nothing: at 6 s only b is closed, with a reason.
  ASSERT_TRUE(a.send("{\"id\":1,\"cmd\":\"status\"}\n"));
  (void)reply_of(exchange(*server, a, 4 * kSecond));
  server->poll(10, 6 * kSecond);
  const json idle = reply_of(b.line(1000));
  EXPECT_EQ(idle["error"]["code"], "idle");
  EXPECT_TRUE(b.closed_by_peer(1000));
  EXPECT_EQ(server->stats().closed_idle, 1U);
  EXPECT_EQ(server->stats().clients, 1U);
}

TEST_F(CommandServerTest, AHalfClosedClientStillGetsItsReply) {
  ASSERT_TRUE(start());
  Client client(socket());
  ASSERT_TRUE(client.send("{\"id\":5,\"cmd\":\"status\"}\n"));
  client.shutdown_write();
  const json reply = reply_of(exchange(*server, client, 0));
  EXPECT_EQ(reply["id"], 5);
  server->poll(10, 0);
  EXPECT_TRUE(client.closed_by_peer(1000));
  EXPECT_EQ(server->stats().clients, 0U);
}

TEST_F(CommandServerTest, DeferredRepliesReachTheirClientAndLostOnesAreCounted) {
  ASSERT_TRUE(start(/*defer=*/true));
  Client client(socket());
  ASSERT_TRUE(client.send("{\"id\":7,\"cmd\":\"land\"}\n"));
  for (int i = 0; i < 20 && served.clients.empty(); ++i) {
    server->poll(10, 0);
  }
  ASSERT_EQ(served.clients.size(), 1U);
  EXPECT_FALSE(client.line(50).has_value());
  ASSERT_TRUE(server->send(served.clients[0], cmd::encode_ok(7, json{{"accepted", true}})));
  EXPECT_EQ(reply_of(client.line(1000))["accepted"], true);
  client.close();
  for (int i = 0; i < 5; ++i) {
    server->poll(10, 0);
  }
  EXPECT_FALSE(server->send(served.clients[0], cmd::encode_ok(7)));
  EXPECT_EQ(server->stats().deferred_lost, 1U);
}

TEST_F(CommandServerTest, WatchStreamsAtTheRequestedRateAndASlowWatcherOnlyLosesTelemetry) {
  options.max_queued_bytes = 8 * 1024;
  options.idle_timeout_ns = 2 * kSecond;
  ASSERT_TRUE(start());
  Client watcher(options.socket_path);
  ASSERT_TRUE(watcher.send("{\"id\":9,\"cmd\":\"watch\",\"rate_hz\":10}\n"));
  const json ok = reply_of(exchange(*server, watcher, 0));
  EXPECT_EQ(ok["watching"], true);
  // 100 Hz of samples for 1 s: a 10 Hz watcher gets 10.
  for (int i = 0; i < 100; ++i) {
    server->publish(json{{"seq", i}}, i * kSecond / 100);
  }
  int received = 0;
  while (auto line = watcher.line(100)) {
    const json sample = json::parse(*line);
    EXPECT_EQ(sample["id"], 9);
    EXPECT_EQ(sample["event"], "telemetry");
    ++received;
  }
  EXPECT_EQ(received, 10);
  watcher.close();
  server->poll(10, kSecond / 2);
  // A watcher that never reads: the kernel buffer and then the queue fill, telemetry is dropped
  // and counted, publish never blocks; after the idle time with a full queue it is closed.
  Client sleeper(options.socket_path);
  ASSERT_TRUE(sleeper.send("{\"id\":10,\"cmd\":\"watch\",\"rate_hz\":100}\n"));
  server->poll(10, 0);
  server->poll(10, 0);
  const json big{{"payload", std::string(2000, 'p')}};
  std::int64_t t = kSecond;
  for (int i = 0; i < 2000; ++i, t += kSecond / 100) {
    server->publish(big, t);
    server->poll(0, t);
  }
  const auto stats = server->stats();
  EXPECT_GT(stats.telemetry_dropped, 0U);
  EXPECT_EQ(stats.closed_stalled, 1U);
  EXPECT_EQ(stats.clients, 0U);
}

TEST(CommandServer, AnotherFileAtThePathIsNeverRemovedAndAStaleSocketIs) {
  SocketDir dir;
  const auto path = dir.path() / "fbpfd.sock";
  { std::ofstream(path) << "precious"; }
  Served served;
  CommandServerOptions options = options_in(dir);
  auto refused = CommandServer::open(options, [](auto&&...) { return std::nullopt; });
  ASSERT_FALSE(refused.has_value());
  EXPECT_NE(refused.error().message.find("not a socket"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(path));
  std::filesystem::remove(path);
  {
    auto first = open_server(options, served);
    ASSERT_NE(first, nullptr);
    // A second daemon on the same socket is refused while the first listens.
    auto second = CommandServer::open(options, [](auto&&...) { return std::nullopt; });
    ASSERT_FALSE(second.has_value());
    EXPECT_NE(second.error().message.find("already running"), std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(path));  // removed on close
  {
    // A socket file left by a daemon that crashed: nothing listens, so it is replaced.
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): the sockets API
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
    ::close(fd);
    ASSERT_TRUE(std::filesystem::exists(path));
    auto replaced = open_server(options, served);
    EXPECT_NE(replaced, nullptr);
  }
  auto missing_dir = options;
  missing_dir.socket_path = dir.path() / "no-such-dir" / "fbpfd.sock";
  auto no_dir = CommandServer::open(missing_dir, [](auto&&...) { return std::nullopt; });
  ASSERT_FALSE(no_dir.has_value());
  EXPECT_NE(no_dir.error().message.find("directory"), std::string::npos);
}

// A peer outside the group may read but not mutate. As root the test forks a child that drops
// to nobody; otherwise the test itself is such a peer (it is not root, the group is root, and
// the server's own user is not let in).
TEST_F(CommandServerTest, RefusesMutatingCommandsFromPeersOutsideTheGroup) {
  options.mode = 0666;
  options.owner_may_mutate = false;  // so that this process, when not root, is an outsider
  ASSERT_TRUE(start());
  const std::string requests =
      "{\"id\":1,\"cmd\":\"status\"}\n{\"id\":2,\"cmd\":\"goto\",\"x\":1,\"y\":2}\n";
  if (::geteuid() != 0) {
    Client client(options.socket_path);
    ASSERT_TRUE(client.send(requests));
    EXPECT_EQ(reply_of(exchange(*server, client, 0))["ok"], true);
    const json refused = reply_of(exchange(*server, client, 0));
    EXPECT_EQ(refused["error"]["code"], "forbidden");
  } else {
    ASSERT_EQ(::chmod(dir.path().c_str(), 0755), 0);
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // nobody:nogroup, no supplementary groups.
      if (::setgroups(0, nullptr) != 0 || ::setgid(65534) != 0 || ::setuid(65534) != 0) {
        ::_exit(10);
      }
      Client client(options.socket_path);
      if (!client.connected() || !client.send(requests)) {
        ::_exit(11);
      }
      std::string both;
      for (int i = 0; i < 2; ++i) {
        auto line = client.line(5000);
        if (!line) {
          ::_exit(12);
        }
        both += *line + "\n";
      }
      (void)::write(pipe_fds[1], both.data(), both.size());
      ::_exit(0);
    }
    ::close(pipe_fds[1]);
    int status = 0;
    while (::waitpid(child, &status, WNOHANG) == 0) {
      server->poll(10, 0);
    }
    ASSERT_TRUE(WIFEXITED(status));
    ASSERT_EQ(WEXITSTATUS(status), 0);
    std::string both(4096, '\0');
    const ssize_t n = ::read(pipe_fds[0], both.data(), both.size());
    ::close(pipe_fds[0]);
    ASSERT_GT(n, 0);
    both.resize(static_cast<std::size_t>(n));
    const auto nl = both.find('\n');
    EXPECT_EQ(json::parse(both.substr(0, nl))["ok"], true);
    const json refused = json::parse(both.substr(nl + 1, both.size() - nl - 2));
    EXPECT_EQ(refused["error"]["code"], "forbidden");
    EXPECT_EQ(refused["id"], 2);
  }
  EXPECT_EQ(server->stats().forbidden, 1U);
  ASSERT_EQ(served.requests.size(), 1U);  // the status only
  EXPECT_EQ(served.requests[0].kind, cmd::CommandKind::kStatus);
}

}  // namespace fbpf::daemon
