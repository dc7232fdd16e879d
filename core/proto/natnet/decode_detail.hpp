// Internals shared by the decoders (not part of the codec's interface).
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/common/expected.hpp"
#include "core/proto/natnet/cursor.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet::detail {

// Checks the header (size and id) and returns a cursor placed after it.
[[nodiscard]] Expected<Cursor, DecodeError> open(Bytes datagram, MessageId expected);
// The same for a message whose layout depends on the bitstream `version`: it must be known and
// 2.0 or newer.
[[nodiscard]] Expected<Cursor, DecodeError> open_versioned(Bytes datagram, const Version& version,
                                                           MessageId expected);
// The same after emptying `out` (a FrameOfData or ModelDefinitions), which the decoder fills.
template <class Message>
[[nodiscard]] Expected<Cursor, DecodeError> open_versioned(Bytes datagram, const Version& version,
                                                           MessageId expected, Message& out) {
  out.clear();
  return open_versioned(datagram, version, expected);
}
// Success if the cursor is fine and consumed everything; else the error.
[[nodiscard]] DecodeResult finish(const Cursor& cursor, const char* end_field);

// The newest bitstream whose layouts this codec knows field by field (4.3 is 4.2 on the wire).
// In a newer stream, a 4.1+ sized section or description longer than what was parsed is taken
// to hold new trailing fields and skipped; in a known one it is an error.
[[nodiscard]] constexpr bool layout_known(const Version& v) {
  return !v.at_least(4, 4);
}

// Ends a region declared to span `declared_end` (4.1+ byte counts): it must end exactly there,
// except for newer streams as above.
inline bool close_sized(Cursor& c, const Version& v, std::size_t declared_end, const char* field) {
  if (!c.ok()) {
    return false;
  }
  if (c.offset() == declared_end) {
    return true;
  }
  if (c.offset() < declared_end && !layout_known(v)) {
    return c.skip(declared_end - c.offset(), field);
  }
  return c.fail(DecodeErrorCode::kSizeMismatch, field);
}

// Keeps `item`, which the cursor has just read, in `list`: true when stored. Nothing is kept once
// the cursor has failed; a full list keeps counting the packet's items but sets `truncated`.
template <class T, class U>
bool keep(const Cursor& c, BoundedVec<T>& list, const U& item, bool& truncated) {
  if (!c.ok()) {
    return false;
  }
  if (list.push_back(item)) {
    return true;
  }
  truncated = true;
  return false;
}

// Field names of the run that frame and description asset markers share: id, position, size,
// params.
struct MarkerFieldNames {
  const char* id;
  const char* position;
  const char* size;
  const char* params;
};
template <class Marker>
void read_marker_run(Cursor& c, const MarkerFieldNames& names, Marker& marker) {
  marker.id = c.i32(names.id);
  marker.position_m = c.vec3(names.position);
  marker.size_m = c.f32(names.size);
  marker.params = c.i16(names.params);
}

// Reads up to `n` items with `read_one` (a callable returning the item) while the cursor is
// fine, keeping each in `list` as keep() does. Returns how many were stored.
template <class T, class ReadOne>
std::uint32_t read_kept(Cursor& c, std::uint32_t n, BoundedVec<T>& list, bool& truncated,
                        ReadOne&& read_one) {
  std::uint32_t stored = 0;
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const T item = read_one();
    if (keep(c, list, item, truncated)) {
      ++stored;
    }
  }
  return stored;
}

// Reads one more field of `n` items whose first field read_kept() stored at
// list[first, first + stored): `read_one` gives the value, which goes to member `field` of the
// stored ones (the rest are read and dropped, so that the cursor stays in step).
template <class T, class Field, class ReadOne>
void read_column(Cursor& c, std::uint32_t n, BoundedVec<T>& list, std::uint32_t first,
                 std::uint32_t stored, Field T::*field, ReadOne&& read_one) {
  for (std::uint32_t i = 0; i < n && c.ok(); ++i) {
    const Field value = read_one();
    if (i < stored) {
      list[first + i].*field = value;
    }
  }
}

}  // namespace fbpf::core::proto::natnet::detail
