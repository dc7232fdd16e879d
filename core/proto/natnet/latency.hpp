// Latency from a frame's high-resolution stamps (NatNet 3.0+), and a mapping from the server's
// clock to the client's CLOCK_MONOTONIC from echo exchanges (Cristian's method).
// Definitions: research note §7 (OptiTrack's latency-measurements page; SDK SampleClient).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/proto/natnet/messages.hpp"

namespace fbpf::core::proto::natnet {

// Server ticks to nanoseconds at `clock_frequency_hz`: floor(ticks x 1e9 / frequency), exact for
// any ticks and frequency, saturated at INT64_MAX (292 years); 0 when the frequency is 0.
[[nodiscard]] std::int64_t ticks_to_ns(std::uint64_t ticks, std::uint64_t clock_frequency_hz);

struct FrameLatency {
  // (transmit − mid-exposure) / frequency: camera exposure to Motive sending. Valid only with
  // a non-zero mid-exposure stamp (Ethernet cameras) and a known frequency.
  bool system_valid = false;
  double system_s = 0.0;
  // (transmit − data received) / frequency: Motive's processing and packetizing.
  bool software_valid = false;
  double software_s = 0.0;
};

[[nodiscard]] FrameLatency frame_latency(const FrameOfData& frame,
                                         std::uint64_t clock_frequency_hz);

// Maps server ticks to client CLOCK_MONOTONIC nanoseconds. Each echo exchange gives one
// sample: the server read `server_ticks` somewhere between the client's send and receive
// times; Cristian's estimate puts it at the midpoint, with an error of at most half the round
// trip. The mapping uses the sample of smallest round trip among the last kWindow (old ones
// age out, so slow drift between the clocks is followed). Thread context: thread-bound; no
// allocation.
class ClockSync {
 public:
  static constexpr std::size_t kWindow = 16;

  explicit ClockSync(std::uint64_t clock_frequency_hz = 0) : frequency_hz_(clock_frequency_hz) {}

  void set_frequency(std::uint64_t clock_frequency_hz);
  [[nodiscard]] std::uint64_t frequency_hz() const { return frequency_hz_; }

  // One exchange: the request left at `t_send_ns` and the response, carrying `server_ticks`,
  // arrived at `t_receive_ns` (both client CLOCK_MONOTONIC). Returns false (and ignores the
  // sample) for a negative round trip or an unknown frequency.
  bool add_exchange(std::int64_t t_send_ns, std::int64_t t_receive_ns, std::uint64_t server_ticks);

  [[nodiscard]] bool synchronized() const { return count_ > 0; }
  // Client time minus server time (ns) of the best sample; 0 before the first.
  [[nodiscard]] std::int64_t offset_ns() const;
  // The best sample's round trip (ns): twice the bound on the mapping's error.
  [[nodiscard]] std::int64_t best_round_trip_ns() const;
  // Client CLOCK_MONOTONIC ns at which the server's clock read `ticks`. Meaningful only when
  // synchronized().
  // Saturated at the int64 range.
  [[nodiscard]] std::int64_t to_client_ns(std::uint64_t ticks) const;
  void reset();

 private:
  struct Sample {
    std::int64_t round_trip_ns = 0;
    std::int64_t offset_ns = 0;
  };
  [[nodiscard]] const Sample* best() const;

  std::uint64_t frequency_hz_ = 0;
  std::array<Sample, kWindow> samples_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

}  // namespace fbpf::core::proto::natnet
