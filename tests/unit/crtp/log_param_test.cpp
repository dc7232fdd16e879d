// The log and param codecs (core/proto/crtp/toc, log, param) against byte layouts from the
// firmware (log.c, param_logic.c) and Bitcraze's crtp_log / crtp_parameters pages: TOC info and
// items, log blocks, every log and param type, the timestamp wrap, the write echo, and bad
// input giving errors.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/param.hpp"
#include "core/proto/crtp/toc.hpp"

namespace crtp = fbpf::core::proto::crtp;
using Bytes = std::vector<std::uint8_t>;

namespace {

crtp::Packet packet(std::uint8_t header, const Bytes& data) {
  Bytes frame{header};
  frame.insert(frame.end(), data.begin(), data.end());
  return *crtp::packet_from_frame(frame);
}

Bytes bytes_of(const crtp::Packet& p) {
  return {p.data.begin(), p.data.begin() + p.size};
}

constexpr std::uint8_t kLogToc = 0x5C;      // port 5, link bits, channel 0
constexpr std::uint8_t kLogControl = 0x5D;  // channel 1
constexpr std::uint8_t kLogData = 0x5E;     // channel 2
constexpr std::uint8_t kParamToc = 0x2C;
constexpr std::uint8_t kParamRead = 0x2D;
constexpr std::uint8_t kParamWrite = 0x2E;
constexpr std::uint8_t kParamMisc = 0x2F;

}  // namespace

TEST(CrtpToc, Requests) {
  const auto info = crtp::encode_toc_info_request(crtp::Port::kLog);
  EXPECT_EQ(info.header, kLogToc);
  EXPECT_EQ(bytes_of(info), (Bytes{0x03}));
  const auto item = crtp::encode_toc_item_request(crtp::Port::kParam, 0x0102);
  EXPECT_EQ(item.header, kParamToc);
  EXPECT_EQ(bytes_of(item), (Bytes{0x02, 0x02, 0x01}));
}

TEST(CrtpToc, InfoOfBothPorts) {
  // Log: count 0x0150, CRC 0xDEADBEEF, LOG_MAX_BLOCKS 16, LOG_MAX_OPS 128.
  auto log = crtp::decode_toc_info(
      packet(kLogToc, {0x03, 0x50, 0x01, 0xEF, 0xBE, 0xAD, 0xDE, 16, 128}), crtp::Port::kLog);
  ASSERT_TRUE(log);
  EXPECT_EQ(log->count, 0x150);
  EXPECT_EQ(log->crc, 0xDEADBEEFu);
  EXPECT_EQ(log->max_blocks, 16);
  EXPECT_EQ(log->max_ops, 128);
  // Param: 7 bytes, no limits.
  auto param =
      crtp::decode_toc_info(packet(kParamToc, {0x03, 0x02, 0x00, 1, 2, 3, 4}), crtp::Port::kParam);
  ASSERT_TRUE(param);
  EXPECT_EQ(param->count, 2);
  EXPECT_EQ(param->crc, 0x04030201u);
  // The param layout is too short for the log port; another port or command is refused.
  EXPECT_EQ(crtp::decode_toc_info(packet(kLogToc, {0x03, 0x02, 0x00, 1, 2, 3, 4}), crtp::Port::kLog)
                .error(),
            crtp::DecodeError::kTooShort);
  EXPECT_EQ(
      crtp::decode_toc_info(packet(kParamToc, {0x03, 0, 0, 0, 0, 0, 0}), crtp::Port::kLog).error(),
      crtp::DecodeError::kWrongPort);
  EXPECT_EQ(crtp::decode_toc_info(packet(kLogToc, {0x01, 0, 0, 0, 0, 0, 0, 0, 0}), crtp::Port::kLog)
                .error(),
            crtp::DecodeError::kWrongType);
  // Round trip of the Crazyflie's side.
  const crtp::TocInfo mine{.count = 7, .crc = 0x11223344, .max_blocks = 16, .max_ops = 128};
  auto back =
      crtp::decode_toc_info(crtp::encode_toc_info_reply(crtp::Port::kLog, mine), crtp::Port::kLog);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->crc, mine.crc);
  EXPECT_EQ(back->max_ops, 128);
}

