// Encoding NatNet datagrams, for the simulator, `fbpf natnet serve` and round-trip tests. Each
// function replaces the contents of `out` with one whole datagram (header included), using the
// same version gates as the decoder, so encode → decode gives back the input for every version
// from 2.0 to 4.2+. Reusing `out` avoids allocation once it has grown. A payload above the
// 16-bit size limit is an error. Thread context: any, reentrant.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "core/common/expected.hpp"
#include "core/proto/natnet/messages.hpp"
#include "core/proto/natnet/types.hpp"

namespace fbpf::core::proto::natnet {

using Datagram = std::vector<std::uint8_t>;

// NAT_CONNECT or NAT_DISCOVERY (`id`); an empty payload when !request.has_sender.
[[nodiscard]] Expected<void> encode_connect(Datagram& out, const ConnectRequest& request,
                                            MessageId id = MessageId::kConnect);
// NAT_SERVERINFO: 279 bytes when info.connection_info_valid, else the 264-byte legacy form.
[[nodiscard]] Expected<void> encode_server_info(Datagram& out, const ServerInfo& info);
[[nodiscard]] Expected<void> encode_request(Datagram& out, std::string_view command);
[[nodiscard]] Expected<void> encode_response_value(Datagram& out, std::uint32_t value_bits);
[[nodiscard]] Expected<void> encode_response_text(Datagram& out, std::string_view text);
[[nodiscard]] Expected<void> encode_message_string(Datagram& out, std::string_view text);
[[nodiscard]] Expected<void> encode_echo_request(Datagram& out, std::uint64_t client_stamp);
[[nodiscard]] Expected<void> encode_echo_response(Datagram& out, const EchoResponse& echo);
// A message with an empty payload: keep-alive, disconnect, request model def / frame.
[[nodiscard]] Expected<void> encode_empty(Datagram& out, MessageId id);
// NAT_FRAMEOFDATA of bitstream `version`. Fields the version lacks are not written. Counts are
// the stored list sizes (the *_total fields are ignored).
[[nodiscard]] Expected<void> encode_frame(Datagram& out, const Version& version,
                                          const FrameOfData& frame);
// NAT_MODELDEF of bitstream `version`, descriptions in `models.order`.
[[nodiscard]] Expected<void> encode_model_definitions(Datagram& out, const Version& version,
                                                      const ModelDefinitions& models);

}  // namespace fbpf::core::proto::natnet
