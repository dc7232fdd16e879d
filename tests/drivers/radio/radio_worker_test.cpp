// The radio thread's resend rules on a radio link that fails, through the real libusb against the
// fake Crazyradio (umockdev): the vehicle moved to another channel never hears a packet, so no
// ack comes and the vehicle's safelink state stays put; moved back, it hears the resends. Waits
// are bounded by counts; the only time asserted is a lower bound (a setpoint is not given up
// before max_setpoint_age_ns).
#include "drivers/radio/radio_worker.hpp"

#include <chrono>
#include <cmath>
#include <functional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/radio_link.hpp"
#include "tests/drivers/radio/fake_crazyradio.hpp"

using namespace fbpf::drivers::radio;
using fbpf::tests::FakeCrazyradio;
namespace crtp = fbpf::core::proto::crtp;
namespace platform = fbpf::drivers::platform;

namespace {

constexpr std::uint32_t kManyResends = 1'000'000;  // the age or a newer packet ends them first

class RadioWorkerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!FakeCrazyradio::available()) {
      GTEST_SKIP() << "needs the umockdev preload: run under umockdev-wrapper (ctest does)";
    }
  }

  // A started worker on the fake's radio link.
  std::unique_ptr<RadioWorker> start(const WorkerOptions& options,
                                     const char* uri = "radio://0/80/2M/E7E7E7E7E7") {
    RadioLinkOptions o;
    o.uri = std::get<RadioUri>(*parse_link_uri(uri));
    o.timeouts.in_ms = 500;
    auto link = RadioLink::open(o, platform::now_ns());
    EXPECT_TRUE(link) << link.error().message;
    if (!link) {
      return nullptr;
    }
    auto worker = std::make_unique<RadioWorker>(std::move(*link), options);
    EXPECT_TRUE(worker->start());
    return worker;
  }

  void vehicle_away() { fake_.set_vehicle({.channel = 81}); }
  void vehicle_back() { fake_.set_vehicle({}); }

  // With the vehicle away, publishes a pose and returns once it has failed five times.
  static bool resend_a_failing_pose(RadioWorker& worker, const crtp::Packet& packet);

  FakeCrazyradio fake_;
};

// Polls the worker's status every millisecond until `done` holds (at most 5 s); the last status.
LinkStatus wait_for(const RadioWorker& worker, const std::function<bool(const LinkStatus&)>& done) {
  LinkStatus s = worker.status();
  for (int i = 0; i < 5000 && !done(s); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    s = worker.status();
  }
  return s;
}

// Waits as wait_for does, then stops the worker: its final status.
LinkStatus stop_when(RadioWorker& worker, const std::function<bool(const LinkStatus&)>& done) {
  static_cast<void>(wait_for(worker, done));
  worker.stop();
  return worker.status();
}

crtp::Packet pose(float x_m) {
  return crtp::encode_external_pose({{x_m, 0.5F, 1.0F}, {0.0F, 0.0F, 0.0F, 1.0F}});
}

// What the vehicle accepted, in order: 'S' and the thrust for a setpoint, 'P' and x for a pose.
std::vector<std::pair<char, int>> accepted(const FakeCrazyradio& fake) {
  std::vector<std::pair<char, int>> out;
  for (const crtp::Packet& p : fake.accepted()) {
    if (const auto s = crtp::decode_legacy_setpoint(p)) {
      out.emplace_back('S', s->thrust);
    } else if (const auto q = crtp::decode_external_pose(p)) {
      out.emplace_back('P', static_cast<int>(std::lround(q->position.x_m)));
    }
  }
  return out;
}

using Accepted = std::vector<std::pair<char, int>>;

bool RadioWorkerTest::resend_a_failing_pose(RadioWorker& worker, const crtp::Packet& packet) {
  worker.publish_pose(packet, platform::now_ns());
  const auto failed = [](const LinkStatus& l) { return l.counters.no_ack >= 5; };
  return failed(wait_for(worker, failed));
}

}  // namespace

