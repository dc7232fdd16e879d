// A CRTP packet: one header byte and at most 30 data bytes (docs/crtp.md §2).
// Header = port (bits 7-4) | link bits (3-2) | channel (1-0). The link bits are 0b11 on every
// packet this codec builds (as cflib, "legacy support of the bootloader"); a safelink link
// rewrites them with its sequence bits just before sending.
// Thread context: any; nothing here allocates, throws or blocks.
#pragma once

#include <array>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "core/common/expected.hpp"

namespace fbpf::core::proto::crtp {

// CRTP_MAX_DATA_SIZE: the firmware copies at most header + 30 bytes per radio packet.
inline constexpr std::size_t kMaxDataBytes = 30;
// Header plus data: the largest frame put on the radio or in a datagram.
inline constexpr std::size_t kMaxFrameBytes = kMaxDataBytes + 1;

// The ports fbpf uses (firmware crtp.h).
enum class Port : std::uint8_t {
  kConsole = 0,
  kParam = 2,
  kCommander = 3,  // legacy roll/pitch/yaw-rate/thrust
  kMem = 4,
  kLog = 5,
  kLocalization = 6,
  kGenericSetpoint = 7,
  kHighLevel = 8,
  kSupervisor = 9,  // protocol >= 12
  kPlatform = 13,
  kLink = 15,
};

// Link bits that cflib sets on every packet it builds.
inline constexpr std::uint8_t kLinkBitsMask = 0x0C;
// The null packet (port 15, channel 3): a poll that carries nothing.
inline constexpr std::uint8_t kNullHeader = 0xFF;

[[nodiscard]] constexpr std::uint8_t make_header(Port port, std::uint8_t channel) {
  return static_cast<std::uint8_t>((static_cast<unsigned>(port) & 0x0Fu) << 4 | kLinkBitsMask |
                                   (channel & 0x03u));
}

// The firmware's null test: port 15 channel 3 whatever the link bits ((hdr & 0xF3) == 0xF3).
[[nodiscard]] constexpr bool is_null_header(std::uint8_t header) {
  return (header & 0xF3u) == 0xF3u;
}

// Why bytes could not be taken as a packet (or a packet as a message). No allocation: RT paths
// count these; to_string() names them for logs and tools.
enum class DecodeError : std::uint8_t {
  kEmpty,      // zero bytes where at least a header was needed
  kOversize,   // more bytes than the layout allows
  kTooShort,   // fewer bytes than the layout needs
  kWrongPort,  // a packet of another port/channel than the decoder reads
  kWrongType,  // the command/type byte is not the one this decoder reads
  kBadValue,   // a field out of its range (e.g. a non-finite float, a bad status byte)
};

[[nodiscard]] const char* to_string(DecodeError error);

template <class T>
using Decoded = Expected<T, DecodeError>;

[[nodiscard]] inline Unexpected<DecodeError> decode_error(DecodeError error) {
  return Unexpected<DecodeError>(error);
}

struct Packet {
  std::uint8_t header = kNullHeader;
  std::uint8_t size = 0;  // data bytes used, 0..kMaxDataBytes
  std::array<std::uint8_t, kMaxDataBytes> data{};

  [[nodiscard]] constexpr Port port() const { return static_cast<Port>(header >> 4); }
  [[nodiscard]] constexpr std::uint8_t channel() const { return header & 0x03u; }
  [[nodiscard]] constexpr bool is_null() const { return is_null_header(header); }
  [[nodiscard]] constexpr bool is(Port p, std::uint8_t ch) const {
    return port() == p && channel() == ch;
  }
  [[nodiscard]] std::span<const std::uint8_t> payload() const { return {data.data(), size}; }
  // Header and data as they go on the link: 1 + size bytes.
  [[nodiscard]] std::size_t frame_size() const { return std::size_t{1} + size; }
  // Copies header + data into `out` (at least frame_size() bytes); returns frame_size().
  std::size_t write_frame(std::span<std::uint8_t> out) const;

