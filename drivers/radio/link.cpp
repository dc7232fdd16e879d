#include "drivers/radio/link.hpp"

#include <algorithm>

namespace fbpf::drivers::radio {

const char* to_string(LinkError error) {
  switch (error) {
    case LinkError::kNone:
      return "ok";
    case LinkError::kNoAck:
      return "no ack";
    case LinkError::kTimeout:
      return "timeout";
    case LinkError::kDisconnected:
      return "disconnected";
    case LinkError::kIo:
      return "I/O error";
    case LinkError::kBadResponse:
      return "bad response";
  }
  return "unknown";
}

void LinkQualityWindow::add(bool acked, std::uint8_t retries) {
  if (sent_count_ == kWindow) {
    acked_in_window_ -= acked_[sent_index_];
  } else {
    ++sent_count_;
  }
  acked_[sent_index_] = acked ? 1 : 0;
  acked_in_window_ += acked_[sent_index_];
  sent_index_ = (sent_index_ + 1) % kWindow;
  if (!acked) {
    return;
  }
  const int quality = std::max(0, kMaxRetriesForQuality - static_cast<int>(retries)) * 10;
  if (quality_count_ == kWindow) {
    quality_sum_ -= quality_[quality_index_];
  } else {
    ++quality_count_;
  }
  quality_[quality_index_] = static_cast<std::uint8_t>(quality);
  quality_sum_ += quality;
  quality_index_ = (quality_index_ + 1) % kWindow;
}

void LinkQualityWindow::update(LinkCounters& counters) const {
  counters.ack_rate = sent_count_ == 0
                          ? 0.0F
                          : static_cast<float>(acked_in_window_) / static_cast<float>(sent_count_);
  counters.link_quality_pct =
      quality_count_ == 0 ? 0.0F
                          : static_cast<float>(quality_sum_) / static_cast<float>(quality_count_);
}

}  // namespace fbpf::drivers::radio