TEST(CrtpToc, Items) {
  // pm.vbat, a float (log type 7), id 3.
  const Bytes vbat{0x02, 0x03, 0x00, 0x07, 'p', 'm', 0, 'v', 'b', 'a', 't', 0};
  const crtp::Packet vbat_packet = packet(kLogToc, vbat);  // the view points into it
  auto item = crtp::decode_toc_item(vbat_packet, crtp::Port::kLog);
  ASSERT_TRUE(item);
  EXPECT_EQ(item->id, 3);
  EXPECT_EQ(item->type, 0x07);
  EXPECT_EQ(item->group, "pm");
  EXPECT_EQ(item->name, "vbat");
  auto again = crtp::encode_toc_item_reply(crtp::Port::kLog, *item);
  ASSERT_TRUE(again);
  EXPECT_EQ(bytes_of(*again), vbat);
  // An id past the end: the lone command byte.
  const auto end = packet(kParamToc, {0x02});
  EXPECT_TRUE(crtp::is_toc_item_past_end(end, crtp::Port::kParam));
  EXPECT_FALSE(crtp::is_toc_item_past_end(end, crtp::Port::kLog));
  EXPECT_EQ(crtp::decode_toc_item(end, crtp::Port::kParam).error(), crtp::DecodeError::kTooShort);
  EXPECT_EQ(bytes_of(crtp::encode_toc_item_past_end(crtp::Port::kLog)), (Bytes{0x02}));
  // Unterminated name, empty name, unprintable group.
  EXPECT_EQ(crtp::decode_toc_item(packet(kLogToc, {0x02, 0, 0, 7, 'p', 0, 'v'}), crtp::Port::kLog)
                .error(),
            crtp::DecodeError::kBadValue);
  EXPECT_EQ(
      crtp::decode_toc_item(packet(kLogToc, {0x02, 0, 0, 7, 'p', 0, 0}), crtp::Port::kLog).error(),
      crtp::DecodeError::kBadValue);
  EXPECT_EQ(
      crtp::decode_toc_item(packet(kLogToc, {0x02, 0, 0, 7, 0x01, 0, 'v', 0}), crtp::Port::kLog)
          .error(),
      crtp::DecodeError::kBadValue);
  // A name too long for one packet cannot be served.
  const std::string long_name(24, 'x');
  EXPECT_EQ(crtp::encode_toc_item_reply(crtp::Port::kLog, {0, 7, "grp", long_name}).error(),
            crtp::DecodeError::kOversize);
}

TEST(CrtpToc, TableLookup) {
  const crtp::Toc toc(42, {{0, 7, "pm", "vbat"}, {1, 4, "pm", "state"}});
  ASSERT_NE(toc.find("pm.state"), nullptr);
  EXPECT_EQ(toc.find("pm.state")->id, 1);
  EXPECT_EQ(toc.find("pm", "vbat")->full_name(), "pm.vbat");
  EXPECT_EQ(toc.find("pm"), nullptr);
  EXPECT_EQ(toc.find("pm.vbatt"), nullptr);
}

TEST(CrtpLog, TypesAndSizes) {
  EXPECT_EQ(crtp::log_type_from_byte(0x07), crtp::LogType::kFloat);
  // The high bits are firmware flags (LOG_BY_FUNCTION 0x40, LOG_CORE 0x20).
  EXPECT_EQ(crtp::log_type_from_byte(0x64), crtp::LogType::kInt8);
  EXPECT_FALSE(crtp::log_type_from_byte(0x00));
  EXPECT_FALSE(crtp::log_type_from_byte(0x09));
  EXPECT_EQ(crtp::log_type_size(crtp::LogType::kFp16), 2u);
  EXPECT_EQ(crtp::log_type_size(crtp::LogType::kUint32), 4u);
  EXPECT_STREQ(crtp::to_string(crtp::LogType::kUint16), "uint16_t");
}

