// The param port (2): the Crazyflie's settings, read and written by TOC id (docs/crtp.md §8.3;
// firmware param_logic.c; Bitcraze docs crtp_parameters). The TOC (channel 0) is toc.hpp.
// After a v2 TOC request the firmware reads ids as u16:
//   1:read   [id u16]          → [id u16, 0, value]   or [id u16, ENOENT]
//   2:write  [id u16, value]   → the same packet back (the echo)   or [id u16, ENOENT];
//                                a read-only parameter gets no answer at all
//   3:misc   [0x00, group\0, name\0, type u8, value] (set by name) → [0x00, group\0, name\0, errno]
// Type byte: bits 0-1 size (1, 2, 4, 8 bytes), bit 2 float, bit 3 unsigned, bit 4 extended
// (persistent storage), bit 5 core, bit 6 read-only (param.h).
// Thread context: any; no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::proto::crtp {

// The low nibble of the type byte (param.h; cflib param.py names the same codes): the size code
// in bits 0-1 (1, 2, 4, 8 bytes), then the float and the unsigned bit.
inline constexpr std::uint8_t kParamSigned = 0x00;  // the firmware's PARAM_SIGNED, no bit
inline constexpr std::uint8_t kParamFloatBit = 0x04;
inline constexpr std::uint8_t kParamUnsignedBit = 0x08;
enum class ParamType : std::uint8_t {
  kInt8 = kParamSigned | 0,
  kInt16 = kParamSigned | 1,
  kInt32 = kParamSigned | 2,
  kInt64 = kParamSigned | 3,
  kFp16 = kParamFloatBit | 1,
  kFloat = kParamFloatBit | 2,
  kDouble = kParamFloatBit | 3,
  kUint8 = kParamUnsignedBit | 0,
  kUint16 = kParamUnsignedBit | 1,
  kUint32 = kParamUnsignedBit | 2,
  kUint64 = kParamUnsignedBit | 3,
};
[[nodiscard]] std::size_t param_type_size(ParamType type);
[[nodiscard]] const char* to_string(ParamType type);  // "uint8_t" ... "double", "FP16"

// The high bits of the type byte.
inline constexpr std::uint8_t kParamReadOnlyBit = 0x40;
inline constexpr std::uint8_t kParamCoreBit = 0x20;
inline constexpr std::uint8_t kParamExtendedBit = 0x10;
struct ParamTypeByte {
  ParamType type = ParamType::kUint8;
  bool read_only = false;
  bool core = false;
  bool extended = false;  // has extended info (persistent storage) via the misc channel
};
// kBadValue for a group marker (bit 7) or a nibble that is no type.
[[nodiscard]] Decoded<ParamTypeByte> decode_param_type(std::uint8_t type_byte);

// The errors only parameters give (log.hpp has the others): firmware_error_name() names them.
inline constexpr std::uint8_t kErrAccess = 13;   // EACCES: the parameter is read-only
inline constexpr std::uint8_t kErrInvalid = 22;  // EINVAL: wrong type for the parameter

// A value as it goes on the wire: its type and its little-endian bytes.
struct ParamValue {
  ParamType type = ParamType::kUint8;
  std::array<std::uint8_t, 8> raw{};
  [[nodiscard]] std::span<const std::uint8_t> bytes() const {
    return {raw.data(), param_type_size(type)};
  }
};
// kBadValue when `value` is not finite, not a whole number for an integer type, or outside the
// type's range (64-bit integers: within ±2^53, what a double holds exactly).
[[nodiscard]] Decoded<ParamValue> param_value_from_double(ParamType type, double value);
// The first param_type_size(type) bytes; kTooShort with fewer.
[[nodiscard]] Decoded<ParamValue> param_value_from_bytes(ParamType type,
                                                         std::span<const std::uint8_t> bytes);
[[nodiscard]] double param_value_as_double(const ParamValue& value);

inline constexpr std::uint8_t kParamReadChannel = 1;
[[nodiscard]] Packet encode_param_read(std::uint16_t id);
struct ParamReadReply {
  std::uint16_t id = 0;
  std::uint8_t error = 0;  // firmware errno (firmware_error_name in log.hpp); 0: `value` valid
  std::span<const std::uint8_t> value;
};
// kTooShort below 3 bytes.
[[nodiscard]] Decoded<ParamReadReply> decode_param_read_reply(const Packet& p);

inline constexpr std::uint8_t kParamWriteChannel = 2;
[[nodiscard]] Packet encode_param_write(std::uint16_t id, const ParamValue& value);
// A write as sent, and the echo that answers it: id and value bytes. kTooShort below 3 bytes.
struct ParamWrite {
  std::uint16_t id = 0;
  std::span<const std::uint8_t> value;
};
[[nodiscard]] Decoded<ParamWrite> decode_param_write(const Packet& p);

// What the echo of a write says.
enum class WriteEcho : std::uint8_t {
  kConfirmed,      // id and value bytes as sent
  kMismatch,       // another id, or other value bytes
  kFirmwareError,  // [id, errno] where the value needed more bytes (`error` says which)
};
struct WriteEchoCheck {
  WriteEcho result = WriteEcho::kMismatch;
  std::uint8_t error = 0;
};
[[nodiscard]] WriteEchoCheck check_write_echo(std::uint16_t id, const ParamValue& sent,
                                              const ParamWrite& echo);

inline constexpr std::uint8_t kParamMiscChannel = 3;
// Set by name (misc channel): kOversize when group, name and value do not fit one packet.
[[nodiscard]] Decoded<Packet> encode_param_set_by_name(std::string_view group,
                                                       std::string_view name,
                                                       std::uint8_t type_byte,
                                                       const ParamValue& value);
struct SetByNameReply {
  std::string_view group;
  std::string_view name;
  std::uint8_t error = 0;
};
[[nodiscard]] Decoded<SetByNameReply> decode_param_set_by_name_reply(const Packet& p);

// The Crazyflie's side.
[[nodiscard]] Decoded<std::uint16_t> decode_param_read_request(const Packet& p);
[[nodiscard]] Packet encode_param_read_reply(std::uint16_t id, const ParamValue& value);
// [id u16, errno] on the read or the write channel.
[[nodiscard]] Packet encode_param_error_reply(std::uint8_t channel, std::uint16_t id,
                                              std::uint8_t error);

}  // namespace fbpf::core::proto::crtp
