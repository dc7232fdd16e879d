#include "core/proto/natnet/latency.hpp"

#include "core/common/units.hpp"

namespace fbpf::core::proto::natnet {

namespace {

// In uint64, as the tick counts it multiplies.
constexpr auto kNsPerSUnsigned = static_cast<std::uint64_t>(kNsPerS);

double ticks_to_seconds(std::uint64_t ticks, std::uint64_t frequency_hz) {
  return static_cast<double>(ticks) / static_cast<double>(frequency_hz);
}

}  // namespace

std::int64_t ticks_to_ns(std::uint64_t ticks, std::uint64_t clock_frequency_hz) {
  if (clock_frequency_hz == 0) {
    return 0;
  }
  const std::uint64_t seconds = ticks / clock_frequency_hz;
  const std::uint64_t rest = ticks % clock_frequency_hz;
  return static_cast<std::int64_t>(seconds * kNsPerSUnsigned +
                                   rest * kNsPerSUnsigned / clock_frequency_hz);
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
  sample.offset_ns = t_send_ns + sample.round_trip_ns / 2 - server_ns;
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
  return ticks_to_ns(ticks, frequency_hz_) + offset_ns();
}

void ClockSync::reset() {
  samples_ = {};
  next_ = 0;
  count_ = 0;
}

}  // namespace fbpf::core::proto::natnet
