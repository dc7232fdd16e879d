// Internals shared by the decoders (not part of the codec's interface).
#pragma once

#include <cstddef>

#include "core/common/expected.hpp"
#include "core/proto/natnet/cursor.hpp"
#include "core/proto/natnet/decode.hpp"
#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet::detail {

// Checks the header (size and id) and returns a cursor placed after it.
[[nodiscard]] Expected<Cursor, DecodeError> open(Bytes datagram, MessageId expected);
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

}  // namespace fbpf::core::proto::natnet::detail
