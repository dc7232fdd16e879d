// One link to one Crazyflie (real over a Crazyradio, or simulated over UDP). The interface the
// radio thread drives; tools use it directly. docs/design.md §2: one small interface per device
// kind, the backend chosen by URI (open_link.hpp). Thread context: thread-bound. After open,
// exchange()/receive() are RT-safe in steady state: no allocation, no locks, bounded blocking (the
// link-cpp timeouts: 100 ms out, 10 ms in). Only a reopen after a failure allocates (libusb
// enumeration).
#pragma once

#include <cstdint>

#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/packet.hpp"

namespace fbpf::drivers::radio {

namespace crtp = core::proto::crtp;

enum class LinkError : std::uint8_t {
  kNone,          // delivered: acked (radio) or sent (UDP)
  kNoAck,         // the radio sent it but got no ack after its retries
  kTimeout,       // the dongle did not answer the transfer in time
  kDisconnected,  // the dongle is gone (unplugged) or not open; reopening is in progress
  kIo,            // another USB or socket error
  kBadResponse,   // the dongle or peer answered bytes that do not decode
};
[[nodiscard]] const char* to_string(LinkError error);

struct Exchange {
  LinkError error = LinkError::kNone;
  crtp::AckStatus status;  // radio only
  // A downlink packet that is not an empty null ack.
  bool has_downlink = false;
  crtp::Packet downlink;
};

// Counters since the link was created, and the cflib-style quality over the last 100 packets.
struct LinkCounters {
  std::uint64_t sent = 0;
  std::uint64_t acked = 0;
  std::uint64_t no_ack = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t io_errors = 0;
  std::uint64_t bad_responses = 0;
  std::uint64_t downlink_packets = 0;
  std::uint64_t safelink_dropped = 0;  // acks whose down bit said "repeat": payload ignored
  std::uint64_t disconnects = 0;
  std::uint64_t reopens = 0;
  std::uint32_t consecutive_failures = 0;
  // Mean of (10 - retries) × 10 over the last 100 acked packets (cflib), percent; 100 for UDP.
  float link_quality_pct = 0.0F;
  // Acked share of the last 100 packets sent, [0, 1].
  float ack_rate = 0.0F;
  bool connected = false;
  bool safelink = false;
  // False for UDP: nothing is acked there, `acked` counts datagrams the socket took, and quality
  // and ack rate mean nothing (replies to echo packets are what can be measured).
  bool has_acks = true;
};

class Link {
 public:
  virtual ~Link() = default;

  // Sends one packet and returns what came back. A failed packet is not retried here: the
  // caller resends it (the radio link keeps its safelink bits, so the bytes are the same).
  virtual Exchange exchange(const crtp::Packet& up, std::int64_t now_ns) = 0;

  // Waits up to `timeout_ns` for a downlink packet without sending. Radio links return false at
  // once: their downlink comes only in acks (poll with null packets).
  virtual bool receive(crtp::Packet& out, std::int64_t timeout_ns) = 0;

  // True when downlink needs polling with null packets (radio), false for UDP.
  [[nodiscard]] virtual bool needs_polling() const = 0;
  // True when the radio thread polls with null packets while it has nothing else to send (the
  // URI's autoping, default on). Requests that wait for a reply poll regardless.
  [[nodiscard]] virtual bool polls_when_idle() const { return needs_polling(); }
  // A descriptor that polls readable when receive() has a packet waiting (UDP: the socket), or
  // -1 (radio: downlink only in acks). The radio thread waits on it beside its wake-up.
  [[nodiscard]] virtual int readable_fd() const { return -1; }

  [[nodiscard]] virtual const LinkCounters& counters() const = 0;
};

// cflib's statistics over a window of the last 100 packets. Thread-bound (the link's thread).
class LinkQualityWindow {
 public:
  static constexpr int kWindow = 100;
  static constexpr int kMaxRetriesForQuality = 10;

  // One packet sent: whether it was acked and with how many hardware retries.
  void add(bool acked, std::uint8_t retries);
  void update(LinkCounters& counters) const;

 private:
  std::uint8_t acked_[kWindow] = {};
  std::uint8_t quality_[kWindow] = {};  // (10 - retries) * 10, for acked packets
  int sent_index_ = 0;
  int sent_count_ = 0;
  int acked_in_window_ = 0;
  int quality_index_ = 0;
  int quality_count_ = 0;
  int quality_sum_ = 0;
};

}  // namespace fbpf::drivers::radio
