#include "tests/drivers/radio/radio_traffic.hpp"

#include <algorithm>
#include <cmath>

#include "core/common/units.hpp"
#include "core/proto/crtp/commander.hpp"
#include "core/proto/crtp/localization.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::tests {

namespace {

namespace platform = drivers::platform;
namespace radio = drivers::radio;

using core::kNsPerS;
constexpr std::int64_t kDrainPollNs = core::kNsPerMs;

crtp::Packet setpoint(int sequence) {
  return crtp::encode_legacy_setpoint({.thrust = static_cast<std::uint16_t>(sequence)});
}

crtp::Packet pose(int sequence) {
  return crtp::encode_external_pose(
      {{static_cast<float>(sequence), 0.5F, 1.0F}, {0.0F, 0.0F, 0.0F, 1.0F}});
}

// Every setpoint and every pose the caller published is sent, overwritten, superseded or dropped.
bool accounted(const radio::LinkStatus& now, const radio::LinkStatus& start,
               const TrafficResult& r) {
  const std::uint64_t setpoints = (now.setpoints_sent - start.setpoints_sent) +
                                  (now.setpoints_overwritten - start.setpoints_overwritten) +
                                  (now.setpoints_superseded - start.setpoints_superseded) +
                                  (now.setpoints_dropped - start.setpoints_dropped);
  const std::uint64_t poses =
      (now.poses_sent - start.poses_sent) + (now.poses_overwritten - start.poses_overwritten) +
      (now.poses_superseded - start.poses_superseded) + (now.poses_dropped - start.poses_dropped);
  return setpoints == static_cast<std::uint64_t>(r.setpoints_published) &&
         poses == static_cast<std::uint64_t>(r.poses_published);
}

// Fills the per-kind frame counts and the publish-to-bulk-OUT times from the air log.
void read_air(const std::vector<AirFrame>& air, std::size_t from,
              const std::vector<std::int64_t>& published_ns,
              const std::vector<std::int64_t>& pose_published_ns, TrafficResult& r) {
  std::vector<bool> setpoint_seen(published_ns.size(), false);
  std::vector<bool> pose_seen(pose_published_ns.size(), false);
  for (std::size_t i = from; i < air.size(); ++i) {
    const auto packet = crtp::packet_from_frame(air[i].bytes);
    if (!packet) {
      ++r.other_frames;
      continue;
    }
    if (packet->is_null()) {
      ++r.null_frames;
    } else if (const auto s = crtp::decode_legacy_setpoint(*packet)) {
      ++r.setpoint_frames;
      const std::size_t k = s->thrust;
      if (k >= 1 && k < setpoint_seen.size() + 1 && !setpoint_seen[k - 1]) {
        setpoint_seen[k - 1] = true;
        r.setpoint_out_ns.push_back(air[i].t_ns - published_ns[k - 1]);
      }
    } else if (const auto p = crtp::decode_external_pose(*packet)) {
      ++r.pose_frames;
      const auto k = static_cast<std::size_t>(std::lround(p->position.x_m));
      if (k >= 1 && k < pose_seen.size() + 1 && !pose_seen[k - 1]) {
        pose_seen[k - 1] = true;
        r.pose_out_ns.push_back(air[i].t_ns - pose_published_ns[k - 1]);
      }
    } else {
      ++r.other_frames;
    }
  }
}

}  // namespace

TrafficResult run_traffic(FakeCrazyradio& fake, radio::RadioWorker& worker,
                          const TrafficOptions& options) {
  TrafficResult r;
  const radio::LinkStatus start = worker.status();
  const std::size_t air_from = fake.air_log().size();
  const std::size_t accepted_from = fake.accepted().size();
  const FakeIoctlCounts ioctls_from = fake.ioctl_counts();

  const auto ticks = static_cast<std::size_t>(std::max(options.ticks, 0));
  std::vector<std::int64_t> published_ns(ticks);
  std::vector<std::int64_t> pose_published_ns(ticks);
  r.publish_ns.reserve(ticks);
  r.pose_publish_ns.reserve(ticks);
  std::int64_t next_ns = platform::now_ns();
  const std::int64_t first_ns = next_ns;
  for (std::size_t tick = 0; tick < ticks; ++tick) {
    const int sequence = static_cast<int>(tick) + 1;
    const crtp::Packet sp = setpoint(sequence);
    const std::int64_t t0_ns = platform::now_ns();
    worker.publish_setpoint(sp, t0_ns);
    const std::int64_t t1_ns = platform::now_ns();
    published_ns[tick] = t0_ns;
    r.publish_ns.push_back(t1_ns - t0_ns);
    ++r.setpoints_published;
    if (options.with_poses) {
      const crtp::Packet ps = pose(sequence);
      const std::int64_t t2_ns = platform::now_ns();
      worker.publish_pose(ps, t2_ns);
      pose_published_ns[tick] = t2_ns;
      r.pose_publish_ns.push_back(platform::now_ns() - t2_ns);
      ++r.poses_published;
    }
    if (tick + 1 < ticks) {
      next_ns += options.period_ns;
      platform::sleep_until_ns(next_ns);
    }
  }
  r.duration_s = static_cast<double>(next_ns - first_ns) / static_cast<double>(kNsPerS);

  for (int i = 0; i < options.drain_polls && !r.drained; ++i) {
    r.drained = accounted(worker.status(), start, r);
    if (!r.drained) {
      platform::sleep_until_ns(platform::now_ns() + kDrainPollNs);
    }
  }
  r.status = worker.status();
  r.acks = r.status.counters.acked - start.counters.acked;
  r.sent = r.status.counters.sent - start.counters.sent;
  const FakeIoctlCounts ioctls_to = fake.ioctl_counts();
  r.ioctls = {ioctls_to.total - ioctls_from.total, ioctls_to.submits - ioctls_from.submits,
              ioctls_to.reaps - ioctls_from.reaps, ioctls_to.empty_reaps - ioctls_from.empty_reaps};

  read_air(fake.air_log(), air_from, published_ns, pose_published_ns, r);
  const std::vector<crtp::Packet> accepted = fake.accepted();
  for (std::size_t i = accepted_from; i < accepted.size(); ++i) {
    if (const auto s = crtp::decode_legacy_setpoint(accepted[i])) {
      r.setpoints_accepted.push_back(s->thrust);
    } else if (const auto p = crtp::decode_external_pose(accepted[i])) {
      r.poses_accepted.push_back(static_cast<int>(std::lround(p->position.x_m)));
    }
  }
  return r;
}

std::int64_t percentile(std::vector<std::int64_t> values, double q) {
  if (values.empty()) {
    return 0;
  }
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const auto k =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size())));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k - 1),
                   values.end());
  return values[k - 1];
}

}  // namespace fbpf::tests
