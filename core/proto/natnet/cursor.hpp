// A bounds-checked little-endian reader over one datagram. No read goes past the end; counts
// are checked against what can still fit; strings need their NUL inside the buffer. The first
// failure sticks (later reads return zeros and change nothing), so a decoder can read a group
// of fields and test ok() once. Thread context: thread-bound.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet {

class Cursor {
 public:
  // `data` must outlive the cursor and every string_view it hands out. `limit` caps the bytes
  // the cursor may read (a message's declared end).
  Cursor(const std::uint8_t* data, std::size_t limit) : data_(data), end_(limit) {}

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] const DecodeError& error() const { return error_; }
  [[nodiscard]] std::size_t offset() const { return pos_; }
  [[nodiscard]] std::size_t remaining() const { return end_ - pos_; }
  [[nodiscard]] bool at_end() const { return pos_ == end_; }

  // Records an error at the current offset unless one is already recorded. Returns false.
  bool fail(DecodeErrorCode code, const char* field) { return fail_at(code, field, pos_); }
  bool fail_at(DecodeErrorCode code, const char* field, std::size_t offset) {
    if (ok_) {
      ok_ = false;
      error_ = DecodeError{code, field, static_cast<std::uint32_t>(offset)};
    }
    return false;
  }

  // Moves forward `n` bytes (a skipped field or section).
  bool skip(std::size_t n, const char* field) {
    if (!need(n, field)) {
      return false;
    }
    pos_ += n;
    return true;
  }

  std::uint8_t u8(const char* field) {
    if (!need(1, field)) {
      return 0;
    }
    return data_[pos_++];
  }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(le(2, field)); }
  std::int16_t i16(const char* field) { return static_cast<std::int16_t>(u16(field)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(le(4, field)); }
  std::int32_t i32(const char* field) { return static_cast<std::int32_t>(u32(field)); }
  std::uint64_t u64(const char* field) { return le(8, field); }
  float f32(const char* field) {
    const std::uint32_t bits = u32(field);
    float value = 0.0F;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  double f64(const char* field) {
    const std::uint64_t bits = u64(field);
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  Vec3 vec3(const char* field) {
    if (!need(12, field)) {
      return {};
    }
    return Vec3{f32(field), f32(field), f32(field)};
  }
  Quat quat(const char* field) {
    if (!need(16, field)) {
      return {};
    }
    return Quat{f32(field), f32(field), f32(field), f32(field)};
  }

  // A NUL-terminated string; the view excludes the NUL and points into the datagram.
  std::string_view cstr(const char* field) {
    if (!ok_) {
      return {};
    }
    const std::string_view text = until_nul(end_ - pos_, field);
    if (ok_) {
      pos_ += text.size() + 1;
    }
    return text;
  }

  // A fixed-width text field (e.g. the 256-byte name of the server info): the string up to
  // its first NUL, which must lie inside the field; bytes after the NUL are ignored (Motive
  // leaves garbage there).
  std::string_view fixed_cstr(std::size_t width, const char* field) {
    if (!need(width, field)) {
      return {};
    }
    const std::string_view text = until_nul(width, field);
    if (ok_) {
      pos_ += width;
    }
    return text;
  }

  // An i32 element count, accepted only if 0 <= n and n elements of at least
  // `min_element_bytes` each can still fit in what remains. Returns 0 on failure.
  std::uint32_t count(const char* field, std::size_t min_element_bytes) {
    const std::size_t at = pos_;
    const std::int32_t n = i32(field);
    if (!ok_) {
      return 0;
    }
    if (n < 0 ||
        (min_element_bytes > 0 && static_cast<std::size_t>(n) > remaining() / min_element_bytes)) {
      fail_at(DecodeErrorCode::kBadCount, field, at);
      return 0;
    }
    return static_cast<std::uint32_t>(n);
  }

  // An i32 byte count of a following section (NatNet 4.1+), checked against what remains.
  std::uint32_t byte_count(const char* field) { return count(field, 1); }

 private:
  bool need(std::size_t n, const char* field) {
    if (!ok_) {
      return false;
    }
    if (n > end_ - pos_) {
      return fail(DecodeErrorCode::kTruncated, field);
    }
    return true;
  }
  // The text from the current offset to the first NUL within `window` bytes (not consumed).
  std::string_view until_nul(std::size_t window, const char* field) {
    const void* nul = std::memchr(data_ + pos_, 0, window);
    if (nul == nullptr) {
      fail(DecodeErrorCode::kMissingNul, field);
      return {};
    }
    const auto length =
        static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - (data_ + pos_));
    return {reinterpret_cast<const char*>(data_ + pos_), length};
  }
  std::uint64_t le(std::size_t n, const char* field) {
    if (!need(n, field)) {
      return 0;
    }
    std::uint64_t value = 0;
    for (std::size_t i = 0; i < n; ++i) {
      value |= static_cast<std::uint64_t>(data_[pos_ + i]) << (8 * i);
    }
    pos_ += n;
    return value;
  }

  const std::uint8_t* data_;
  std::size_t end_;
  std::size_t pos_ = 0;
  bool ok_ = true;
  DecodeError error_{};
};

}  // namespace fbpf::core::proto::natnet
