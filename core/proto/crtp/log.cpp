#include "core/proto/crtp/log.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <iterator>
#include <limits>

#include "core/proto/crtp/param.hpp"

namespace fbpf::core::proto::crtp {

namespace {

constexpr std::size_t kVariableBytes = 3;  // type u8, id u16
constexpr std::size_t kDataHeaderBytes = 4;
constexpr std::uint8_t kTypeMask = 0x0F;

Packet control_packet() {
  Packet p;
  p.header = make_header(Port::kLog, kLogControlChannel);
  return p;
}

// [command, block, extra...]
Packet control(LogCommand command, std::uint8_t block, std::span<const std::uint8_t> extra = {}) {
  Packet p = control_packet();
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(command));
  w.u8(block);
  w.bytes(extra);
  return p;
}

// A control packet (either way) whose first byte is a command the firmware knows.
Decoded<void> expect_control(const Packet& p) {
  if (!p.is(Port::kLog, kLogControlChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  const bool known = p.size > 0 && p.data[0] >= static_cast<std::uint8_t>(LogCommand::kDelete) &&
                     p.data[0] <= static_cast<std::uint8_t>(LogCommand::kStartMs);
  if (!known) {
    return decode_error(p.size == 0 ? DecodeError::kEmpty : DecodeError::kWrongType);
  }
  return {};
}

Decoded<Packet> block_variables(LogCommand command, std::uint8_t block,
                                std::span<const LogBlockVariable> variables) {
  if (variables.size() > kLogMaxVariablesPerPacket ||
      log_block_bytes(variables) > kLogMaxValueBytes) {
    return decode_error(DecodeError::kOversize);
  }
  Packet p = control_packet();
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(command));
  w.u8(block);
  for (const LogBlockVariable& v : variables) {
    // Low nibble: the type it is sent as; high nibble: how it is stored (the firmware takes a
    // TOC variable's storage type from its TOC and reads this nibble only for raw addresses).
    const auto type = static_cast<std::uint8_t>(v.type);
    w.u8(static_cast<std::uint8_t>(type | type << 4));
    w.u16(v.id);
  }
  return p;
}

template <class T>
T read_as(std::span<const std::uint8_t> bytes) {
  T v{};
  std::memcpy(&v, bytes.data(), sizeof v);
  return v;
}

bool is_signed_integer(LogType type) {
  return type == LogType::kInt8 || type == LogType::kInt16 || type == LogType::kInt32;
}

}  // namespace

std::optional<LogType> log_type_from_byte(std::uint8_t type_byte) {
  const std::uint8_t t = type_byte & kTypeMask;
  if (t < static_cast<std::uint8_t>(LogType::kUint8) ||
      t > static_cast<std::uint8_t>(LogType::kFp16)) {
    return std::nullopt;
  }
  return static_cast<LogType>(t);
}

std::size_t log_type_size(LogType type) {
  constexpr std::size_t kSizes[] = {0, 1, 2, 4, 1, 2, 4, 4, 2};  // by LogType, 1..8
  const auto i = static_cast<std::size_t>(type);
  return i < std::size(kSizes) ? kSizes[i] : 0;
}

const char* to_string(LogType type) {
  constexpr const char* kNames[] = {"unknown", "uint8_t", "uint16_t", "uint32_t", "int8_t",
                                    "int16_t", "int32_t", "float",    "FP16"};
  const auto i = static_cast<std::size_t>(type);
  return i < std::size(kNames) ? kNames[i] : kNames[0];
}

std::size_t log_block_bytes(std::span<const LogBlockVariable> variables) {
  std::size_t n = 0;
  for (const LogBlockVariable& v : variables) {
    n += log_type_size(v.type);
  }
  return n;
}

Decoded<Packet> encode_log_create_block(std::uint8_t block,
                                        std::span<const LogBlockVariable> variables) {
  return block_variables(LogCommand::kCreate, block, variables);
}

Decoded<Packet> encode_log_append_block(std::uint8_t block,
                                        std::span<const LogBlockVariable> variables) {
  return block_variables(LogCommand::kAppend, block, variables);
}

Packet encode_log_delete_block(std::uint8_t block) {
  return control(LogCommand::kDelete, block);
}

Packet encode_log_start_block(std::uint8_t block, std::uint8_t period_10ms) {
  const std::uint8_t period[] = {period_10ms};
  return control(LogCommand::kStart, block, period);
}

Packet encode_log_start_block_v2(std::uint8_t block, std::uint16_t period_ms) {
  const std::uint8_t period[] = {static_cast<std::uint8_t>(period_ms & 0xFFu),
                                 static_cast<std::uint8_t>(period_ms >> 8)};
  return control(LogCommand::kStartMs, block, period);
}

Packet encode_log_stop_block(std::uint8_t block) {
  return control(LogCommand::kStop, block);
}

Packet encode_log_reset() {
  Packet p = control_packet();
  PayloadWriter(p).u8(static_cast<std::uint8_t>(LogCommand::kReset));
  return p;
}

std::uint8_t log_period_units(int period_ms) {
  const int units = (std::max(period_ms, 0) + kLogPeriodUnitMs / 2) / kLogPeriodUnitMs;
  return static_cast<std::uint8_t>(std::clamp(units, 1, 255));
}

Decoded<LogControlReply> decode_log_control_reply(const Packet& p) {
  if (auto ok = expect_control(p); !ok) {
    return decode_error(ok.error());
  }
  if (p.size < 3) {
    return decode_error(DecodeError::kTooShort);
  }
  return LogControlReply{static_cast<LogCommand>(p.data[0]), p.data[1], p.data[2]};
}

bool is_reply_to(const LogControlReply& reply, const Packet& request) {
  if (!request.is(Port::kLog, kLogControlChannel) || request.size == 0 ||
      request.data[0] != static_cast<std::uint8_t>(reply.command)) {
    return false;
  }
  return reply.command == LogCommand::kReset ||
         (request.size >= 2 && request.data[1] == reply.block);
}

Decoded<LogControlRequest> decode_log_control_request(const Packet& p) {
  if (auto ok = expect_control(p); !ok) {
    return decode_error(ok.error());
  }
  LogControlRequest r;
  r.command = static_cast<LogCommand>(p.data[0]);
  if (r.command == LogCommand::kReset) {
    return r;
  }
  if (p.size < 2) {
    return decode_error(DecodeError::kTooShort);
  }
  r.block = p.data[1];
  switch (r.command) {
    case LogCommand::kStart:
      if (p.size < 3) {
        return decode_error(DecodeError::kTooShort);
      }
      r.period_ms = p.data[2] * kLogPeriodUnitMs;
      break;
    case LogCommand::kStartMs:
      if (p.size < 4) {
        return decode_error(DecodeError::kTooShort);
      }
      r.period_ms = p.data[2] | p.data[3] << 8;
      break;
    case LogCommand::kCreate:
    case LogCommand::kAppend: {
      const std::size_t n = (p.size - 2u) / kVariableBytes;
      r.variable_bytes = p.payload().subspan(2, n * kVariableBytes);
      break;
    }
    default:
      break;
  }
  return r;
}

Decoded<LogBlockVariable> log_request_variable(const LogControlRequest& request, std::size_t i) {
  if ((i + 1) * kVariableBytes > request.variable_bytes.size()) {
    return decode_error(DecodeError::kTooShort);
  }
  const auto bytes = request.variable_bytes.subspan(i * kVariableBytes, kVariableBytes);
  const auto type = log_type_from_byte(bytes[0]);
  if (!type) {
    return decode_error(DecodeError::kBadValue);
  }
  return LogBlockVariable{static_cast<std::uint16_t>(bytes[1] | bytes[2] << 8), *type};
}

Packet encode_log_control_reply(const LogControlReply& reply) {
  Packet p = control_packet();
  PayloadWriter w(p);
  w.u8(static_cast<std::uint8_t>(reply.command));
  w.u8(reply.block);
  w.u8(reply.error);
  return p;
}

namespace {

struct FirmwareError {
  std::uint8_t code;
  const char* name;
  const char* meaning;
};
constexpr FirmwareError kFirmwareErrors[] = {
    {0, "OK", "done"},
    {kErrNoEntry, "ENOENT", "no such log block or variable id"},
    {kErrTooBig, "E2BIG", "the block's values exceed the 26 bytes of one log packet"},
    {kErrNoExec, "ENOEXEC", "the firmware does not know this command"},
    {kErrNoMemory, "ENOMEM", "no free log block or variable slot on the Crazyflie"},
    {kErrAccess, "EACCES", "the parameter is read-only"},
    {kErrExists, "EEXIST", "a log block with this id exists already"},
    {kErrInvalid, "EINVAL", "the value's type is not the parameter's"},
};
constexpr FirmwareError kUnknownError{0xFF, "E?", "an error code fbpf does not know"};

const FirmwareError& firmware_error(std::uint8_t code) {
  for (const FirmwareError& e : kFirmwareErrors) {
    if (e.code == code) {
      return e;
    }
  }
  return kUnknownError;
}

}  // namespace

const char* firmware_error_name(std::uint8_t error) {
  return firmware_error(error).name;
}

const char* firmware_error_meaning(std::uint8_t error) {
  return firmware_error(error).meaning;
}

Decoded<LogData> decode_log_data(const Packet& p) {
  if (!p.is(Port::kLog, kLogDataChannel)) {
    return decode_error(DecodeError::kWrongPort);
  }
  if (p.size < kDataHeaderBytes) {
    return decode_error(p.size == 0 ? DecodeError::kEmpty : DecodeError::kTooShort);
  }
  LogData d;
  d.block = p.data[0];
  d.timestamp_ms =
      std::uint32_t{p.data[1]} | std::uint32_t{p.data[2]} << 8 | std::uint32_t{p.data[3]} << 16;
  d.values = p.payload().subspan(kDataHeaderBytes);
  return d;
}

Decoded<void> decode_log_values(const LogData& data, std::span<const LogType> types,
                                std::span<double> out) {
  if (out.size() < types.size()) {
    return decode_error(DecodeError::kOversize);
  }
  std::size_t offset = 0;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const std::size_t n = log_type_size(types[i]);
    if (offset + n > data.values.size()) {
      return decode_error(DecodeError::kTooShort);
    }
    const auto bytes = data.values.subspan(offset, n);
    offset += n;
    if (types[i] == LogType::kFloat) {
      out[i] = static_cast<double>(read_as<float>(bytes));
    } else if (types[i] == LogType::kFp16) {
      out[i] = static_cast<double>(half_to_float(read_as<std::uint16_t>(bytes)));
    } else {
      out[i] = read_le_integer(bytes, is_signed_integer(types[i]));
    }
  }
  if (offset != data.values.size()) {
    return decode_error(DecodeError::kOversize);
  }
  return {};
}

