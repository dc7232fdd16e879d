// Decoders of what comes back from the radio: ack transfers and CRTP replies, with garbage,
// oversize and empty input giving errors.
#include "core/proto/crtp/downlink.hpp"

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/service.hpp"

namespace crtp = fbpf::core::proto::crtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

crtp::Packet packet(std::uint8_t header, Bytes data) {
  Bytes frame{header};
  frame.insert(frame.end(), data.begin(), data.end());
  return *crtp::packet_from_frame(frame);
}

}  // namespace

TEST(CrtpAck, StatusBits) {
  const auto s = crtp::decode_ack_status(0x33);
  EXPECT_TRUE(s.acked);
  EXPECT_TRUE(s.power_detector);
  EXPECT_EQ(s.retries, 3);
  EXPECT_EQ(crtp::decode_ack_status(0xF1).retries, 15);
  EXPECT_FALSE(crtp::decode_ack_status(0x00).acked);
}

TEST(CrtpAck, LegacyAck) {
  // A failed packet: a lone 0x00.
  auto failed = crtp::decode_legacy_ack(Bytes{0x00});
  ASSERT_TRUE(failed);
  EXPECT_FALSE(failed->status.acked);
  EXPECT_FALSE(failed->has_packet);
  // Acked with an empty downlink (null header with the down bit).
  auto empty = crtp::decode_legacy_ack(Bytes{0x11, 0xF7});
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->status.acked);
  EXPECT_EQ(empty->status.retries, 1);
  EXPECT_TRUE(crtp::is_empty_downlink(*empty));
  // Acked with console text.
  auto console = crtp::decode_legacy_ack(Bytes{0x01, 0x00, 'h', 'i'});
  ASSERT_TRUE(console);
  ASSERT_TRUE(console->has_packet);
  EXPECT_FALSE(crtp::is_empty_downlink(*console));
  EXPECT_EQ(*crtp::decode_console(console->packet), "hi");
}

TEST(CrtpAck, LegacyAckGarbage) {
  EXPECT_EQ(crtp::decode_legacy_ack({}).error(), crtp::DecodeError::kEmpty);
  EXPECT_EQ(crtp::decode_legacy_ack(Bytes(34, 0x01)).error(), crtp::DecodeError::kOversize);
  // 32-byte payload fits the radio but not a CRTP frame.
  EXPECT_EQ(crtp::decode_legacy_ack(Bytes(33, 0x01)).error(), crtp::DecodeError::kOversize);
  // Payload without the ack bit.
  EXPECT_EQ(crtp::decode_legacy_ack(Bytes{0x00, 0x12}).error(), crtp::DecodeError::kBadValue);
  // Every one- and two-byte input decodes or errs; none crashes.
  for (unsigned a = 0; a < 256; ++a) {
    (void)crtp::decode_legacy_ack(Bytes{static_cast<std::uint8_t>(a)});
    for (unsigned b = 0; b < 256; b += 17) {
      (void)crtp::decode_legacy_ack(
          Bytes{static_cast<std::uint8_t>(a), static_cast<std::uint8_t>(b)});
    }
  }
}

TEST(CrtpAck, InlineAck) {
  auto ack = crtp::decode_inline_ack(Bytes{0x04, 0x21, 0xFC, 0x07}, false);
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->status.retries, 2);
  EXPECT_EQ(ack->packet.header, 0xFC);
  auto rssi = crtp::decode_inline_ack(Bytes{0x04, 0x03, 0x28, 0xF3}, true);
  ASSERT_TRUE(rssi);
  EXPECT_EQ(rssi->rssi_inverted_dbm, 0x28);
  EXPECT_TRUE(rssi->status.power_detector);
  auto invalid = crtp::decode_inline_ack(Bytes{0x02, 0x04}, false);
  ASSERT_TRUE(invalid);
  EXPECT_TRUE(invalid->status.invalid_settings);
  EXPECT_EQ(crtp::decode_inline_ack(Bytes{0x05, 0x01, 0xF3}, false).error(),
            crtp::DecodeError::kBadValue);
  EXPECT_EQ(crtp::decode_inline_ack(Bytes{0x01}, false).error(), crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::decode_inline_ack({}, true).error(), crtp::DecodeError::kEmpty);
  EXPECT_EQ(crtp::decode_inline_ack(Bytes(40, 40), false).error(), crtp::DecodeError::kOversize);
}

TEST(CrtpReplies, ProtocolAndFirmwareVersion) {
  EXPECT_EQ(*crtp::decode_protocol_version(packet(0xDD, {0x00, 12, 0, 0, 0})), 12);
  EXPECT_EQ(*crtp::decode_protocol_version(packet(0xDD, {0x00, 8})), 8);
  EXPECT_EQ(crtp::decode_protocol_version(packet(0xDD, {0x00, 1, 2})).error(),
            crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::decode_protocol_version(packet(0xDD, {0x00, 0, 0, 0, 0x80})).error(),
            crtp::DecodeError::kBadValue);
  EXPECT_EQ(crtp::decode_protocol_version(packet(0xDD, {0x01, 12})).error(),
            crtp::DecodeError::kWrongType);
  EXPECT_EQ(crtp::decode_protocol_version(packet(0xFC, {0x00, 12})).error(),
            crtp::DecodeError::kWrongPort);
  EXPECT_EQ(crtp::decode_protocol_version(packet(0xDD, {})).error(), crtp::DecodeError::kEmpty);
  EXPECT_EQ(*crtp::decode_firmware_version(packet(0xDD, {0x01, '2', '0', '2', '6', 0, 0})), "2026");
  EXPECT_EQ(*crtp::decode_device_type(packet(0xDD, {0x02, 'C', 'F', '2', '.', '1'})), "CF2.1");
}

TEST(CrtpReplies, ArmEchoSource) {
  auto arm = crtp::decode_arm_reply(packet(0x9D, {0x81, 1, 1}));
  ASSERT_TRUE(arm);
  EXPECT_TRUE(arm->success);
  EXPECT_TRUE(arm->armed);
  auto old = crtp::decode_arm_reply(packet(0xDC, {0x01, 1, 0}));
  ASSERT_TRUE(old);
  EXPECT_FALSE(old->armed);
  EXPECT_EQ(crtp::decode_arm_reply(packet(0x9D, {0x81, 1})).error(), crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::decode_arm_reply(packet(0x9D, {0x82, 1, 1})).error(),
            crtp::DecodeError::kWrongType);
  const std::uint8_t echo[] = {1, 2, 3};
  auto back = crtp::decode_echo(crtp::encode_echo(echo));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->size(), 3U);
  Bytes banner{'B', 'i', 't', 'c', 'r', 'a', 'z', 'e', ' ',
               'C', 'r', 'a', 'z', 'y', 'f', 'l', 'i', 'e'};
  banner.resize(30, 0);
  EXPECT_TRUE(crtp::is_crazyflie_source_reply(packet(0xFD, banner)));
  EXPECT_FALSE(crtp::is_crazyflie_source_reply(packet(0xFD, {'B'})));
}