TEST(CrtpLog, ControlRequests) {
  // Create block 1 with pm.vbat (id 3, float) and pm.state (id 4, int8).
  const crtp::LogBlockVariable vars[] = {{3, crtp::LogType::kFloat}, {4, crtp::LogType::kInt8}};
  auto create = crtp::encode_log_create_block(1, vars);
  ASSERT_TRUE(create);
  EXPECT_EQ(create->header, kLogControl);
  EXPECT_EQ(bytes_of(*create), (Bytes{0x06, 0x01, 0x77, 0x03, 0x00, 0x44, 0x04, 0x00}));
  auto append = crtp::encode_log_append_block(1, std::span(vars, 1));
  ASSERT_TRUE(append);
  EXPECT_EQ(bytes_of(*append), (Bytes{0x07, 0x01, 0x77, 0x03, 0x00}));
  EXPECT_EQ(bytes_of(crtp::encode_log_start_block(1, 10)), (Bytes{0x03, 0x01, 10}));
  EXPECT_EQ(bytes_of(crtp::encode_log_start_block_v2(1, 1000)), (Bytes{0x08, 0x01, 0xE8, 0x03}));
  EXPECT_EQ(bytes_of(crtp::encode_log_stop_block(1)), (Bytes{0x04, 0x01}));
  EXPECT_EQ(bytes_of(crtp::encode_log_delete_block(1)), (Bytes{0x02, 0x01}));
  EXPECT_EQ(bytes_of(crtp::encode_log_reset()), (Bytes{0x05}));
  // 10 variables do not fit one packet; 7 floats do not fit one block (28 > 26 bytes).
  const std::vector<crtp::LogBlockVariable> ten(10, {0, crtp::LogType::kUint8});
  EXPECT_EQ(crtp::encode_log_create_block(1, ten).error(), crtp::DecodeError::kOversize);
  const std::vector<crtp::LogBlockVariable> seven(7, {0, crtp::LogType::kFloat});
  EXPECT_EQ(crtp::encode_log_create_block(1, seven).error(), crtp::DecodeError::kOversize);
  const std::vector<crtp::LogBlockVariable> nine(9, {0, crtp::LogType::kUint16});
  EXPECT_TRUE(crtp::encode_log_create_block(1, nine));
  // Periods in 10 ms units, rounded and clamped to the u8 field.
  EXPECT_EQ(crtp::log_period_units(100), 10);
  EXPECT_EQ(crtp::log_period_units(14), 1);
  EXPECT_EQ(crtp::log_period_units(15), 2);
  EXPECT_EQ(crtp::log_period_units(0), 1);
  EXPECT_EQ(crtp::log_period_units(10'000), 255);
}

TEST(CrtpLog, ControlRepliesAndErrors) {
  auto ok = crtp::decode_log_control_reply(packet(kLogControl, {0x06, 0x01, 0x00}));
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->command, crtp::LogCommand::kCreate);
  EXPECT_EQ(ok->block, 1);
  EXPECT_EQ(ok->error, 0);
  const crtp::Packet request = *crtp::encode_log_create_block(1, {});
  EXPECT_TRUE(crtp::is_reply_to(*ok, request));
  EXPECT_FALSE(crtp::is_reply_to(*ok, *crtp::encode_log_create_block(2, {})));
  EXPECT_FALSE(crtp::is_reply_to(*ok, crtp::encode_log_start_block(1, 1)));
  // EEXIST (17) from a second create of block 1.
  auto exists = crtp::decode_log_control_reply(packet(kLogControl, {0x06, 0x01, 17}));
  ASSERT_TRUE(exists);
  EXPECT_STREQ(crtp::firmware_error_name(exists->error), "EEXIST");
  EXPECT_STREQ(crtp::firmware_error_meaning(exists->error),
               "a log block with this id exists already");
  EXPECT_STREQ(crtp::firmware_error_name(12), "ENOMEM");
  EXPECT_STREQ(crtp::firmware_error_name(2), "ENOENT");
  EXPECT_STREQ(crtp::firmware_error_name(7), "E2BIG");
  EXPECT_STREQ(crtp::firmware_error_name(99), "E?");
  EXPECT_EQ(crtp::decode_log_control_reply(packet(kLogControl, {0x06, 0x01})).error(),
            crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::decode_log_control_reply(packet(kLogControl, {0x42, 0x01, 0})).error(),
            crtp::DecodeError::kWrongType);
  EXPECT_EQ(crtp::decode_log_control_reply(packet(kLogData, {0x06, 0x01, 0})).error(),
            crtp::DecodeError::kWrongPort);
}

TEST(CrtpLog, TheCrazyfliesSideReadsRequests) {
  const crtp::LogBlockVariable vars[] = {{3, crtp::LogType::kFloat}, {260, crtp::LogType::kFp16}};
  const crtp::Packet create_packet = *crtp::encode_log_create_block(5, vars);
  auto create = crtp::decode_log_control_request(create_packet);
  ASSERT_TRUE(create);
  EXPECT_EQ(create->command, crtp::LogCommand::kCreate);
  EXPECT_EQ(create->block, 5);
  ASSERT_EQ(create->variable_bytes.size(), 6u);
  EXPECT_EQ(crtp::log_request_variable(*create, 1)->id, 260);
  EXPECT_EQ(crtp::log_request_variable(*create, 1)->type, crtp::LogType::kFp16);
  EXPECT_EQ(crtp::log_request_variable(*create, 2).error(), crtp::DecodeError::kTooShort);
  auto start = crtp::decode_log_control_request(crtp::encode_log_start_block(5, 25));
  ASSERT_TRUE(start);
  EXPECT_EQ(start->period_ms, 250);
  auto start2 = crtp::decode_log_control_request(crtp::encode_log_start_block_v2(5, 1234));
  EXPECT_EQ(start2->period_ms, 1234);
  EXPECT_EQ(crtp::decode_log_control_request(packet(kLogControl, {0x03, 5})).error(),
            crtp::DecodeError::kTooShort);
  // A type nibble the firmware does not define (0).
  // The request views the packet's bytes: the packet outlives it.
  const crtp::Packet bad_packet = packet(kLogControl, {0x06, 5, 0x00, 1, 0});
  auto bad_type = crtp::decode_log_control_request(bad_packet);
  ASSERT_TRUE(bad_type);
  EXPECT_EQ(crtp::log_request_variable(*bad_type, 0).error(), crtp::DecodeError::kBadValue);
  const auto reply = crtp::encode_log_control_reply({crtp::LogCommand::kStart, 5, 2});
  EXPECT_EQ(reply.header, kLogControl);
  EXPECT_EQ(bytes_of(reply), (Bytes{0x03, 5, 2}));
}

TEST(CrtpLog, DataOfEveryType) {
  // Block 9 at 0x123456 ms: u8 200, u16 0xBEEF, u32 0xDEADBEEF, i8 -5, i16 -300, i32 -70000,
  // float 3.5, FP16 1.5 (0x3E00) = 1+2+4+1+2+4+4+2 = 20 value bytes.
  const Bytes data{9,    0x56, 0x34, 0x12, 200,  0xEF, 0xBE, 0xEF, 0xBE, 0xAD, 0xDE, 0xFB,
                   0xD4, 0xFE, 0x90, 0xEE, 0xFE, 0xFF, 0x00, 0x00, 0x60, 0x40, 0x00, 0x3E};
  const crtp::Packet data_packet = packet(kLogData, data);
  auto decoded = crtp::decode_log_data(data_packet);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->block, 9);
  EXPECT_EQ(decoded->timestamp_ms, 0x123456u);
  const crtp::LogType types[] = {
      crtp::LogType::kUint8, crtp::LogType::kUint16, crtp::LogType::kUint32, crtp::LogType::kInt8,
      crtp::LogType::kInt16, crtp::LogType::kInt32,  crtp::LogType::kFloat,  crtp::LogType::kFp16};
  double values[8] = {};
  ASSERT_TRUE(crtp::decode_log_values(*decoded, types, values));
  EXPECT_EQ(values[0], 200);
  EXPECT_EQ(values[1], 0xBEEF);
  EXPECT_EQ(values[2], 0xDEADBEEFu);
  EXPECT_EQ(values[3], -5);
  EXPECT_EQ(values[4], -300);
  EXPECT_EQ(values[5], -70000);
  EXPECT_EQ(values[6], 3.5);
  EXPECT_EQ(values[7], 1.5);
  // The Crazyflie's side writes the same bytes.
  crtp::Packet mine = crtp::encode_log_data_header(9, 0x123456);
  const double in[] = {200, 0xBEEF, 0xDEADBEEFu, -5, -300, -70000, 3.5, 1.5};
  for (std::size_t i = 0; i < 8; ++i) {
    ASSERT_TRUE(crtp::append_log_value(mine, types[i], in[i]));
  }
  EXPECT_EQ(bytes_of(mine), data);
  // One type too many or too few: the packet is not this block's.
  EXPECT_EQ(crtp::decode_log_values(*decoded, std::span(types, 7), values).error(),
            crtp::DecodeError::kOversize);
  const crtp::LogType more[] = {crtp::LogType::kFloat, crtp::LogType::kFloat,
                                crtp::LogType::kFloat, crtp::LogType::kFloat,
                                crtp::LogType::kFloat, crtp::LogType::kFloat};
  EXPECT_EQ(crtp::decode_log_values(*decoded, more, values).error(), crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::decode_log_data(packet(kLogData, {9, 0, 0})).error(),
            crtp::DecodeError::kTooShort);
  // The firmware drops values that no longer fit: so does the encoder.
  crtp::Packet full = crtp::encode_log_data_header(1, 0);
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(crtp::append_log_value(full, crtp::LogType::kFloat, i));
  }
  EXPECT_TRUE(crtp::append_log_value(full, crtp::LogType::kUint16, 1));
  EXPECT_FALSE(crtp::append_log_value(full, crtp::LogType::kUint8, 1));
  // Integers saturate instead of wrapping.
  crtp::Packet sat = crtp::encode_log_data_header(1, 0);
  ASSERT_TRUE(crtp::append_log_value(sat, crtp::LogType::kUint8, 300));
  ASSERT_TRUE(crtp::append_log_value(sat, crtp::LogType::kInt8, -300));
  EXPECT_EQ(sat.data[4], 255);
  EXPECT_EQ(static_cast<std::int8_t>(sat.data[5]), -128);
}

