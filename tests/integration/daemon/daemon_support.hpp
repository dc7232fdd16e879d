// What the fbpfd integration tests share: a configuration for a daemon on loopback (threads at
// normal priority, unpinned: the test machine is shared), a client that sends one request and
// waits for its reply, and a wait with a deadline.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon/common/config.hpp"
#include "daemon/fbpfd/daemon.hpp"
#include "tests/integration/command/socket_client.hpp"
#include "tests/support/loopback_udp.hpp"

namespace fbpf::test {

// A UDP port on 127.0.0.1 that was free a moment ago (for URIs that must name one up front).
inline std::uint16_t free_udp_port() {
  const LoopbackUdpSocket probe;
  return probe.port();
}

// The [daemon] table of a test daemon: its socket, every thread SCHED_OTHER and unpinned.
inline std::string test_daemon_table(const std::filesystem::path& socket, const std::string& group,
                                     int reopen_min_ms = 50) {
  std::string t = "[daemon]\nsocket = \"" + socket.string() + "\"\ngroup = \"" + group +
                  "\"\nlock_memory = false\nland_timeout_ms = 15000\nreopen_min_ms = " +
                  std::to_string(reopen_min_ms) + "\nreopen_max_ms = 500\n";
  for (const char* name : {"capture", "vision", "control", "radio", "mocap", "command", "log"}) {
    t += std::string("[daemon.") + name + "]\npriority = 0\ncpu = -1\n";
  }
  return t;
}

inline config::Config parse_test_config(const std::string& text) {
  auto c = config::parse_config(text, "test config");
  EXPECT_TRUE(c.has_value()) << (c ? "" : c.error().message);
  return c ? *c : config::Config{};
}

// fbpfd in this process, started and running (Daemon::run on its own thread) until stop() or the
// end of the scope: a graceful stop, as SIGTERM would.
struct InProcessDaemon {
  std::unique_ptr<daemon::Daemon> daemon;
  std::stop_source graceful, urgent;
  std::thread runner;

  // `before_control_step`: DaemonOptions' fault hook (none by default).
  explicit InProcessDaemon(const std::string& config_text,
                           std::function<void()> before_control_step = {}) {
    auto created = daemon::Daemon::create({.config = parse_test_config(config_text),
                                           .before_control_step = std::move(before_control_step)});
    EXPECT_TRUE(created) << (created ? "" : created.error().message);
    if (!created) return;
    daemon = std::move(*created);
    EXPECT_TRUE(daemon->start());
    runner = std::thread([this] { daemon->run(graceful.get_token(), urgent.get_token()); });
  }
  ~InProcessDaemon() { stop(); }
  InProcessDaemon(const InProcessDaemon&) = delete;
  InProcessDaemon& operator=(const InProcessDaemon&) = delete;
  // Lands if airborne, motors off, every thread joined, the daemon destroyed.
  void stop() {
    graceful.request_stop();
    if (runner.joinable()) runner.join();
    daemon.reset();
  }
  [[nodiscard]] std::filesystem::path socket() const { return daemon->socket_path(); }
};

// Sends one request and returns its reply (telemetry lines of a watch are skipped).
inline nlohmann::json request(Client& client, const nlohmann::json& req, int timeout_ms = 5000) {
  if (!client.send(req.dump() + "\n")) {
    ADD_FAILURE() << "send failed";
    return nullptr;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    const auto line = client.line(100);
    if (!line) {
      continue;
    }
    nlohmann::json reply = nlohmann::json::parse(*line, nullptr, false);
    if (reply.is_object() && reply.contains("ok") && reply.value("id", -1) == req.value("id", -2)) {
      return reply;
    }
  }
  ADD_FAILURE() << "no reply to " << req.dump();
  return nullptr;
}

// Polls `done` every 20 ms until it holds or `timeout_s` passes; returns whether it held.
inline bool wait_until(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

// The device of `kind` ("radio", "mocap", "camera") in a status reply.
inline nlohmann::json device(const nlohmann::json& status, const std::string& kind) {
  for (const auto& d : status.value("devices", nlohmann::json::array())) {
    if (d.value("kind", "") == kind) {
      return d;
    }
  }
  return nullptr;
}

}  // namespace fbpf::test
