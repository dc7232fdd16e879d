#include "core/proto/crtp/param.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/toc.hpp"

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::uint8_t kGroupBit = 0x80;
constexpr std::uint8_t kTypeMask = 0x0F;
constexpr std::uint8_t kSizeCodeMask = 0x03;

bool is_type(std::uint8_t nibble) {
  return nibble <= static_cast<std::uint8_t>(ParamType::kUint64) &&
         nibble != kParamFloatBit;  // a 1-byte float does not exist
}

bool is_float(ParamType type) {
  return (static_cast<std::uint8_t>(type) & kParamFloatBit) != 0;
}

bool is_unsigned(ParamType type) {
  return (static_cast<std::uint8_t>(type) & kParamUnsignedBit) != 0;
}

Packet param_packet(std::uint8_t channel) {
  Packet p;
  p.header = make_header(Port::kParam, channel);
  return p;
}

constexpr std::size_t kIdBytes = 2;

// A packet on param channel `channel` with at least `min_size` bytes.
Decoded<void> expect_param(const Packet& p, std::uint8_t channel, std::size_t min_size) {
  if (!p.is(Port::kParam, channel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size < min_size) {
    return decode_error(p.size == 0 ? DecodeError::kEmpty : DecodeError::kTooShort);
  }
  return {};
}

std::uint16_t read_id(const Packet& p) {
  return static_cast<std::uint16_t>(p.data[0] | p.data[1] << 8);
}

ParamValue value_of(ParamType type, const void* bytes) {
  ParamValue out{type, {}};
  std::memcpy(out.raw.data(), bytes, param_type_size(type));
  return out;
}

// An integer type's range, within ±2^53 (what a double holds exactly).
void integer_range(ParamType type, double& lo, double& hi) {
  constexpr double kMaxExactInteger = 9007199254740992.0;
  const int bits = static_cast<int>(param_type_size(type)) * 8;
  if (is_unsigned(type)) {
    lo = 0.0;
    hi = std::ldexp(1.0, bits) - 1.0;
  } else {
    lo = -std::ldexp(1.0, bits - 1);
    hi = std::ldexp(1.0, bits - 1) - 1.0;
  }
  lo = std::max(lo, -kMaxExactInteger);
  hi = std::min(hi, kMaxExactInteger);
}

}  // namespace

Decoded<ParamTypeByte> decode_param_type(std::uint8_t type_byte) {
  if ((type_byte & kGroupBit) != 0 || !is_type(type_byte & kTypeMask)) {
    return decode_error(DecodeError::kBadValue);
  }
  return ParamTypeByte{static_cast<ParamType>(type_byte & kTypeMask),
                       (type_byte & kParamReadOnlyBit) != 0, (type_byte & kParamCoreBit) != 0,
                       (type_byte & kParamExtendedBit) != 0};
}

std::size_t param_type_size(ParamType type) {
  return std::size_t{1} << (static_cast<unsigned>(type) & kSizeCodeMask);
}

const char* to_string(ParamType type) {
  constexpr const char* kNames[] = {"int8_t",  "int16_t",  "int32_t",  "int64_t",
                                    nullptr,   "FP16",     "float",    "double",
                                    "uint8_t", "uint16_t", "uint32_t", "uint64_t"};
  const auto i = static_cast<std::size_t>(type);
  return i < std::size(kNames) && kNames[i] != nullptr ? kNames[i] : "unknown";
}

Decoded<ParamValue> param_value_from_double(ParamType type, double value) {
  if (!std::isfinite(value) || !is_type(static_cast<std::uint8_t>(type))) {
    return decode_error(DecodeError::kBadValue);
  }
  if (is_float(type)) {
    const std::size_t n = param_type_size(type);
    const double limit = n == 2   ? 65504.0  // the largest half
                         : n == 4 ? static_cast<double>(std::numeric_limits<float>::max())
                                  : std::numeric_limits<double>::max();
    if (std::fabs(value) > limit) {
      return decode_error(DecodeError::kBadValue);
    }
    if (n == 2) {
      const std::uint16_t h = float_to_half(static_cast<float>(value));
      return value_of(type, &h);
    }
    if (n == 4) {
      const auto f = static_cast<float>(value);
      return value_of(type, &f);
    }
    return value_of(type, &value);
  }
  double lo = 0.0;
  double hi = 0.0;
  integer_range(type, lo, hi);
  if (value != std::trunc(value) || value < lo || value > hi) {
    return decode_error(DecodeError::kBadValue);
  }
  ParamValue out{type, {}};
  write_le_integer(value, param_type_size(type), !is_unsigned(type), out.raw.data());
  return out;
}

Decoded<ParamValue> param_value_from_bytes(ParamType type, std::span<const std::uint8_t> bytes) {
  if (bytes.size() < param_type_size(type)) {
    return decode_error(DecodeError::kTooShort);
  }
  return value_of(type, bytes.data());
}