TEST(CrtpLog, HalfPrecision) {
  EXPECT_EQ(crtp::float_to_half(1.0F), 0x3C00);
  EXPECT_EQ(crtp::float_to_half(-2.0F), 0xC000);
  EXPECT_EQ(crtp::float_to_half(65504.0F), 0x7BFF);
  EXPECT_EQ(crtp::float_to_half(1e6F), 0x7C00);
  EXPECT_EQ(crtp::float_to_half(0.0F), 0x0000);
  EXPECT_EQ(crtp::float_to_half(5.960464477539063e-08F), 0x0001);  // smallest subnormal
  EXPECT_EQ(crtp::half_to_float(0x0001), 5.960464477539063e-08F);
  EXPECT_EQ(crtp::half_to_float(0x3555), 0.333251953125F);
  EXPECT_EQ(crtp::half_to_float(0x7C00), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(crtp::half_to_float(0x7E00)));
  EXPECT_TRUE(std::isnan(crtp::half_to_float(crtp::float_to_half(std::nanf("")))));
  // Every half survives the round trip (NaN payloads aside).
  for (std::uint32_t h = 0; h < 0x10000; ++h) {
    const float f = crtp::half_to_float(static_cast<std::uint16_t>(h));
    if (!std::isnan(f)) {
      ASSERT_EQ(crtp::float_to_half(f), h) << h;
    }
  }
  // Round to nearest even: 1 + 2^-11 is half-way between 1 and the next half.
  EXPECT_EQ(crtp::float_to_half(1.00048828125F), 0x3C00);
  EXPECT_EQ(crtp::float_to_half(1.00146484375F), 0x3C02);
}

