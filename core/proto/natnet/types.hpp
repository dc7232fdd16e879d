// NatNet basic types: the bitstream version and its gates, message ids, vectors, the bounded
// list the decoders fill without allocating, and the decode error (a field name and an offset).
// Byte layouts and sources: docs/natnet.md. Thread context: any (plain values).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fbpf::core::proto::natnet {

// NatNet bitstream version major.minor.build.revision (as the server info's 4 bytes).
struct Version {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::uint8_t build = 0;
  std::uint8_t revision = 0;

  // The gate the official samples write: "≥ a.b" means (major == a && minor >= b) || major > a.
  [[nodiscard]] constexpr bool at_least(int a, int b) const {
    return (major == a && minor >= b) || major > a;
  }
  // Major 0 means "unknown" in the samples (which then assume the newest); fbpf never parses
  // with an unknown version.
  [[nodiscard]] constexpr bool known() const { return major != 0; }
  friend constexpr bool operator==(const Version&, const Version&) = default;
};

// "a.b.c.d".
[[nodiscard]] std::string to_string(const Version& v);
// Parses "a", "a.b", "a.b.c" or "a.b.c.d" (each 0..255); false on anything else.
[[nodiscard]] bool parse_version(const std::string& text, Version& out);

// The 2-byte message id of the 4-byte header (TYPES in the research note).
enum class MessageId : std::uint16_t {
  kConnect = 0,
  kServerInfo = 1,
  kRequest = 2,
  kResponse = 3,
  kRequestModelDef = 4,
  kModelDef = 5,
  kRequestFrameOfData = 6,
  kFrameOfData = 7,
  kMessageString = 8,
  kDisconnect = 9,
  kKeepAlive = 10,
  kDisconnectByTimeout = 11,
  kEchoRequest = 12,
  kEchoResponse = 13,
  kDiscovery = 14,
  kUnrecognizedRequest = 100,  // decimal 100 on the wire, not 0x100
};

// Short name of a message id ("frame", "server_info", ...), "unknown" for others.
[[nodiscard]] const char* message_name(std::uint16_t id);

struct Vec3 {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  friend constexpr bool operator==(const Vec3&, const Vec3&) = default;
};

// Unit quaternion in NatNet's order qx, qy, qz, qw (qw may be negative).
struct Quat {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  float w = 1.0F;
  friend constexpr bool operator==(const Quat&, const Quat&) = default;
};

// A list with a capacity fixed at construction: push_back never reallocates, so decoding into
// a reused one never allocates. Elements past the capacity are refused and counted by the
// caller. Thread context: thread-bound.
template <class T>
class BoundedVec {
 public:
  BoundedVec() = default;
  explicit BoundedVec(std::size_t capacity) { items_.reserve(capacity); }

  [[nodiscard]] std::size_t capacity() const { return items_.capacity(); }
  [[nodiscard]] std::size_t size() const { return items_.size(); }
  [[nodiscard]] bool empty() const { return items_.empty(); }
  [[nodiscard]] bool full() const { return items_.size() == items_.capacity(); }
  void clear() { items_.clear(); }
  // Adds `value` if there is room; false (and nothing added) when full.
  bool push_back(const T& value) {
    if (full()) {
      return false;
    }
    items_.push_back(value);
    return true;
  }
  T& operator[](std::size_t i) { return items_[i]; }
  const T& operator[](std::size_t i) const { return items_[i]; }
  T& back() { return items_.back(); }
  [[nodiscard]] const T* begin() const { return items_.data(); }
  [[nodiscard]] const T* end() const { return items_.data() + items_.size(); }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + items_.size(); }

 private:
  std::vector<T> items_;
};

// Why a message was rejected. Static text only, so that building one never allocates.
enum class DecodeErrorCode : std::uint8_t {
  kTruncated,       // a field runs past the end of the datagram
  kBadCount,        // a count is negative or more than what can still fit
  kMissingNul,      // a string has no terminating NUL inside the datagram
  kSizeMismatch,    // a declared size disagrees with what was parsed
  kWrongMessage,    // the header's message id is not what the decoder expects
  kUnknownVersion,  // no bitstream version to parse with
  kUnsupported,     // a version or description type this codec cannot parse
  kBadValue,        // a field holds an impossible value
};

// A rejected message: what was wrong, which field, and at which byte offset of the datagram
// (the 4-byte header included). Trivially copyable.
struct DecodeError {
  DecodeErrorCode code = DecodeErrorCode::kTruncated;
  const char* field = "";  // static string, e.g. "rigid_body.mean_error"
  std::uint32_t offset = 0;
};

[[nodiscard]] const char* to_string(DecodeErrorCode code);
// "truncated at rigid_body.mean_error (offset 130)".
[[nodiscard]] std::string to_string(const DecodeError& error);

}  // namespace fbpf::core::proto::natnet
