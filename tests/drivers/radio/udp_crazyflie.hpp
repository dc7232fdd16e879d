// A minimal simulated Crazyflie over UDP on loopback (CRTP over UDP, one packet per datagram):
// it answers the link source (15:1), the platform version queries (13:1: protocol 12, firmware
// "2026.04", device "CF2.1") and echoes (15:0), serves the log and param ports through the
// simulated Crazyflie's services (core/sim/log_param_service.hpp: the firmware's TOCs, log blocks
// at their periods, parameter reads and writes), and records what the commander got. Tests can
// make it ignore requests (lost datagrams) and send console text before each answer.
// Thread context: the test thread calls the public functions; the server runs on its own
// thread; atomics and a mutex join them (test code: locks are fine here).
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "core/sim/log_param_service.hpp"
#include "tests/support/loopback_udp.hpp"

namespace fbpf::tests {

class UdpCrazyflie {
 public:
  UdpCrazyflie();
  ~UdpCrazyflie();  // stops and joins the server thread

  [[nodiscard]] std::uint16_t port() const { return socket_.port(); }
  [[nodiscard]] std::string uri() const { return "udp://127.0.0.1:" + std::to_string(port()); }
  [[nodiscard]] int setpoints() const { return setpoints_.load(std::memory_order_acquire); }
  [[nodiscard]] int stops() const { return stops_.load(std::memory_order_acquire); }
  // Requests (link, platform and echo packets) that reached it, answered or not.
  [[nodiscard]] int requests() const { return requests_.load(std::memory_order_acquire); }
  // What the commander got, in order: U unlock (legacy, thrust 0), S legacy with thrust,
  // X stop setpoint, N notify-setpoints-stop (runs of U and S collapsed to one letter).
  [[nodiscard]] std::string commander_log() const;

  // The log and param services' side: a log variable's value, a parameter's.
  bool set_log(const std::string& full_name, double value);
  [[nodiscard]] std::optional<double> param(const std::string& full_name) const;
  [[nodiscard]] std::uint32_t log_crc() const;

  // The next `n` requests get no answer.
  void ignore_requests(int n) { ignore_.store(n, std::memory_order_release); }
  // While silent it takes in nothing and answers nothing, as a Crazyflie switched off.
  void set_silent(bool silent) { silent_.store(silent, std::memory_order_release); }
  // Each answer is preceded by a console packet with this text (empty: none).
  void console_before_answers(const std::string& text);

 private:
  void serve();
  void note(char kind);
  void send_packet(const core::proto::crtp::Packet& p, const sockaddr_in& to);

  test::LoopbackUdpSocket socket_;  // before thread_, which uses it
  mutable std::mutex mutex_;
  std::string log_;                      // guarded by mutex_
  std::string console_;                  // guarded by mutex_
  core::sim::LogParamService services_;  // guarded by mutex_
  std::int64_t boot_ns_ = 0;
  std::atomic<bool> running_{true};
  std::atomic<int> setpoints_{0};
  std::atomic<int> stops_{0};
  std::atomic<int> requests_{0};
  std::atomic<int> ignore_{0};
  std::atomic<bool> silent_{false};
  std::thread thread_;
};

}  // namespace fbpf::tests