double param_value_as_double(const ParamValue& value) {
  const std::size_t n = param_type_size(value.type);
  if (is_float(value.type)) {
    if (n == 2) {
      return static_cast<double>(
          half_to_float(static_cast<std::uint16_t>(value.raw[0] | value.raw[1] << 8)));
    }
    if (n == 4) {
      float f = 0.0F;
      std::memcpy(&f, value.raw.data(), sizeof f);
      return static_cast<double>(f);
    }
    double d = 0.0;
    std::memcpy(&d, value.raw.data(), sizeof d);
    return d;
  }
  return read_le_integer(value.bytes(), !is_unsigned(value.type));
}

Packet encode_param_read(std::uint16_t id) {
  Packet p = param_packet(kParamReadChannel);
  PayloadWriter(p).u16(id);
  return p;
}

Decoded<ParamReadReply> decode_param_read_reply(const Packet& p) {
  if (auto ok = expect_param(p, kParamReadChannel, kIdBytes + 1); !ok) {
    return decode_error(ok.error());
  }
  ParamReadReply r;
  r.id = read_id(p);
  r.error = p.data[2];
  if (r.error == 0) {
    r.value = p.payload().subspan(kIdBytes + 1);
    if (r.value.empty()) {
      return decode_error(DecodeError::kTooShort);
    }
  }
  return r;
}

Packet encode_param_write(std::uint16_t id, const ParamValue& value) {
  Packet p = param_packet(kParamWriteChannel);
  PayloadWriter w(p);
  w.u16(id);
  w.bytes(value.bytes());
  return p;
}

Decoded<ParamWrite> decode_param_write(const Packet& p) {
  if (auto ok = expect_param(p, kParamWriteChannel, kIdBytes + 1); !ok) {
    return decode_error(ok.error());
  }
  return ParamWrite{read_id(p), p.payload().subspan(kIdBytes)};
}

WriteEchoCheck check_write_echo(std::uint16_t id, const ParamValue& sent, const ParamWrite& echo) {
  const auto bytes = sent.bytes();
  if (echo.id != id) {
    return {WriteEcho::kMismatch, 0};
  }
  if (std::equal(bytes.begin(), bytes.end(), echo.value.begin(), echo.value.end())) {
    return {WriteEcho::kConfirmed, 0};
  }
  if (echo.value.size() == 1 && bytes.size() > 1) {
    return {WriteEcho::kFirmwareError, echo.value[0]};
  }
  return {WriteEcho::kMismatch, 0};
}

namespace {
constexpr std::uint8_t kMiscSetByName = 0x00;
}  // namespace

Decoded<Packet> encode_param_set_by_name(std::string_view group, std::string_view name,
                                         std::uint8_t type_byte, const ParamValue& value) {
  if (1 + group.size() + 1 + name.size() + 1 + 1 + value.bytes().size() > kMaxDataBytes) {
    return decode_error(DecodeError::kOversize);
  }
  Packet p = param_packet(kParamMiscChannel);
  PayloadWriter w(p);
  w.u8(kMiscSetByName);
  write_toc_name(w, group);
  write_toc_name(w, name);
  w.u8(type_byte);
  w.bytes(value.bytes());
  return p;
}

Decoded<SetByNameReply> decode_param_set_by_name_reply(const Packet& p) {
  if (auto ok = expect_typed(p, Port::kParam, kParamMiscChannel, kMiscSetByName); !ok) {
    return decode_error(ok.error());
  }
  std::size_t offset = 1;
  const auto group = read_toc_name(p.payload(), offset);
  const auto name = group ? read_toc_name(p.payload(), offset) : std::nullopt;
  if (!group || !name) {
    return decode_error(DecodeError::kBadValue);
  }
  if (offset >= p.size) {
    return decode_error(DecodeError::kTooShort);
  }
  return SetByNameReply{*group, *name, p.data[offset]};
}

Decoded<std::uint16_t> decode_param_read_request(const Packet& p) {
  if (auto ok = expect_param(p, kParamReadChannel, kIdBytes); !ok) {
    return decode_error(ok.error());
  }
  return read_id(p);
}

Packet encode_param_read_reply(std::uint16_t id, const ParamValue& value) {
  Packet p = param_packet(kParamReadChannel);
  PayloadWriter w(p);
  w.u16(id);
  w.u8(0);
  w.bytes(value.bytes());
  return p;
}

Packet encode_param_error_reply(std::uint8_t channel, std::uint16_t id, std::uint8_t error) {
  Packet p = param_packet(channel);
  PayloadWriter w(p);
  w.u16(id);
  w.u8(error);
  return p;
}

}  // namespace fbpf::core::proto::crtp