Packet encode_log_data_header(std::uint8_t block, std::uint32_t timestamp_ms) {
  Packet p;
  p.header = make_header(Port::kLog, kLogDataChannel);
  PayloadWriter w(p);
  w.u8(block);
  w.u8(static_cast<std::uint8_t>(timestamp_ms & 0xFFu));
  w.u8(static_cast<std::uint8_t>(timestamp_ms >> 8 & 0xFFu));
  w.u8(static_cast<std::uint8_t>(timestamp_ms >> 16 & 0xFFu));
  return p;
}

bool append_log_value(Packet& p, LogType type, double value) {
  if (p.size + log_type_size(type) > kMaxDataBytes) {
    return false;
  }
  std::uint8_t* out = p.data.data() + p.size;
  if (type == LogType::kFloat) {
    const auto f = static_cast<float>(value);
    std::memcpy(out, &f, sizeof f);
  } else if (type == LogType::kFp16) {
    const std::uint16_t h = float_to_half(static_cast<float>(value));
    std::memcpy(out, &h, sizeof h);
  } else {
    // Saturated, as a value the type cannot hold would wrap otherwise.
    write_le_integer(value, log_type_size(type), is_signed_integer(type), out);
  }
  p.size = static_cast<std::uint8_t>(p.size + log_type_size(type));
  return true;
}

