// The query of a URI taken apart: `key=value&key=value` (RFC 3986 §3.4), each key and value
// percent-decoded (§2.1). The one query parser of fbpf: the link (`radio://…?safelink=0`), mocap
// (`natnet://…?body=Rigid%20Body`) and camera (`v4l2://…?field=top`) URIs all use it, and each
// caller refuses the keys it does not know, naming them.
//
// The rules, in full:
// - The query is split at every '&'; empty pieces (`a=1&&b=2`, a trailing '&') are skipped.
// - Each piece is `key=value`, split at its first '=' (the value may hold more). A piece without
//   '=' or with an empty key is an error; an empty value (`key=`) is a value.
// - `%XX`, X a hex digit of either case, is the byte 0xXX. A '%' not followed by two hex digits
//   (`%G1`, a trailing `%`) is an error naming the key, as is a NUL byte, raw or `%00`.
// - '+' is a plus sign, not a space: RFC 3986 gives '+' no meaning in a query; "plus for space"
//   is HTML form encoding (application/x-www-form-urlencoded). A space is written `%20`.
// - Every other byte stands for itself (a raw space too, as configuration files write it).
// - A key given twice (after decoding) is an error naming it.
// Errors name the key as written in `message` and, decoded where it can be, in `field`.
//
// Thread context: any (reentrant; allocates: start-up and tools).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/common/expected.hpp"

namespace fbpf::core {

struct QueryParam {
  std::string key;    // percent-decoded, not empty
  std::string value;  // percent-decoded, may be empty
};

// The query's pairs in the order written. `query` is the text after '?', without it.
[[nodiscard]] Expected<std::vector<QueryParam>> parse_uri_query(std::string_view query);

}  // namespace fbpf::core