TEST(CrtpLog, TimestampUnwrapsAcrossTheWrap) {
  crtp::LogTimestampUnwrapper u;
  constexpr std::uint32_t kTop = (1u << 24) - 1;
  EXPECT_EQ(u.unwrap(kTop - 10), kTop - 10);
  EXPECT_EQ(u.unwrap(kTop), kTop);
  EXPECT_EQ(u.unwrap(5), std::int64_t{kTop} + 6);  // wrapped: 2^24 + 5
  EXPECT_EQ(u.unwrap(15), (std::int64_t{1} << 24) + 15);
  // A late packet from before the wrap maps to the past, not to another wrap.
  EXPECT_EQ(u.unwrap(kTop - 2), kTop - 2);
  EXPECT_EQ(u.unwrap(25), (std::int64_t{1} << 24) + 25);
  // Many wraps in steps of 1 s stay monotonic.
  std::int64_t last = u.unwrap(25);
  std::uint32_t raw = 25;
  for (int i = 0; i < 100'000; ++i) {
    raw = (raw + 1000) & kTop;
    const std::int64_t t = u.unwrap(raw);
    ASSERT_EQ(t, last + 1000);
    last = t;
  }
  u.reset();
  EXPECT_EQ(u.unwrap(7), 7);
}

TEST(CrtpParam, TypeBytes) {
  auto f = crtp::decode_param_type(0x06);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->type, crtp::ParamType::kFloat);
  EXPECT_FALSE(f->read_only);
  // stabilizer.estimator: uint8 (0x08); a read-only core uint32 (0x40 | 0x20 | 0x0A).
  EXPECT_EQ(crtp::decode_param_type(0x08)->type, crtp::ParamType::kUint8);
  auto ro = crtp::decode_param_type(0x6A);
  ASSERT_TRUE(ro);
  EXPECT_EQ(ro->type, crtp::ParamType::kUint32);
  EXPECT_TRUE(ro->read_only);
  EXPECT_TRUE(ro->core);
  EXPECT_TRUE(crtp::decode_param_type(0x16)->extended);
  EXPECT_EQ(crtp::decode_param_type(0x81).error(), crtp::DecodeError::kBadValue);  // group
  EXPECT_EQ(crtp::decode_param_type(0x04).error(), crtp::DecodeError::kBadValue);
  EXPECT_EQ(crtp::decode_param_type(0x0C).error(), crtp::DecodeError::kBadValue);
  EXPECT_EQ(crtp::param_type_size(crtp::ParamType::kInt64), 8u);
  EXPECT_EQ(crtp::param_type_size(crtp::ParamType::kFp16), 2u);
  EXPECT_STREQ(crtp::to_string(crtp::ParamType::kUint16), "uint16_t");
}