  // Equal header, size and used data bytes.
  friend bool operator==(const Packet& a, const Packet& b) {
    return a.header == b.header && a.size == b.size &&
           std::memcmp(a.data.data(), b.data.data(), a.size) == 0;
  }
};

// The one-byte null packet 0xFF.
[[nodiscard]] constexpr Packet null_packet() {
  return Packet{};
}

// A frame (header + 0..30 data bytes) as received from a link. Empty → kEmpty, more than 31
// bytes → kOversize.
[[nodiscard]] Decoded<Packet> packet_from_frame(std::span<const std::uint8_t> frame);

// Checks that `p` is on port:channel and its first data byte is `type` (the command or type byte
// that most messages start with): kWrongPort, kEmpty or kWrongType otherwise.
[[nodiscard]] Decoded<void> expect_typed(const Packet& p, Port port, std::uint8_t channel,
                                         std::uint8_t type);

// Little-endian field writer for encoders; a layout error is a bug (asserted) since encoders
// write fixed layouts that fit in 30 bytes.
// Inline: the control thread encodes a setpoint and a pose every tick (bench_radio).
class PayloadWriter {
 public:
  explicit PayloadWriter(Packet& packet) : packet_(packet) { packet_.size = 0; }
  void u8(std::uint8_t v) { put(&v, sizeof v); }
  void u16(std::uint16_t v) { put(&v, sizeof v); }
  void i16(std::int16_t v) { put(&v, sizeof v); }
  void u32(std::uint32_t v) { put(&v, sizeof v); }
  void f32(float v) { put(&v, sizeof v); }
  void bytes(std::span<const std::uint8_t> v) { put(v.data(), v.size()); }

 private:
  // Native bytes are little-endian (static_assert in packet.cpp).
  void put(const void* v, std::size_t n) {
    if (n == 0) {
      return;  // memcpy from an empty span's null pointer is undefined
    }
    assert(packet_.size + n <= kMaxDataBytes && "encoder layout exceeds 30 bytes");
    std::memcpy(packet_.data.data() + packet_.size, v, n);
    packet_.size = static_cast<std::uint8_t>(packet_.size + n);
  }
  Packet& packet_;
};

// Little-endian field reader for decoders: reading past the end sets failed() and yields 0.
class PayloadReader {
 public:
  explicit PayloadReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint8_t u8() { return read<std::uint8_t>(); }
  std::uint16_t u16() { return read<std::uint16_t>(); }
  std::int16_t i16() { return read<std::int16_t>(); }
  std::uint32_t u32() { return read<std::uint32_t>(); }
  std::int32_t i32() { return read<std::int32_t>(); }
  float f32() { return read<float>(); }
  [[nodiscard]] bool failed() const { return failed_; }
  [[nodiscard]] std::size_t remaining() const { return bytes_.size() - offset_; }
  [[nodiscard]] std::span<const std::uint8_t> rest() const { return bytes_.subspan(offset_); }

 private:
  bool take(void* out, std::size_t n);
  // The next sizeof(T) bytes as a T (native bytes are little-endian), or 0 past the end.
  template <class T>
  T read() {
    T v{};
    take(&v, sizeof v);
    return v;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t offset_ = 0;
  bool failed_ = false;
};

// A little-endian integer of bytes.size() bytes (1..8), sign-extended when `is_signed`, as a
// double (exact within ±2^53). The log and param decoders read every integer type with it.
[[nodiscard]] double read_le_integer(std::span<const std::uint8_t> bytes, bool is_signed);
// `value` rounded and clamped to the range of a `size`-byte integer (1..8 bytes; 8-byte ranges
// are cut to ±2^53), written little-endian into out[0..size); non-finite values give 0.
void write_le_integer(double value, std::size_t size, bool is_signed, std::uint8_t* out);

// Saturating conversion of a physical value to a scaled i16 field (mm, mm/s, mrad/s):
// non-finite → 0, beyond the range → the nearest limit.
[[nodiscard]] std::int16_t saturate_i16(double value);

}  // namespace fbpf::core::proto::crtp
