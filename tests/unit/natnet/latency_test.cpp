// Latency from the stamps, and Cristian's clock mapping from echo exchanges.
#include "core/proto/natnet/latency.hpp"

#include <limits>

#include <gtest/gtest.h>

namespace fbpf::core::proto::natnet {
namespace {

TEST(NatNetLatency, TicksToNsIsExact) {
  EXPECT_EQ(ticks_to_ns(3312787, 3312787), 1'000'000'000);
  // floor(1416497730518 · 1e9 / 3312787), exact in integers (the product overflows int64).
  EXPECT_EQ(ticks_to_ns(1416497730518ULL, 3312787), 427584909780797LL);
  EXPECT_EQ(ticks_to_ns(15, 10), 1'500'000'000);
  EXPECT_EQ(ticks_to_ns(123, 0), 0);
}

// issue 18: hostile stamps and frequencies neither wrap nor overflow (UBSan: no signed
// overflow in the clock mapping either).
TEST(NatNetLatency, TicksToNsSaturatesAndIsExactAtAnyFrequency) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  EXPECT_EQ(ticks_to_ns(std::numeric_limits<std::uint64_t>::max(), 1), kMax);
  EXPECT_EQ(ticks_to_ns(std::numeric_limits<std::uint64_t>::max(), 1000), kMax);
  // A frequency above 1.8e10 Hz: rest x 1e9 no longer fits in 64 bits.
  EXPECT_EQ(ticks_to_ns(99'999'999'999ULL, 100'000'000'000ULL), 999'999'999);
  EXPECT_EQ(ticks_to_ns(std::numeric_limits<std::uint64_t>::max(),
                        std::numeric_limits<std::uint64_t>::max()),
            1'000'000'000);
  ClockSync sync(1);
  ASSERT_TRUE(sync.add_exchange(2'000'000'000, 2'000'000'002, 1));  // offset +1 s
  EXPECT_EQ(sync.to_client_ns(std::numeric_limits<std::uint64_t>::max()), kMax);
  ClockSync late(1);
  ASSERT_TRUE(late.add_exchange(0, 2, std::numeric_limits<std::uint64_t>::max()));
  EXPECT_EQ(late.offset_ns(), 1 - kMax);
}

TEST(NatNetLatency, SystemAndSoftwareFromStamps) {
  FrameOfData f;
  f.has_high_res_stamps = true;
  f.mid_exposure_ticks = 1416497730518;
  f.data_received_ticks = 1416497745808;
  f.transmit_ticks = 1416497748722;
  const FrameLatency l = frame_latency(f, 3312787);
  ASSERT_TRUE(l.system_valid);
  ASSERT_TRUE(l.software_valid);
  EXPECT_NEAR(l.system_s, 18204.0 / 3312787.0, 1e-12);
  EXPECT_NEAR(l.software_s, 2914.0 / 3312787.0, 1e-12);
  // No mid-exposure stamp (USB cameras): no system latency.
  f.mid_exposure_ticks = 0;
  EXPECT_FALSE(frame_latency(f, 3312787).system_valid);
  EXPECT_TRUE(frame_latency(f, 3312787).software_valid);
  // Unknown clock frequency: nothing.
  EXPECT_FALSE(frame_latency(f, 0).software_valid);
  // Pre-3.0 frames carry no stamps.
  f.has_high_res_stamps = false;
  EXPECT_FALSE(frame_latency(f, 3312787).software_valid);
}

TEST(NatNetClockSync, MidpointOfTheSmallestRoundTrip) {
  // Server clock at 10 MHz; the server's tick 0 is client time 5 s.
  constexpr std::int64_t kOffsetNs = 5'000'000'000;
  ClockSync sync(10'000'000);
  EXPECT_FALSE(sync.synchronized());
  // Asymmetric exchanges: the server reads its clock 1 ms after the client sends; round trips
  // vary. The midpoint estimate is off by (rtt/2 − 1 ms), smallest for the smallest rtt.
  const std::int64_t rtts_ns[] = {9'000'000, 2'500'000, 30'000'000, 2'000'000, 7'000'000};
  std::int64_t t_ns = 10'000'000'000;
  for (const std::int64_t rtt : rtts_ns) {
    const std::int64_t server_read_ns = t_ns + 1'000'000 - kOffsetNs;
    const auto ticks = static_cast<std::uint64_t>(server_read_ns / 100);
    ASSERT_TRUE(sync.add_exchange(t_ns, t_ns + rtt, ticks));
    t_ns += 250'000'000;
  }
  ASSERT_TRUE(sync.synchronized());
  EXPECT_EQ(sync.best_round_trip_ns(), 2'000'000);
  // Best sample: the midpoint is 1 ms after send, exactly when the server read its clock.
  EXPECT_EQ(sync.offset_ns(), kOffsetNs);
  EXPECT_EQ(sync.to_client_ns(10'000'000), kOffsetNs + 1'000'000'000);
  // A negative round trip is refused.
  EXPECT_FALSE(sync.add_exchange(100, 50, 0));
}

TEST(NatNetClockSync, OldSamplesAgeOut) {
  ClockSync sync(1'000'000'000);
  ASSERT_TRUE(sync.add_exchange(0, 10, 1'000));  // rtt 10 ns, offset −995
  for (std::size_t i = 0; i < ClockSync::kWindow; ++i) {
    ASSERT_TRUE(sync.add_exchange(1'000, 1'100, 0));  // rtt 100, offset 1050
  }
  EXPECT_EQ(sync.best_round_trip_ns(), 100);
  EXPECT_EQ(sync.offset_ns(), 1'050);
  sync.set_frequency(10);
  EXPECT_FALSE(sync.synchronized());
  ClockSync unknown;
  EXPECT_FALSE(unknown.add_exchange(0, 1, 1));
}

}  // namespace
}  // namespace fbpf::core::proto::natnet