// A pose that gets no ack is resent until a newer pose arrives; the newer one then goes out in
// its place, and the failed one never reaches the vehicle late.
TEST_F(RadioWorkerTest, FailedPoseIsResentUntilANewerOneSupersedesIt) {
  auto worker = start({.max_resends = kManyResends});
  ASSERT_TRUE(worker);
  vehicle_away();
  ASSERT_TRUE(resend_a_failing_pose(*worker, pose(1.0F)));
  worker->publish_pose(pose(2.0F), platform::now_ns());
  LinkStatus s = wait_for(*worker, [](const LinkStatus& l) { return l.poses_superseded == 1; });
  ASSERT_EQ(s.poses_superseded, 1U);
  vehicle_back();
  s = stop_when(*worker, [](const LinkStatus& l) { return l.poses_sent == 1; });
  EXPECT_EQ(s.poses_sent, 1U);
  EXPECT_EQ(s.poses_superseded, 1U);
  EXPECT_EQ(s.poses_overwritten, 0U);
  EXPECT_EQ(s.poses_dropped, 0U);
  EXPECT_EQ(accepted(fake_), (Accepted{{'P', 2}}));
}

// A failed packet goes first whatever came since: a setpoint published while a pose is being
// resent waits for it (the Crazyflie gets them in that order, each once).
TEST_F(RadioWorkerTest, FailedPoseGoesBeforeANewSetpoint) {
  auto worker = start({.max_resends = kManyResends});
  ASSERT_TRUE(worker);
  vehicle_away();
  ASSERT_TRUE(resend_a_failing_pose(*worker, pose(7.0F)));
  worker->publish_setpoint(crtp::encode_legacy_setpoint({.thrust = 3}), platform::now_ns());
  vehicle_back();
  const LinkStatus s =
      stop_when(*worker, [](const LinkStatus& l) { return l.setpoints_sent == 1; });
  EXPECT_EQ(s.poses_sent, 1U);
  EXPECT_EQ(s.setpoints_sent, 1U);
  EXPECT_EQ(accepted(fake_), (Accepted{{'P', 7}, {'S', 3}}));
}

// A pose that keeps failing is given up after max_resends, counted, and not sent later.
TEST_F(RadioWorkerTest, FailingPoseIsDroppedAfterMaxResends) {
  auto worker = start({.max_resends = 5});
  ASSERT_TRUE(worker);
  vehicle_away();
  worker->publish_pose(pose(4.0F), platform::now_ns());
  LinkStatus s = wait_for(*worker, [](const LinkStatus& l) { return l.poses_dropped == 1; });
  ASSERT_EQ(s.poses_dropped, 1U);
  EXPECT_GE(s.counters.no_ack, 6U) << "the first send and five resends";
  vehicle_back();
  const std::uint64_t acked = s.counters.acked;
  s = stop_when(*worker, [acked](const LinkStatus& l) { return l.counters.acked > acked + 3; });
  EXPECT_GT(s.counters.acked, acked + 3) << "null polls get through again";
  EXPECT_EQ(s.poses_sent, 0U);
  EXPECT_EQ(s.poses_dropped, 1U);
  EXPECT_TRUE(accepted(fake_).empty());
  EXPECT_EQ(device_status(s, "radio://0/80").counters.drops, 1U);
}