TEST(CrtpParam, ValuesOfEveryType) {
  struct Case {
    crtp::ParamType type;
    double value;
    Bytes bytes;
  };
  const Case cases[] = {
      {crtp::ParamType::kInt8, -2, {0xFE}},
      {crtp::ParamType::kInt16, -2, {0xFE, 0xFF}},
      {crtp::ParamType::kInt32, 70000, {0x70, 0x11, 0x01, 0x00}},
      {crtp::ParamType::kInt64, -1, Bytes(8, 0xFF)},
      {crtp::ParamType::kUint8, 2, {0x02}},
      {crtp::ParamType::kUint16, 0xBEEF, {0xEF, 0xBE}},
      {crtp::ParamType::kUint32, 0xDEADBEEF, {0xEF, 0xBE, 0xAD, 0xDE}},
      {crtp::ParamType::kUint64, 1, {1, 0, 0, 0, 0, 0, 0, 0}},
      {crtp::ParamType::kFp16, 1.5, {0x00, 0x3E}},
      {crtp::ParamType::kFloat, 0.5, {0x00, 0x00, 0x00, 0x3F}},
      {crtp::ParamType::kDouble, 2.0, {0, 0, 0, 0, 0, 0, 0, 0x40}},
  };
  for (const Case& c : cases) {
    auto v = crtp::param_value_from_double(c.type, c.value);
    ASSERT_TRUE(v) << crtp::to_string(c.type);
    EXPECT_EQ(Bytes(v->bytes().begin(), v->bytes().end()), c.bytes) << crtp::to_string(c.type);
    EXPECT_EQ(crtp::param_value_as_double(*v), c.value) << crtp::to_string(c.type);
    auto back = crtp::param_value_from_bytes(c.type, c.bytes);
    ASSERT_TRUE(back);
    EXPECT_EQ(crtp::param_value_as_double(*back), c.value);
  }
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kUint8, 256));
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kUint8, -1));
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kInt16, 1.5));
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kFloat, std::nan("")));
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kFloat, 1e39));
  EXPECT_FALSE(crtp::param_value_from_double(crtp::ParamType::kFp16, 70000));
  EXPECT_EQ(crtp::param_value_from_bytes(crtp::ParamType::kFloat, Bytes{1, 2}).error(),
            crtp::DecodeError::kTooShort);
}

