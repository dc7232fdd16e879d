// The simulated Crazyflie's log and param services answer bad requests as the firmware does
// (log.c, param_logic.c): E2BIG, ENOENT, ENOEXEC, EEXIST, silence for a read-only write,
// set-by-name errors, the TOC's lone [0x02] past the end; data packets on the period grid; the
// battery drains with thrust, sags under load and goes low before it shuts down.
#include "core/sim/log_param_service.hpp"

#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/crtp/toc.hpp"
#include "core/sim/battery.hpp"

namespace crtp = fbpf::core::proto::crtp;
namespace sim = fbpf::core::sim;

namespace {

constexpr std::int64_t kMs = 1'000'000;

crtp::Packet control(std::vector<std::uint8_t> bytes) {
  crtp::Packet p;
  p.header = crtp::make_header(crtp::Port::kLog, crtp::kLogControlChannel);
  crtp::PayloadWriter(p).bytes(bytes);
  return p;
}

std::uint8_t error_of(const std::optional<crtp::Packet>& reply) {
  EXPECT_TRUE(reply);
  const auto r = crtp::decode_log_control_reply(*reply);
  EXPECT_TRUE(r);
  return r ? r->error : 0xFF;
}

std::uint16_t id_of(const sim::LogParamService&, std::string_view full_name) {
  const auto vars = sim::crazyflie_log_variables();
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].group + "." + vars[i].name == full_name) {
      return static_cast<std::uint16_t>(i);
    }
  }
  ADD_FAILURE() << full_name;
  return 0;
}

}  // namespace

TEST(LogParamService, TocAnswersAndEndsWithTheLoneCommandByte) {
  sim::LogParamService s;
  const auto info = s.handle(crtp::encode_toc_info_request(crtp::Port::kLog), 0);
  ASSERT_TRUE(info);
  const auto decoded = crtp::decode_toc_info(*info, crtp::Port::kLog);
  ASSERT_TRUE(decoded);
  EXPECT_EQ(decoded->count, sim::crazyflie_log_variables().size());
  EXPECT_EQ(decoded->crc, s.log_crc());
  const auto past = s.handle(crtp::encode_toc_item_request(crtp::Port::kLog, decoded->count), 0);
  ASSERT_TRUE(past);
  EXPECT_TRUE(crtp::is_toc_item_past_end(*past, crtp::Port::kLog));
  const auto item = s.handle(crtp::encode_toc_item_request(crtp::Port::kParam, 2), 0);
  ASSERT_TRUE(item);
  const auto view = crtp::decode_toc_item(*item, crtp::Port::kParam);
  ASSERT_TRUE(view);
  EXPECT_EQ(view->group, "locSrv");
  EXPECT_EQ(view->name, "extPosStdDev");
  EXPECT_NE(s.log_crc(), s.param_crc());
  EXPECT_EQ(sim::crc32(std::array<std::uint8_t, 9>{'1', '2', '3', '4', '5', '6', '7', '8', '9'}),
            0xCBF43926u);  // the CRC-32 check value
}

TEST(LogParamService, LogControlErrorsAsTheFirmware) {
  sim::LogParamService s;
  const std::uint16_t x = id_of(s, "stateEstimate.x");
  const auto lo = static_cast<std::uint8_t>(x & 0xFF);
  const auto hi = static_cast<std::uint8_t>(x >> 8);
  // Unknown command → ENOEXEC, echoing command and block.
  const auto noexec = s.handle(control({0x42, 3}), 0);
  ASSERT_TRUE(noexec);
  EXPECT_EQ(noexec->data[0], 0x42);
  EXPECT_EQ(noexec->data[1], 3);
  EXPECT_EQ(noexec->data[2], crtp::kErrNoExec);
  // Unknown variable id → ENOENT.
  EXPECT_EQ(error_of(s.handle(control({0x06, 1, 0x77, 0xF0, 0x00}), 0)), crtp::kErrNoEntry);
  // The block exists now (the firmware keeps it): a second create is EEXIST.
  EXPECT_EQ(error_of(s.handle(control({0x06, 1, 0x77, lo, hi}), 0)), crtp::kErrExists);
  // Six floats fit (24 bytes); a seventh is E2BIG, and the six stay.
  EXPECT_EQ(error_of(s.handle(control({0x06, 2, 0x77, lo, hi, 0x77, lo, hi, 0x77, lo, hi}), 0)), 0);
  EXPECT_EQ(error_of(s.handle(
                control({0x07, 2, 0x77, lo, hi, 0x77, lo, hi, 0x77, lo, hi, 0x77, lo, hi}), 0)),
            crtp::kErrTooBig);
  // Append, start, stop, delete of a block that does not exist → ENOENT.
  for (int cmd : {0x07, 0x03, 0x04, 0x02}) {
    EXPECT_EQ(error_of(s.handle(control({static_cast<std::uint8_t>(cmd), 9, 1}), 0)),
              crtp::kErrNoEntry)
        << cmd;
  }
  EXPECT_EQ(s.active_blocks(), 2u);
  EXPECT_EQ(error_of(s.handle(control({0x05}), 0)), 0);
  EXPECT_EQ(s.active_blocks(), 0u);
}

