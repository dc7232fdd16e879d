// Decoding NatNet datagrams. Every function takes one whole datagram (the 4-byte header
// included), checks that its length is exactly 4 + the header's payload size, then parses with
// a bounds-checked cursor. A malformed message gives a DecodeError naming the field and the
// byte offset; decoding never reads outside `datagram` and never allocates (outputs are reused
// structs whose lists have fixed capacities; strings are views into `datagram`).
// Frames and model definitions need the server's bitstream version (from the server info, or
// forced by configuration); a version with major 0 is refused. Thread context: any, reentrant.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "core/common/expected.hpp"
#include "core/proto/natnet/messages.hpp"
#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet {

using Bytes = std::span<const std::uint8_t>;
using DecodeResult = Expected<void, DecodeError>;

// The header, with the datagram length checked against it.
[[nodiscard]] Expected<Header, DecodeError> decode_header(Bytes datagram);

// NAT_CONNECT or NAT_DISCOVERY: empty payload, the 264-byte sender block, or the sender block
// with the SDK 4.x connection options.
[[nodiscard]] DecodeResult decode_connect(Bytes datagram, ConnectRequest& out);
// NAT_SERVERINFO: 279 bytes (NatNet 3.0+) or 264 bytes (older servers).
[[nodiscard]] DecodeResult decode_server_info(Bytes datagram, ServerInfo& out);
// NAT_REQUEST: a NUL-terminated command; `out` excludes the NUL.
[[nodiscard]] DecodeResult decode_request(Bytes datagram, std::string_view& out);
// NAT_RESPONSE.
[[nodiscard]] DecodeResult decode_response(Bytes datagram, Response& out);
// NAT_MESSAGESTRING.
[[nodiscard]] DecodeResult decode_message_string(Bytes datagram, std::string_view& out);
// NAT_ECHOREQUEST: the client's 8-byte stamp.
[[nodiscard]] DecodeResult decode_echo_request(Bytes datagram, std::uint64_t& client_stamp);
// NAT_ECHORESPONSE: the echoed stamp and the server's ticks.
[[nodiscard]] DecodeResult decode_echo_response(Bytes datagram, EchoResponse& out);
// A message with an empty payload of the given id (keep-alive, disconnect, requests).
[[nodiscard]] DecodeResult decode_empty(Bytes datagram, MessageId id);
// NAT_FRAMEOFDATA for bitstream `version` (2.0 to 4.2+). The frame must end exactly at the
// declared size. `out` is cleared first; its capacities bound what is stored.
[[nodiscard]] DecodeResult decode_frame(Bytes datagram, const Version& version, FrameOfData& out);
// NAT_MODELDEF for bitstream `version`. From 4.1, descriptions of unknown type are skipped by
// their size; before 4.1 an unknown type is an error (it cannot be skipped).
[[nodiscard]] DecodeResult decode_model_definitions(Bytes datagram, const Version& version,
                                                    ModelDefinitions& out);

}  // namespace fbpf::core::proto::natnet
