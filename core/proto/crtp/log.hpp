// The log port (5): log blocks the Crazyflie fills at a period and sends on its own
// (docs/crtp.md §8.2, §8.4; firmware log.c; Bitcraze docs crtp_log). The TOC (channel 0) is
// toc.hpp.
//   1:control  [cmd, block id, ...] → [cmd, block id, errno]   (0 = done)
//     create v2 0x06 [id, {type u8, var id u16}...]   append v2 0x07 (same layout)
//     delete 0x02 [id]   start 0x03 [id, period in 10 ms]   start v2 0x08 [id, period ms u16]
//     stop 0x04 [id]     reset 0x05 (deletes every block)
//   2:data     [block id, timestamp ms u24, values in the block's order]
// A block carries at most 26 value bytes (the firmware's LOG_MAX_LEN: 4 bytes are id and
// timestamp), so at most 9 variables fit one create or append packet (3 bytes each).
// Thread context: any; no allocation.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "core/proto/crtp/packet.hpp"

namespace fbpf::core::proto::crtp {

inline constexpr std::size_t kLogMaxValueBytes = 26;
inline constexpr std::size_t kLogMaxVariablesPerPacket = 9;

// The firmware's log types (log.h), 1..8: the TOC's type byte (low nibble) and the block's.
// kFp16 is IEEE half precision; the firmware converts a float to it when asked.
enum class LogType { kUint8 = 1, kUint16, kUint32, kInt8, kInt16, kInt32, kFloat, kFp16 };
// The type in a TOC item's type byte (low nibble; the high bits are firmware-internal flags),
// or nothing for a nibble the firmware does not define.
[[nodiscard]] std::optional<LogType> log_type_from_byte(std::uint8_t type_byte);
[[nodiscard]] std::size_t log_type_size(LogType type);
[[nodiscard]] const char* to_string(LogType type);  // "uint8_t" ... "float", "FP16" (cflib)

// The control commands, 2..8 (5:1). Create and append are the v2 commands (u16 variable ids);
// kStartMs is start v2 (a u16 period in ms instead of 10 ms units).
enum class LogCommand { kDelete = 2, kStart, kStop, kReset, kCreate, kAppend, kStartMs };

inline constexpr std::uint8_t kLogControlChannel = 1;

// One variable of a block: its TOC id and the type it is sent as (usually its TOC type; a
// float may be sent as kFp16 to save bytes).
struct LogBlockVariable {
  std::uint16_t id = 0;
  LogType type = LogType::kFloat;
};

// The value bytes a block of these variables needs per packet.
[[nodiscard]] std::size_t log_block_bytes(std::span<const LogBlockVariable> variables);

// Create/append: kOversize above 9 variables (send the rest with append) or above 26 value bytes.
[[nodiscard]] Decoded<Packet> encode_log_create_block(std::uint8_t block,
                                                      std::span<const LogBlockVariable> variables);
[[nodiscard]] Decoded<Packet> encode_log_append_block(std::uint8_t block,
                                                      std::span<const LogBlockVariable> variables);
[[nodiscard]] Packet encode_log_delete_block(std::uint8_t block);
// The start command's period unit; periods 1..255 units (10 ms .. 2.55 s) fit the u8 field.
inline constexpr int kLogPeriodUnitMs = 10;
// Period in 10 ms units, 1..255 (0 asks for one packet now, the firmware's single shot).
[[nodiscard]] Packet encode_log_start_block(std::uint8_t block, std::uint8_t period_10ms);
// Period in milliseconds (firmware with CONTROL_START_BLOCK_V2).
[[nodiscard]] Packet encode_log_start_block_v2(std::uint8_t block, std::uint16_t period_ms);
[[nodiscard]] Packet encode_log_stop_block(std::uint8_t block);
[[nodiscard]] Packet encode_log_reset();
// A period in ms as the start command's 10 ms units, rounded to the nearest and clamped to
// 1..255.
[[nodiscard]] std::uint8_t log_period_units(int period_ms);

struct LogControlReply {
  LogCommand command = LogCommand::kReset;
  std::uint8_t block = 0;
  std::uint8_t error = 0;  // the firmware's errno: 0 done; firmware_error_name() names it
};
// 5:1 [cmd, block, errno]: kTooShort below 3 bytes, kWrongType for a command byte the
// firmware does not answer with.
[[nodiscard]] Decoded<LogControlReply> decode_log_control_reply(const Packet& p);
// The control request a reply answers: same command and block (reset: any block).
[[nodiscard]] bool is_reply_to(const LogControlReply& reply, const Packet& request);

// The Crazyflie's side: the request as the firmware reads it, and its reply.
struct LogControlRequest {
  LogCommand command = LogCommand::kReset;
  std::uint8_t block = 0;
  int period_ms = 0;                             // start and start v2
  std::span<const std::uint8_t> variable_bytes;  // create and append: 3 bytes per variable
};
// The request's variable_bytes view `p`'s payload: `p` must outlive the request.
[[nodiscard]] Decoded<LogControlRequest> decode_log_control_request(const Packet& p);
// The i-th variable of a create/append request (i < variable_bytes.size() / 3). The type
// nibble is checked: kBadValue for one the firmware does not define.
[[nodiscard]] Decoded<LogBlockVariable> log_request_variable(const LogControlRequest& request,
                                                             std::size_t i);
[[nodiscard]] Packet encode_log_control_reply(const LogControlReply& reply);

// The firmware's errno values (newlib numbering, the same as Linux for these), docs/crtp.md
// §8.4; param.hpp adds the two that only parameters give.
inline constexpr std::uint8_t kErrNoEntry = 2;    // ENOENT: no such block or variable id
inline constexpr std::uint8_t kErrTooBig = 7;     // E2BIG: the block's values exceed 26 bytes
inline constexpr std::uint8_t kErrNoExec = 8;     // ENOEXEC: unknown control command
inline constexpr std::uint8_t kErrNoMemory = 12;  // ENOMEM: no free block or variable slot
inline constexpr std::uint8_t kErrExists = 17;    // EEXIST: a block with this id exists
// Its name ("ENOMEM"; "E?" for a code fbpf does not know) and what it means, one short phrase.
[[nodiscard]] const char* firmware_error_name(std::uint8_t error);
[[nodiscard]] const char* firmware_error_meaning(std::uint8_t error);

// 5:2 [block, timestamp u24, values].
inline constexpr std::uint8_t kLogDataChannel = 2;
struct LogData {
  std::uint8_t block = 0;
  std::uint32_t timestamp_ms = 0;  // 24 bits: the Crazyflie's tick count in ms, mod 2^24
  std::span<const std::uint8_t> values;
};
[[nodiscard]] Decoded<LogData> decode_log_data(const Packet& p);

// The values of `data` for a block of `types` into `out` (out.size() >= types.size()), in
// order: kTooShort when the packet holds fewer value bytes than the types need, kOversize when
// it holds more (a block of other variables). Integers and floats are exact in a double.
[[nodiscard]] Decoded<void> decode_log_values(const LogData& data, std::span<const LogType> types,
                                              std::span<double> out);

// The Crazyflie's side: a data packet's header, then one value at a time. append returns false
// when the value does not fit (the firmware drops it and every value after it).
[[nodiscard]] Packet encode_log_data_header(std::uint8_t block, std::uint32_t timestamp_ms);
[[nodiscard]] bool append_log_value(Packet& p, LogType type, double value);

// IEEE 754 half precision (binary16), as the firmware's FP16 log type.
[[nodiscard]] float half_to_float(std::uint16_t half);
[[nodiscard]] std::uint16_t float_to_half(float value);  // round to nearest even; inf/NaN kept

// The 24-bit millisecond timestamp as a monotonic 64-bit count: the firmware's counter wraps
// every 2^24 ms (4 h 40 min). A step back of less than half the range (a packet that arrived
// late) maps to the past instead of to a wrap. Thread-bound (one per block or per link).
class LogTimestampUnwrapper {
 public:
  static constexpr std::uint32_t kRange = 1u << 24;
  [[nodiscard]] std::int64_t unwrap(std::uint32_t timestamp_ms);
  void reset() { started_ = false; }

 private:
  bool started_ = false;
  std::uint32_t last_ = 0;
  std::int64_t last_unwrapped_ = 0;
};

}  // namespace fbpf::core::proto::crtp