TEST(CrtpParam, ReadWriteAndTheEcho) {
  // Read id 0x0105: [05 01]; the reply [05 01 00 value] or [05 01 ENOENT].
  const auto read = crtp::encode_param_read(0x0105);
  EXPECT_EQ(read.header, kParamRead);
  EXPECT_EQ(bytes_of(read), (Bytes{0x05, 0x01}));
  const crtp::Packet reply_packet = packet(kParamRead, {0x05, 0x01, 0x00, 0x02});
  auto reply = crtp::decode_param_read_reply(reply_packet);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->id, 0x0105);
  EXPECT_EQ(reply->error, 0);
  EXPECT_EQ(Bytes(reply->value.begin(), reply->value.end()), Bytes{0x02});
  auto missing = crtp::decode_param_read_reply(packet(kParamRead, {0x05, 0x01, 2}));
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->error, crtp::kErrNoEntry);
  EXPECT_TRUE(missing->value.empty());
  EXPECT_EQ(crtp::decode_param_read_reply(packet(kParamRead, {0x05, 0x01, 0x00})).error(),
            crtp::DecodeError::kTooShort);

  // Write locSrv.extPosStdDev (float) = 0.5: [id, value]; the echo is the same packet.
  const auto value = *crtp::param_value_from_double(crtp::ParamType::kFloat, 0.5);
  const auto write = crtp::encode_param_write(7, value);
  EXPECT_EQ(write.header, kParamWrite);
  EXPECT_EQ(bytes_of(write), (Bytes{0x07, 0x00, 0x00, 0x00, 0x00, 0x3F}));
  auto echo = crtp::decode_param_write(write);
  ASSERT_TRUE(echo);
  EXPECT_EQ(crtp::check_write_echo(7, value, *echo).result, crtp::WriteEcho::kConfirmed);
  // Other bytes back: a mismatch (the firmware wrote what it received; the link changed it).
  const crtp::Packet changed_packet = packet(kParamWrite, {0x07, 0x00, 0, 0, 0x80, 0x3F});
  auto changed = crtp::decode_param_write(changed_packet);
  EXPECT_EQ(crtp::check_write_echo(7, value, *changed).result, crtp::WriteEcho::kMismatch);
  const crtp::Packet other_packet = packet(kParamWrite, {0x08, 0x00, 0, 0, 0, 0x3F});
  auto other_id = crtp::decode_param_write(other_packet);
  EXPECT_EQ(crtp::check_write_echo(7, value, *other_id).result, crtp::WriteEcho::kMismatch);
  // [id, ENOENT] for an id the firmware does not have.
  const crtp::Packet error_packet = crtp::encode_param_error_reply(2, 7, crtp::kErrNoEntry);
  auto error = crtp::decode_param_write(error_packet);
  const auto check = crtp::check_write_echo(7, value, *error);
  EXPECT_EQ(check.result, crtp::WriteEcho::kFirmwareError);
  EXPECT_EQ(check.error, crtp::kErrNoEntry);

  // The Crazyflie's side.
  EXPECT_EQ(*crtp::decode_param_read_request(read), 0x0105);
  EXPECT_EQ(crtp::decode_param_read_request(packet(kParamRead, {0x05})).error(),
            crtp::DecodeError::kTooShort);
  const auto served = crtp::encode_param_read_reply(0x0105, value);
  EXPECT_EQ(bytes_of(served), (Bytes{0x05, 0x01, 0x00, 0x00, 0x00, 0x00, 0x3F}));
}

