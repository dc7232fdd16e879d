#include "core/proto/natnet/latency.hpp"

#include <limits>

#include "core/common/units.hpp"

namespace fbpf::core::proto::natnet {

namespace {

// The product ticks x 1e9 needs up to 94 bits.
__extension__ using Wide = unsigned __int128;
constexpr std::int64_t kMaxNs = std::numeric_limits<std::int64_t>::max();

// a + b and a - b, saturated at the int64 range (a hostile clock must not wrap time around).
std::int64_t add_saturated(std::int64_t a, std::int64_t b) {
  std::int64_t sum = 0;
  if (__builtin_add_overflow(a, b, &sum)) return b > 0 ? kMaxNs : -kMaxNs - 1;
  return sum;
}
std::int64_t sub_saturated(std::int64_t a, std::int64_t b) {
  std::int64_t difference = 0;
  if (__builtin_sub_overflow(a, b, &difference)) return b < 0 ? kMaxNs : -kMaxNs - 1;
  return difference;
}

double ticks_to_seconds(std::uint64_t ticks, std::uint64_t frequency_hz) {
  return static_cast<double>(ticks) / static_cast<double>(frequency_hz);
}

}  // namespace

std::int64_t ticks_to_ns(std::uint64_t ticks, std::uint64_t clock_frequency_hz) {
  if (clock_frequency_hz == 0) {
    return 0;
  }
  const Wide ns = static_cast<Wide>(ticks) * static_cast<Wide>(kNsPerS) / clock_frequency_hz;
  return ns > static_cast<Wide>(kMaxNs) ? kMaxNs : static_cast<std::int64_t>(ns);
}

FrameLatency frame_latency(const FrameOfData& frame, std::uint64_t clock_frequency_hz) {
  FrameLatency latency;
  if (!frame.has_high_res_stamps || clock_frequency_hz == 0) {
    return latency;
  }
  if (frame.mid_exposure_ticks != 0 && frame.transmit_ticks >= frame.mid_exposure_ticks) {
    latency.system_valid = true;
    latency.system_s =
        ticks_to_seconds(frame.transmit_ticks - frame.mid_exposure_ticks, clock_frequency_hz);
  }
  if (frame.data_received_ticks != 0 && frame.transmit_ticks >= frame.data_received_ticks) {
    latency.software_valid = true;
    latency.software_s =
        ticks_to_seconds(frame.transmit_ticks - frame.data_received_ticks, clock_frequency_hz);
  }
  return latency;
}

void ClockSync::set_frequency(std::uint64_t clock_frequency_hz) {
  if (clock_frequency_hz != frequency_hz_) {
    frequency_hz_ = clock_frequency_hz;
    reset();
  }
}

bool ClockSync::add_exchange(std::int64_t t_send_ns, std::int64_t t_receive_ns,
                             std::uint64_t server_ticks) {
  if (frequency_hz_ == 0 || t_receive_ns < t_send_ns) {
    return false;
  }
  Sample sample;
  sample.round_trip_ns = t_receive_ns - t_send_ns;
  const std::int64_t server_ns = ticks_to_ns(server_ticks, frequency_hz_);
  sample.offset_ns = sub_saturated(t_send_ns + sample.round_trip_ns / 2, server_ns);
  samples_[next_] = sample;
  next_ = (next_ + 1) % kWindow;
  if (count_ < kWindow) {
    ++count_;
  }
  return true;
}

const ClockSync::Sample* ClockSync::best() const {
  const Sample* best = nullptr;
  for (std::size_t i = 0; i < count_; ++i) {
    if (best == nullptr || samples_[i].round_trip_ns < best->round_trip_ns) {
      best = &samples_[i];
    }
  }
  return best;
}

std::int64_t ClockSync::offset_ns() const {
  const Sample* sample = best();
  return sample != nullptr ? sample->offset_ns : 0;
}

std::int64_t ClockSync::best_round_trip_ns() const {
  const Sample* sample = best();
  return sample != nullptr ? sample->round_trip_ns : 0;
}

std::int64_t ClockSync::to_client_ns(std::uint64_t ticks) const {
  return add_saturated(ticks_to_ns(ticks, frequency_hz_), offset_ns());
}

void ClockSync::reset() {
  samples_ = {};
  next_ = 0;
  count_ = 0;
}

}  // namespace fbpf::core::proto::natnet
