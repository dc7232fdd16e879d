// The command socket protocol of fbpfd (docs/command-protocol.md): one JSON object per line over a
// UNIX stream socket. A request is `{"id":N,"cmd":"...",...arguments}`; a reply is
// `{"id":N,"ok":true,...}` or `{"id":N,"ok":false,"error":{"code":"...","message":"..."}}`.
//
// This header is the codec only: bytes <-> typed requests and replies, strict as the configuration
// is (unknown fields, wrong types and non-finite numbers are errors that name the field). Whether
// a well-formed request may run (the peer's group, the flight state, a parameter's range) is the
// daemon's decision, not the codec's.
// Thread context: any; reentrant. Parsing allocates (it is for the command thread, not RT ones).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include <nlohmann/json.hpp>

#include "core/common/expected.hpp"

namespace fbpf::core::proto::command {

// A request line longer than this (bytes, without the newline) is refused with kLineTooLong.
inline constexpr std::size_t kMaxLineBytes = 4096;
// Objects and arrays nested deeper than this are refused before the JSON parser sees them.
inline constexpr int kMaxDepth = 8;
// Request ids are JSON numbers: integers up to 2^53 survive every JSON implementation exactly.
inline constexpr std::uint64_t kMaxId = std::uint64_t{1} << 53U;
// `watch` telemetry rate, Hz: the control loop's rate is the most there is to see.
inline constexpr double kMaxWatchRateHz = 100.0;
inline constexpr double kDefaultWatchRateHz = 10.0;

// The `code` of an error reply. Names on the wire are snake_case (error_code_name).
enum class ErrorCode : std::uint8_t {
  kBadJson,         // not a JSON object, invalid UTF-8, nested too deep
  kBadRequest,      // no usable "id" or "cmd", or a field of the wrong type
  kUnknownCommand,  // "cmd" names no command
  kBadArgument,     // an argument missing, unknown, of the wrong type or out of range
  kLineTooLong,     // the line exceeded kMaxLineBytes (it is discarded up to its newline)
  kForbidden,       // a mutating command from a peer outside the configured group
  kRejected,        // the flight state table refused the command (the message says why)
  kUnknownKey,      // get/set of a parameter that does not exist or cannot change in flight
  kTooManyClients,  // the connection limit was reached
  kIdle,            // the connection was idle too long and is closed
  kUnavailable,     // the daemon cannot serve it now (e.g. profiling not configured)
  kInternal,        // a bug: the daemon failed to serve a valid request
};
inline constexpr int kErrorCodeCount = 12;

[[nodiscard]] std::string_view error_code_name(ErrorCode code);
[[nodiscard]] std::optional<ErrorCode> error_code_from_name(std::string_view name);

enum class CommandKind : std::uint8_t {
  kStatus,
  kWatch,
  kTakeOff,
  kGoTo,
  kHold,
  kLand,
  kStop,
  kGet,
  kSet,
  kVersion,
  kProfile,
};
inline constexpr int kCommandKindCount = 11;

[[nodiscard]] std::string_view command_name(CommandKind kind);
[[nodiscard]] std::optional<CommandKind> command_from_name(std::string_view name);
// Commands that change what the vehicle does or how the daemon runs: only peers that are root or
// in the configured group may send them (the daemon checks SO_PEERCRED).
[[nodiscard]] bool is_mutating(CommandKind kind);

enum class ProfileAction : std::uint8_t { kStart, kStop, kReport };

// A parameter value for `set`: JSON number, boolean or string.
using ParamValue = std::variant<double, bool, std::string>;

// One request. Only the fields of its command are meaningful.
struct Request {
  std::uint64_t id = 0;
  CommandKind kind = CommandKind::kStatus;
  std::optional<double> height_m;  // takeoff: "height" (m above ground); absent = configured
  double x_m = 0.0;                // goto: "x", "y" (m, world)
  double y_m = 0.0;
  std::optional<double> z_m;                       // goto: "z" (m, world); absent = keep the height
  double rate_hz = kDefaultWatchRateHz;            // watch: "rate_hz", (0, kMaxWatchRateHz]
  std::string key;                                 // get: "key" (empty = every key); set: "key"
  ParamValue value = 0.0;                          // set: "value"
  ProfileAction profile = ProfileAction::kReport;  // profile: "action"
  std::string profile_dir;  // profile start: "dir", absolute (empty: the daemon's default)

  bool operator==(const Request&) const = default;
};

// Why a line is not a request, with the id when the line had a usable one (replies echo it).
struct RequestError {
  std::optional<std::uint64_t> id;
  ErrorCode code = ErrorCode::kBadRequest;
  std::string message;
};

// Parses one line (without its newline; a trailing '\r' is allowed). Never throws.
[[nodiscard]] Expected<Request, RequestError> parse_request(std::string_view line);

// The request as a line (with the newline): what fbpfctl sends.
[[nodiscard]] std::string encode_request(const Request& request);

// A success reply: `body` (a JSON object, or null for none) carries the command's fields;
// "id" and "ok" are set here and win over any such keys in `body`. Ends with a newline.
[[nodiscard]] std::string encode_ok(std::uint64_t id, const nlohmann::json& body = nullptr);
// An error reply; `id` absent gives "id":null. Ends with a newline. Invalid UTF-8 in `message`
// (it may quote the peer's bytes) is replaced, never thrown on.
[[nodiscard]] std::string encode_error(std::optional<std::uint64_t> id, ErrorCode code,
                                       std::string_view message);
// An unsolicited line a `watch` stream carries: `{"id":N,"event":kind,...body}`.
[[nodiscard]] std::string encode_event(std::uint64_t id, std::string_view kind,
                                       const nlohmann::json& body);

// A reply as fbpfctl reads it.
// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's noexcept destructor may reach a throw
// (its non-recursive destroy() grows a std::vector); Reply's implicit members inherit that.
struct Reply {
  std::optional<std::uint64_t> id;
  bool ok = false;
  std::optional<ErrorCode> code;  // on errors; absent when the daemon sent a code we do not know
  std::string code_name;          // the code as sent
  std::string message;            // on errors
  nlohmann::json body;            // the whole object as received
};
// Parses one reply or event line. Never throws.
[[nodiscard]] Expected<Reply> parse_reply(std::string_view line);

// The deepest nesting of objects and arrays in `text`, strings skipped (pure scan; exceeding
// `limit` stops early and returns limit + 1).
[[nodiscard]] int json_depth(std::string_view text, int limit);

}  // namespace fbpf::core::proto::command