TEST(LogParamService, DataOnThePeriodGridAndSingleShot) {
  sim::LogParamService s;
  const std::uint16_t vbat = id_of(s, "pm.vbat");
  ASSERT_EQ(error_of(s.handle(control({0x06, 4, 0x77, static_cast<std::uint8_t>(vbat), 0}), 0)), 0);
  // As FP16: the firmware converts the float.
  ASSERT_EQ(error_of(s.handle(control({0x07, 4, 0x88, static_cast<std::uint8_t>(vbat), 0}), 0)), 0);
  ASSERT_EQ(error_of(s.handle(control({0x03, 4, 5}), 1000 * kMs)), 0);  // 50 ms
  std::array<crtp::Packet, 16> out;
  EXPECT_EQ(s.due(1049 * kMs, out), 0u);
  ASSERT_EQ(s.due(1051 * kMs, out), 1u);
  const auto data = crtp::decode_log_data(out[0]);
  ASSERT_TRUE(data);
  EXPECT_EQ(data->timestamp_ms, 1050u);
  double v[2] = {};
  const crtp::LogType types[] = {crtp::LogType::kFloat, crtp::LogType::kFp16};
  ASSERT_TRUE(crtp::decode_log_values(*data, types, v));
  EXPECT_FLOAT_EQ(static_cast<float>(v[0]), 4.2F);
  EXPECT_NEAR(v[1], 4.2, 0.002);
  // Late by three periods: one packet, then back on the grid.
  ASSERT_EQ(s.due(1230 * kMs, out), 1u);
  EXPECT_EQ(crtp::decode_log_data(out[0])->timestamp_ms, 1100u);
  EXPECT_EQ(s.due(1249 * kMs, out), 0u);
  ASSERT_EQ(s.due(1250 * kMs, out), 1u);
  // Period 0: one packet now, then nothing.
  ASSERT_EQ(error_of(s.handle(control({0x03, 4, 0}), 2000 * kMs)), 0);
  EXPECT_EQ(s.due(2000 * kMs, out), 1u);
  EXPECT_EQ(s.due(3000 * kMs, out), 0u);
}

TEST(LogParamService, ParamRepliesAsTheFirmware) {
  sim::LogParamService s;
  // Unknown id: [id, ENOENT] on read and write.
  const auto missing = s.handle(crtp::encode_param_read(500), 0);
  ASSERT_TRUE(missing);
  EXPECT_EQ(crtp::decode_param_read_reply(*missing)->error, crtp::kErrNoEntry);
  const auto value = *crtp::param_value_from_double(crtp::ParamType::kUint8, 1);
  const auto write_missing = s.handle(crtp::encode_param_write(500, value), 0);
  ASSERT_TRUE(write_missing);
  EXPECT_EQ(write_missing->size, 3);
  // Read-only (firmware.modified, id 1): no answer at all, and the value stays.
  EXPECT_FALSE(s.handle(crtp::encode_param_write(1, value), 0));
  EXPECT_EQ(*s.param("firmware.modified"), 0);
  EXPECT_EQ(s.param_writes(), 0u);
  // Set by name: wrong type EINVAL, read-only EACCES, unknown ENOENT, right type 0.
  const auto by_name = [&](std::string_view g, std::string_view n, std::uint8_t type) {
    const auto reply = s.handle(*crtp::encode_param_set_by_name(g, n, type, value), 0);
    EXPECT_TRUE(reply);
    return crtp::decode_param_set_by_name_reply(*reply)->error;
  };
  EXPECT_EQ(by_name("stabilizer", "estimator", 0x00), crtp::kErrInvalid);
  EXPECT_EQ(by_name("firmware", "modified", 0x08), crtp::kErrAccess);
  EXPECT_EQ(by_name("stabilizer", "nope", 0x08), crtp::kErrNoEntry);
  EXPECT_EQ(by_name("stabilizer", "estimator", 0x08), 0);
  EXPECT_EQ(*s.param("stabilizer.estimator"), 1);
}

