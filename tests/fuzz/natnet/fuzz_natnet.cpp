// libFuzzer target for the NatNet frame and model-definition parsers (and the small messages).
// The first input byte picks the bitstream version; the rest is one datagram. The decoders must
// never crash, read out of bounds (ASan) or hit undefined behaviour (UBSan), whatever the bytes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/proto/natnet/decode.hpp"

namespace {

namespace proto = fbpf::core::proto::natnet;

constexpr proto::Version kVersions[] = {
    {2, 0}, {2, 5}, {2, 6}, {2, 7}, {2, 9}, {2, 11}, {3, 0}, {3, 1},
    {4, 0}, {4, 1}, {4, 2}, {4, 3}, {4, 4}, {5, 0},  {0, 0}, {1, 9},
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  const proto::Version version = kVersions[data[0] % std::size(kVersions)];
  const std::span<const std::uint8_t> datagram(data + 1, size - 1);
  // Small capacities reach the "capacity full" paths too.
  static proto::FrameOfData frame(proto::FrameCapacity{.marker_sets = 2,
                                                       .markers = 8,
                                                       .rigid_bodies = 2,
                                                       .skeletons = 2,
                                                       .bones = 4,
                                                       .assets = 2,
                                                       .devices = 2,
                                                       .analog_channels = 4,
                                                       .analog_samples = 8});
  static proto::ModelDefinitions models(proto::ModelCapacity{
      .descriptions = 8, .rigid_bodies = 4, .markers = 8, .names = 8, .others = 2});
  (void)proto::decode_frame(datagram, version, frame);
  (void)proto::decode_model_definitions(datagram, version, models);
  proto::ServerInfo info;
  (void)proto::decode_server_info(datagram, info);
  proto::ConnectRequest connect;
  (void)proto::decode_connect(datagram, connect);
  proto::Response response;
  (void)proto::decode_response(datagram, response);
  std::string_view text;
  (void)proto::decode_request(datagram, text);
  return 0;
}