// A setpoint that gets no ack is resent only while younger than max_setpoint_age_ns: then it is
// dropped, counted, and the vehicle never gets it late; the next setpoint goes out normally.
TEST_F(RadioWorkerTest, FailingSetpointIsDroppedOnceOlderThanItsMaxAge) {
  constexpr std::int64_t kMaxAgeNs = 30 * fbpf::core::kNsPerMs;
  auto worker = start({.max_resends = kManyResends, .max_setpoint_age_ns = kMaxAgeNs});
  ASSERT_TRUE(worker);
  vehicle_away();
  const std::int64_t published_ns = platform::now_ns();
  worker->publish_setpoint(crtp::encode_legacy_setpoint({.thrust = 1}), published_ns);
  LinkStatus s = wait_for(*worker, [](const LinkStatus& l) { return l.setpoints_dropped == 1; });
  const std::int64_t seen_ns = platform::now_ns();
  ASSERT_EQ(s.setpoints_dropped, 1U);
  EXPECT_GE(seen_ns - published_ns, kMaxAgeNs);
  EXPECT_GE(s.counters.no_ack, 2U) << "resent while young enough";
  vehicle_back();
  worker->publish_setpoint(crtp::encode_legacy_setpoint({.thrust = 2}), platform::now_ns());
  s = stop_when(*worker, [](const LinkStatus& l) { return l.setpoints_sent == 1; });
  EXPECT_EQ(s.setpoints_sent, 1U);
  EXPECT_EQ(s.setpoints_dropped, 1U);
  EXPECT_EQ(s.setpoints_superseded, 0U);
  EXPECT_EQ(accepted(fake_), (Accepted{{'S', 2}}));
}

// The lost-link failsafe's clock: alive_ns follows the acks, stands still while the vehicle
// hears nothing (the controller lands after link_lost_ms of that), and moves again once it is
// back.
TEST_F(RadioWorkerTest, AliveFollowsTheAcksAndStandsStillWhileNothingGetsThrough) {
  auto worker = start({});
  ASSERT_TRUE(worker);
  LinkStatus s = wait_for(*worker, [](const LinkStatus& l) { return l.alive_ns != 0; });
  ASSERT_NE(s.alive_ns, 0) << "null polls acked";
  vehicle_away();
  const std::uint64_t no_ack = s.counters.no_ack;
  s = wait_for(*worker, [no_ack](const LinkStatus& l) { return l.counters.no_ack >= no_ack + 3; });
  ASSERT_GE(s.counters.no_ack, no_ack + 3);
  const std::int64_t last_alive = s.alive_ns;
  // Three more failures: none of them moves it.
  const std::uint64_t failed = s.counters.no_ack;
  s = wait_for(*worker, [failed](const LinkStatus& l) { return l.counters.no_ack >= failed + 3; });
  EXPECT_EQ(s.alive_ns, last_alive);
  EXPECT_GT(s.t_ns, s.alive_ns);
  vehicle_back();
  s = stop_when(*worker, [last_alive](const LinkStatus& l) { return l.alive_ns > last_alive; });
  EXPECT_GT(s.alive_ns, last_alive);
}

// The URI's autoping (crazyflie-link-cpp's key): on by default, an idle worker polls the downlink
// with null packets; `autoping=0` sends nothing while there is nothing to send, and a publish
// still goes out at once.
TEST_F(RadioWorkerTest, AutopingOffSendsNothingWhileIdle) {
  auto polling = start({});
  ASSERT_TRUE(polling);
  const std::uint64_t sent0 = polling->status().counters.sent;
  const LinkStatus polled =
      stop_when(*polling, [sent0](const LinkStatus& l) { return l.counters.sent > sent0 + 3; });
  EXPECT_GT(polled.counters.sent, sent0 + 3) << "null polls while idle";

  auto quiet = start({}, "radio://0/80/2M/E7E7E7E7E7?autoping=0");
  ASSERT_TRUE(quiet);
  const std::uint64_t sent1 = quiet->status().counters.sent;
  // Fifty poll periods of nothing to send.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(quiet->status().counters.sent, sent1) << "no null packet with autoping=0";
  quiet->publish_pose(pose(1.0F), platform::now_ns());
  const LinkStatus s = stop_when(*quiet, [](const LinkStatus& l) { return l.poses_sent == 1; });
  EXPECT_EQ(s.poses_sent, 1U);
  EXPECT_EQ(s.counters.sent, sent1 + 1) << "the pose, and nothing else";
}
