// libFuzzer target: everything a Crazyradio or a UDP peer can send back goes through these
// decoders. Any input must give a value or a DecodeError; ASan/UBSan catch the rest.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/downlink.hpp"
#include "core/proto/crtp/localization.hpp"
#include "core/proto/crtp/packet.hpp"

namespace crtp = fbpf::core::proto::crtp;

namespace {

void decode_all(const crtp::Packet& p) {
  (void)crtp::decode_console(p);
  (void)crtp::decode_protocol_version(p);
  (void)crtp::decode_firmware_version(p);
  (void)crtp::decode_device_type(p);
  (void)crtp::decode_arm_reply(p);
  (void)crtp::decode_echo(p);
  (void)crtp::is_crazyflie_source_reply(p);
  (void)crtp::decode_legacy_setpoint(p);
  (void)crtp::decode_generic_setpoint(p);
  (void)crtp::decode_external_position(p);
  (void)crtp::decode_external_pose(p);
  std::array<crtp::PackedPose, crtp::kMaxPackedPoses> poses{};
  (void)crtp::decode_external_pose_packed(p, poses);
  std::array<crtp::PackedPosition, crtp::kMaxPackedPositions> positions{};
  (void)crtp::decode_external_position_packed(p, positions);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  for (const auto& ack : {crtp::decode_legacy_ack(in), crtp::decode_inline_ack(in, false),
                          crtp::decode_inline_ack(in, true)}) {
    if (ack && ack->has_packet) {
      decode_all(ack->packet);
    }
  }
  if (auto packet = crtp::packet_from_frame(in)) {
    decode_all(*packet);
  }
  if (size >= 4) {
    std::uint32_t q = 0;
    for (std::size_t i = 0; i < 4; ++i) {
      q |= std::uint32_t{data[i]} << (8 * i);
    }
    (void)crtp::decompress_quaternion(q);
  }
  return 0;
}
