#include "core/proto/crtp/packet.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <limits>

namespace fbpf::core::proto::crtp {

static_assert(std::endian::native == std::endian::little,
              "CRTP is little-endian; the field writers copy native bytes");

const char* to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kEmpty:
      return "empty";
    case DecodeError::kOversize:
      return "oversize";
    case DecodeError::kTooShort:
      return "too short";
    case DecodeError::kWrongPort:
      return "wrong port or channel";
    case DecodeError::kWrongType:
      return "wrong type";
    case DecodeError::kBadValue:
      return "bad value";
  }
  return "unknown";
}

std::size_t Packet::write_frame(std::span<std::uint8_t> out) const {
  assert(out.size() >= frame_size() && size <= kMaxDataBytes);
  out[0] = header;
  std::memcpy(out.data() + 1, data.data(), size);
  return frame_size();
}

Decoded<Packet> packet_from_frame(std::span<const std::uint8_t> frame) {
  if (frame.empty()) {
    return decode_error(DecodeError::kEmpty);
  }
  if (frame.size() > kMaxFrameBytes) {
    return decode_error(DecodeError::kOversize);
  }
  Packet packet;
  packet.header = frame[0];
  packet.size = static_cast<std::uint8_t>(frame.size() - 1);
  std::memcpy(packet.data.data(), frame.data() + 1, packet.size);
  return packet;
}

Decoded<void> expect_typed(const Packet& p, Port port, std::uint8_t channel, std::uint8_t type) {
  if (!p.is(port, channel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size == 0) {
    return decode_error(DecodeError::kEmpty);
  }
  if (p.data[0] != type) {
    return decode_error(DecodeError::kWrongType);
  }
  return {};
}

bool PayloadReader::take(void* out, std::size_t n) {
  if (failed_ || remaining() < n) {
    failed_ = true;
    std::memset(out, 0, n);
    return false;
  }
  std::memcpy(out, bytes_.data() + offset_, n);
  offset_ += n;
  return true;
}

double read_le_integer(std::span<const std::uint8_t> bytes, bool is_signed) {
  const std::size_t n = std::min(bytes.size(), sizeof(std::uint64_t));
  if (n == 0) {
    return 0.0;
  }
  std::uint64_t bits = 0;
  std::memcpy(&bits, bytes.data(), n);
  if (!is_signed) {
    return static_cast<double>(bits);
  }
  const auto shift = static_cast<unsigned>(64 - n * 8);  // sign-extend from n bytes
  return static_cast<double>(static_cast<std::int64_t>(bits << shift) >> shift);
}

void write_le_integer(double value, std::size_t size, bool is_signed, std::uint8_t* out) {
  constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53
  const int bits = static_cast<int>(std::min(size, sizeof(std::uint64_t))) * 8;
  const double lo = is_signed ? std::max(-std::ldexp(1.0, bits - 1), -kMaxExactInteger) : 0.0;
  const double hi = std::min(std::ldexp(1.0, is_signed ? bits - 1 : bits) - 1.0, kMaxExactInteger);
  const auto v =
      std::isfinite(value) ? static_cast<std::int64_t>(std::clamp(std::round(value), lo, hi)) : 0;
  // Two's complement, little-endian: the low bytes of the 64-bit value are the narrow one.
  std::memcpy(out, &v, static_cast<std::size_t>(bits / 8));
}

std::int16_t saturate_i16(double value) {
  if (!std::isfinite(value)) {
    return 0;
  }
  constexpr double kMin = std::numeric_limits<std::int16_t>::min();
  constexpr double kMax = std::numeric_limits<std::int16_t>::max();
  return static_cast<std::int16_t>(std::lround(std::clamp(value, kMin, kMax)));
}

}  // namespace fbpf::core::proto::crtp