TEST(CrtpParam, SetByName) {
  const auto value = *crtp::param_value_from_double(crtp::ParamType::kUint8, 2);
  auto p = crtp::encode_param_set_by_name("stabilizer", "estimator", 0x08, value);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->header, kParamMisc);
  Bytes expected{0x00};
  for (char c : std::string_view("stabilizer")) {
    expected.push_back(static_cast<std::uint8_t>(c));
  }
  expected.push_back(0);
  for (char c : std::string_view("estimator")) {
    expected.push_back(static_cast<std::uint8_t>(c));
  }
  expected.insert(expected.end(), {0, 0x08, 0x02});
  EXPECT_EQ(bytes_of(*p), expected);
  // The reply: the same names and an errno.
  Bytes reply_bytes(expected.begin(), expected.end() - 2);
  reply_bytes.push_back(crtp::kErrAccess);
  const crtp::Packet reply_packet = packet(kParamMisc, reply_bytes);
  auto reply = crtp::decode_param_set_by_name_reply(reply_packet);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->group, "stabilizer");
  EXPECT_EQ(reply->name, "estimator");
  EXPECT_EQ(reply->error, crtp::kErrAccess);
  reply_bytes.pop_back();
  EXPECT_EQ(crtp::decode_param_set_by_name_reply(packet(kParamMisc, reply_bytes)).error(),
            crtp::DecodeError::kTooShort);
  EXPECT_EQ(crtp::encode_param_set_by_name(std::string(22, 'g'), "name", 0x08, value).error(),
            crtp::DecodeError::kOversize);
}

TEST(CrtpLogParam, GarbageGivesErrors) {
  // Runs of one byte value (0..7 bytes) on every log and param channel: each decoder gives a
  // value or an error, and a run that is not even a header plus a command never decodes.
  for (std::uint8_t header :
       {kLogToc, kLogControl, kLogData, kParamToc, kParamRead, kParamWrite, kParamMisc}) {
    for (unsigned a = 0; a < 256; a += 3) {
      for (std::size_t n = 0; n < 8; ++n) {
        const crtp::Packet p = packet(header, Bytes(n, static_cast<std::uint8_t>(a)));
        int decoded = 0;
        decoded += crtp::decode_toc_info(p, crtp::Port::kLog) ? 1 : 0;
        decoded += crtp::decode_toc_item(p, crtp::Port::kParam) ? 1 : 0;
        decoded += crtp::decode_log_control_reply(p) ? 1 : 0;
        decoded += crtp::decode_log_control_request(p) ? 1 : 0;
        decoded += crtp::decode_log_data(p) ? 1 : 0;
        decoded += crtp::decode_param_read_reply(p) ? 1 : 0;
        decoded += crtp::decode_param_write(p) ? 1 : 0;
        decoded += crtp::decode_param_set_by_name_reply(p) ? 1 : 0;
        if (n == 0) {
          EXPECT_EQ(decoded, 0) << int{header};
        }
      }
    }
  }
}
