#include "tests/drivers/radio/udp_crazyflie.hpp"

#include <array>
#include <chrono>
#include <cstddef>
#include <vector>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/packet.hpp"

namespace fbpf::tests {

namespace crtp = core::proto::crtp;

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

UdpCrazyflie::UdpCrazyflie() : thread_([this] { serve(); }) {}

UdpCrazyflie::~UdpCrazyflie() {
  running_.store(false, std::memory_order_release);
  thread_.join();
}

std::string UdpCrazyflie::commander_log() const {
  std::lock_guard lock(mutex_);
  return log_;
}

void UdpCrazyflie::console_before_answers(const std::string& text) {
  std::lock_guard lock(mutex_);
  console_ = text;
}

bool UdpCrazyflie::set_log(const std::string& full_name, double value) {
  std::lock_guard lock(mutex_);
  return services_.set_log(full_name, value);
}

std::optional<double> UdpCrazyflie::param(const std::string& full_name) const {
  std::lock_guard lock(mutex_);
  return services_.param(full_name);
}

std::uint32_t UdpCrazyflie::log_crc() const {
  std::lock_guard lock(mutex_);
  return services_.log_crc();
}

void UdpCrazyflie::serve() {
  boot_ns_ = now_ns();
  std::optional<sockaddr_in> peer;  // where log data goes: the last sender
  while (running_.load(std::memory_order_acquire)) {
    std::array<std::uint8_t, 64> in{};
    sockaddr_in from{};
    const std::size_t got = socket_.receive(in, 2, from);
    if (peer) {
      std::array<crtp::Packet, core::sim::LogParamService::kMaxBlocks> due;
      std::size_t n = 0;
      {
        std::lock_guard lock(mutex_);
        n = services_.due(now_ns() - boot_ns_, due);
      }
      for (std::size_t i = 0; i < n; ++i) {
        send_packet(due[i], *peer);
      }
    }
    if (got == 0) {
      continue;  // nothing within 2 ms (or an empty datagram, which is no packet)
    }
    peer = from;
    auto packet = crtp::packet_from_frame({in.data(), got});
    if (!packet || silent_.load(std::memory_order_acquire)) {
      continue;
    }
    std::vector<std::uint8_t> reply;
    const crtp::Packet& q = *packet;
    if (q.port() == crtp::Port::kLog || q.port() == crtp::Port::kParam) {
      std::optional<crtp::Packet> answer;
      {
        std::lock_guard lock(mutex_);
        answer = services_.handle(q, now_ns() - boot_ns_);
      }
      if (answer) {
        send_packet(*answer, from);
      }
      continue;
    }
    const bool request = q.is(crtp::Port::kLink, 0) || q.is(crtp::Port::kLink, 1) ||
                         (q.is(crtp::Port::kPlatform, 1) && q.size == 1);
    if (request) {
      requests_.fetch_add(1, std::memory_order_acq_rel);
      int left = ignore_.load(std::memory_order_acquire);
      if (left > 0 && ignore_.compare_exchange_strong(left, left - 1, std::memory_order_acq_rel)) {
        continue;
      }
    }
    if (q.is(crtp::Port::kLink, 0)) {
      reply.assign(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(got));
    } else if (q.is(crtp::Port::kLink, 1)) {
      reply = {0xFD};
      const char banner[] = "Bitcraze Crazyflie";
      reply.insert(reply.end(), banner, banner + 18);
    } else if (q.is(crtp::Port::kPlatform, 1) && q.size == 1) {
      if (q.data[0] == 0) {
        reply = {0xDD, 0x00, 12, 0, 0, 0};
      } else if (q.data[0] == 1) {
        reply = {0xDD, 0x01, '2', '0', '2', '6', '.', '0', '4'};
      } else {
        reply = {0xDD, 0x02, 'C', 'F', '2', '.', '1'};
      }
    } else if (auto legacy = crtp::decode_legacy_setpoint(q)) {
      setpoints_.fetch_add(1, std::memory_order_acq_rel);
      note(legacy->thrust == 0 ? 'U' : 'S');
    } else if (q.is(crtp::Port::kGenericSetpoint, 0) && q.size == 1 && q.data[0] == 0) {
      stops_.fetch_add(1, std::memory_order_acq_rel);
      note('X');
    } else if (q.is(crtp::Port::kGenericSetpoint, 1)) {
      note('N');
    }
    if (reply.empty()) {
      continue;
    }
    std::string console;
    {
      std::lock_guard lock(mutex_);
      console = console_;
    }
    if (!console.empty()) {
      std::vector<std::uint8_t> text{0x00};  // port 0 (console), channel 0
      text.insert(text.end(), console.begin(), console.end());
      socket_.send_to(text, from);
    }
    socket_.send_to(reply, from);
  }
}

void UdpCrazyflie::send_packet(const crtp::Packet& p, const sockaddr_in& to) {
  std::vector<std::uint8_t> frame(p.frame_size());
  p.write_frame(frame);
  socket_.send_to(frame, to);
}

void UdpCrazyflie::note(char kind) {
  std::lock_guard lock(mutex_);
  if (log_.empty() || log_.back() != kind || (kind != 'U' && kind != 'S')) {
    log_ += kind;
  }
}

}  // namespace fbpf::tests