float half_to_float(std::uint16_t half) {
  const std::uint32_t sign = std::uint32_t{half & 0x8000u} << 16;
  const std::uint32_t exponent = (half >> 10) & 0x1Fu;
  const std::uint32_t mantissa = half & 0x3FFu;
  if (exponent == 0) {
    // Zero or subnormal: mantissa · 2^-24.
    const float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return sign != 0 ? -magnitude : magnitude;
  }
  if (exponent == 0x1F) {
    return std::bit_cast<float>(sign | 0x7F800000u | mantissa << 13);  // inf or NaN
  }
  return std::bit_cast<float>(sign | (exponent + 112u) << 23 | mantissa << 13);
}

std::uint16_t float_to_half(float value) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
  const auto sign = static_cast<std::uint16_t>((bits >> 16) & 0x8000u);
  const std::uint32_t exponent = (bits >> 23) & 0xFFu;
  const std::uint32_t mantissa = bits & 0x7FFFFFu;
  if (exponent == 0xFF) {
    return static_cast<std::uint16_t>(sign | 0x7C00u | (mantissa != 0 ? 0x200u : 0u));
  }
  const float magnitude = std::fabs(value);
  if (magnitude >= 65520.0F) {  // rounds past the largest half (65504)
    return static_cast<std::uint16_t>(sign | 0x7C00u);
  }
  if (magnitude < 6.103515625e-05F) {  // below the smallest normal half (2^-14): subnormal
    const auto units = static_cast<std::uint32_t>(std::nearbyint(std::ldexp(magnitude, 24)));
    return static_cast<std::uint16_t>(sign | units);  // 1024 units is the smallest normal
  }
  // Normal: keep 10 mantissa bits, round to nearest even on the 13 dropped ones.
  std::uint32_t half = (exponent - 112u) << 10 | mantissa >> 13;
  const std::uint32_t dropped = mantissa & 0x1FFFu;
  if (dropped > 0x1000u || (dropped == 0x1000u && (half & 1u) != 0)) {
    ++half;  // a carry into the exponent is the right result
  }
  return static_cast<std::uint16_t>(sign | half);
}

std::int64_t LogTimestampUnwrapper::unwrap(std::uint32_t timestamp_ms) {
  const std::uint32_t raw = timestamp_ms & (kRange - 1);
  if (!started_) {
    started_ = true;
    last_ = raw;
    last_unwrapped_ = raw;
    return last_unwrapped_;
  }
  const std::uint32_t forward = (raw - last_) & (kRange - 1);
  if (forward < kRange / 2) {
    last_ = raw;
    last_unwrapped_ += forward;
    return last_unwrapped_;
  }
  // Late: this many ms before the newest one.
  return last_unwrapped_ - static_cast<std::int64_t>(kRange - forward);
}

}  // namespace fbpf::core::proto::crtp