// pm.state as the firmware judges it: below pm.lowVoltage for 5 s before low power (a take-off's
// sag does not count), back to battery as soon as the voltage recovers.
TEST(Battery, LowPowerOnlyAfterFiveSecondsBelowTheThreshold) {
  sim::Battery b({.capacity_mah = 0.0, .initial_charge = 0.3});  // no drain: the sag alone
  b.drain(1.0, 0.1);                                             // full thrust: deep sag
  ASSERT_LT(b.voltage(), 3.0);
  EXPECT_EQ(b.state(3.2, 3.0), sim::kPmShutDown) << "the instant's verdict";
  for (int i = 0; i < 49; ++i) {
    EXPECT_EQ(b.judge_state(3.2, 3.0, 0.1), sim::kPmBattery) << i;  // 4.9 s below
  }
  EXPECT_EQ(b.judge_state(3.2, 3.0, 0.2), sim::kPmShutDown);  // 5.1 s below critical too
  b.drain(0.0, 0.1);                                          // at rest: recovers
  EXPECT_EQ(b.judge_state(3.2, 3.0, 0.1), sim::kPmBattery);
  b.drain(0.65, 0.1);  // between the thresholds: low power only
  ASSERT_LT(b.voltage(), 3.2);
  ASSERT_GT(b.voltage(), 3.0);
  EXPECT_EQ(b.judge_state(3.2, 3.0, 5.5), sim::kPmLowPower);
}

TEST(Battery, DrainsWithThrustSagsUnderLoadAndGoesLowBeforeShutdown) {
  sim::Battery b;
  b.drain(0.0, 1.0);
  EXPECT_NEAR(b.voltage(), 4.2, 0.02);
  EXPECT_EQ(b.level_pct(), 100);
  EXPECT_EQ(b.state(3.2, 3.0), sim::kPmBattery);
  const double rest_v = b.voltage();
  b.drain(0.5, 0.001);
  EXPECT_LT(b.voltage(), rest_v - 0.3) << "sag under load";
  // Half thrust until the firmware's thresholds (3.2 V low, 3.0 V critical) are crossed.
  double last_charge = b.charge();
  int low_s = -1;
  int shutdown_s = -1;
  for (int s = 0; s < 3600 && shutdown_s < 0; ++s) {
    b.drain(0.5, 1.0);
    ASSERT_LE(b.charge(), last_charge);
    last_charge = b.charge();
    if (low_s < 0 && b.state(3.2, 3.0) == sim::kPmLowPower) {
      low_s = s;
    }
    if (b.state(3.2, 3.0) == sim::kPmShutDown) {
      shutdown_s = s;
    }
  }
  ASSERT_GT(low_s, 0);
  EXPECT_GT(shutdown_s, low_s);
  // A few minutes of flight on 250 mAh, as a Crazyflie 2.1.
  EXPECT_GT(low_s, 120);
  EXPECT_LT(shutdown_s, 900);
  // Idle draws far less than flight: 10 minutes at rest lose under 10 % of a full charge.
  sim::Battery idle;
  for (int s = 0; s < 600; ++s) {
    idle.drain(0.0, 1.0);
  }
  EXPECT_GT(idle.charge(), 0.9);
}
