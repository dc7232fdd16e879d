#include "drivers/radio/radio_worker.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <utility>

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "drivers/platform/clock.hpp"

namespace fbpf::drivers::radio {

RadioWorker::RadioWorker(std::unique_ptr<Link> link, WorkerOptions options)
    : link_(std::move(link)),
      options_(std::move(options)),
      uplink_(options_.uplink_capacity),
      downlink_(options_.downlink_capacity),
      wake_fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  local_.counters = link_->counters();
  status_.publish(local_);
}

RadioWorker::~RadioWorker() {
  stop();
  if (wake_fd_ >= 0) {
    close(wake_fd_);
  }
}

Expected<platform::ThreadReport> RadioWorker::start() {
  if (!thread_) {
    auto thread = platform::RtThread::start(options_.thread,
                                            [this](const std::stop_token& stop) { run(stop); });
    if (!thread) {
      return Unexpected(thread.error());
    }
    thread_.emplace(std::move(*thread));
  }
  return thread_->report();
}

void RadioWorker::stop() {
  if (thread_) {
    thread_->request_stop();
    wake();           // out of its idle wait at once
    thread_.reset();  // joins
  }
}

void RadioWorker::wake() noexcept {
  // acq_rel: the publish before it is visible to the radio thread's exchange that reads kNotified.
  if (wake_state_.exchange(kNotified, std::memory_order_acq_rel) == kWaiting && wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    // EAGAIN (the counter is saturated) still leaves the descriptor readable: nothing is lost.
    static_cast<void>(write(wake_fd_, &one, sizeof one));
  }
}

void RadioWorker::wait_for_work(std::int64_t timeout_ns) noexcept {
  if (wake_fd_ < 0) {
    platform::sleep_for_ns(timeout_ns);
    return;
  }
  if (wake_state_.exchange(kWaiting, std::memory_order_acq_rel) == kNotified) {
    // Published since this thread last looked (maybe after it did): look again, do not wait.
    wake_state_.store(kBusy, std::memory_order_relaxed);
    return;
  }
  std::array<pollfd, 2> fds{{{wake_fd_, POLLIN, 0}, {link_->readable_fd(), POLLIN, 0}}};
  const nfds_t count = fds[1].fd >= 0 ? 2 : 1;
  // poll(2) counts milliseconds; rounding up keeps a wait from spinning.
  const auto timeout_ms = static_cast<int>(
      (std::max<std::int64_t>(timeout_ns, 0) + core::kNsPerMs - 1) / core::kNsPerMs);
  const bool woken = poll(fds.data(), count, timeout_ms) > 0 && (fds[0].revents & POLLIN) != 0;
  // An exchange, not a store: a publish that came after the poll returned is acquired here, so
  // the next turn sees it.
  wake_state_.exchange(kBusy, std::memory_order_acq_rel);
  if (woken) {
    std::uint64_t wakes = 0;
    static_cast<void>(read(wake_fd_, &wakes, sizeof wakes));
  }
}

void RadioWorker::publish_setpoint(const crtp::Packet& packet, std::int64_t t_ns,
                                   const SetpointOrigin& origin) {
  setpoint_.publish({packet, t_ns, origin});
  wake();
}

void RadioWorker::publish_pose(const crtp::Packet& packet, std::int64_t t_ns) {
  pose_.publish({packet, t_ns});
  wake();
}

bool RadioWorker::enqueue(const crtp::Packet& packet) {
  if (uplink_.try_push(packet)) {
    wake();
    return true;
  }
  enqueue_rejected_.add();
  return false;
}

bool RadioWorker::pop_downlink(crtp::Packet& out) {
  return downlink_.try_pop(out);
}

LinkStatus RadioWorker::status() const {
  LinkStatus out;
  status_.read(out);  // leaves `out` default (not running) if the writer stayed busy
  return out;
}

void RadioWorker::send(const TimedPacket& packet, Kind kind, std::int64_t now_ns) {
  const Exchange e = link_->exchange(packet.packet, now_ns);
  if (kind == Kind::kSetpoint && options_.profile != nullptr) {
    note_setpoint(packet, now_ns, e.error == LinkError::kNone);
  }
  last_send_ns_ = now_ns;
  local_.last_error = e.error;
  const bool counted = kind != Kind::kQueued || !packet.packet.is_null();
  if (e.error == LinkError::kNone || e.has_downlink) {
    local_.alive_ns = now_ns;
  }
  if (e.error == LinkError::kNone) {
    retry_pending_ = false;
    resends_ = 0;
    if (counted) {
      ++(kind == Kind::kSetpoint ? local_.setpoints_sent
         : kind == Kind::kPose   ? local_.poses_sent
                                 : local_.packets_sent);
    }
  } else if (counted) {
    // Resend the same packet next turn (null polls are not worth resending).
    if (retry_pending_) {
      ++resends_;
    }
    retry_ = packet;
    retry_pending_ = true;
    retry_kind_ = kind;
    if (resends_ >= options_.max_resends) {
      retry_pending_ = false;
      resends_ = 0;
      ++(kind == Kind::kSetpoint ? local_.setpoints_dropped
         : kind == Kind::kPose   ? local_.poses_dropped
                                 : local_.packets_dropped);
    }
  }
  if (e.has_downlink && !downlink_.try_push(e.downlink)) {
    ++local_.downlink_overflow;
  }
  if (e.error == LinkError::kDisconnected) {
    platform::sleep_for_ns(options_.idle_wait_ns);  // the link reopens on its own schedule
  }
}

void RadioWorker::expire_retry(bool newer_setpoint, bool newer_pose, std::int64_t now_ns) {
  if (!retry_pending_) {
    return;
  }
  std::uint64_t* given_up = nullptr;
  if (retry_kind_ == Kind::kSetpoint && newer_setpoint) {
    given_up = &local_.setpoints_superseded;
  } else if (retry_kind_ == Kind::kSetpoint &&
             now_ns - retry_.t_ns > options_.max_setpoint_age_ns) {
    given_up = &local_.setpoints_dropped;
  } else if (retry_kind_ == Kind::kPose && newer_pose) {
    given_up = &local_.poses_superseded;
  }
  if (given_up != nullptr) {
    ++*given_up;
    retry_pending_ = false;
    resends_ = 0;
  }
}

void RadioWorker::note_setpoint(const TimedPacket& packet, std::int64_t start_ns, bool sent) {
  RadioProfile& p = *options_.profile;
  const std::int64_t done_ns = platform::now_ns();
  p.exchange.record(done_ns - start_ns);
  if (!sent) {
    return;
  }
  p.publish_to_sent.record(done_ns - packet.t_ns);
  if (packet.origin.frame_ns != 0) {
    p.frame_to_sent.record(done_ns - packet.origin.frame_ns);
  }
  if (packet.origin.mocap_ns != 0) {
    p.mocap_to_sent.record(done_ns - packet.origin.mocap_ns);
  }
  if (p.trace != nullptr) {
    p.trace->slice("setpoint sent", start_ns, done_ns);
    if (packet.origin.frame_flow != 0) {
      p.trace->flow_end("frame", packet.origin.frame_flow, done_ns);
    }
  }
}

void RadioWorker::send_latest(const TimedPacket& latest, Kind kind) {
  const std::int64_t send_ns = platform::now_ns();
  const std::int64_t age_ns = send_ns - latest.t_ns;
  if (kind == Kind::kSetpoint) {
    local_.setpoint_age_ns = age_ns;
    setpoint_age_.record(age_ns);
    if (age_ns > options_.max_setpoint_age_ns) {
      ++local_.setpoints_dropped;  // the radio thread was held up (a reopen): too late to send
      return;
    }
  } else {
    local_.pose_age_ns = age_ns;
  }
  send(latest, kind, send_ns);
}

void RadioWorker::run(const std::stop_token& stop) {
  core::rt::LatestReader<TimedPacket> setpoints(setpoint_);
  core::rt::LatestReader<TimedPacket> poses(pose_);
  const auto take = [](core::rt::LatestReader<TimedPacket>& reader, TimedPacket& out) {
    return reader.updated() && reader.read(out).status == core::rt::ReadStatus::kFresh;
  };
  local_.running = true;
  while (!stop.stop_requested()) {
    const std::int64_t now_ns = platform::now_ns();
    expire_retry(setpoints.updated(), poses.updated(), now_ns);
    // A fresh setpoint, then a fresh pose, go before queued packets: there is at most one of
    // each per publish, so the queue gets the rest of the link, and a backlog of queued packets
    // (a link slower than the traffic) can never starve the setpoint stream the Crazyflie's
    // watchdog depends on, nor the pose stream its estimator depends on.
    TimedPacket latest;
    crtp::Packet packet;
    if (retry_pending_) {
      send(retry_, retry_kind_, now_ns);
    } else if (take(setpoints, latest)) {
      send_latest(latest, Kind::kSetpoint);
    } else if (take(poses, latest)) {
      send_latest(latest, Kind::kPose);
    } else if (uplink_.try_pop(packet)) {
      send({packet, now_ns}, Kind::kQueued, now_ns);
    } else if (link_->polls_when_idle() && now_ns - last_send_ns_ >= options_.poll_period_ns) {
      send({crtp::null_packet(), now_ns}, Kind::kQueued, now_ns);
    } else if (crtp::Packet down; !link_->needs_polling() && link_->receive(down, 0)) {
      local_.alive_ns = now_ns;
      if (!downlink_.try_push(down)) {
        ++local_.downlink_overflow;
      }
    } else {
      // Idle: until a publish, a downlink datagram, the next null packet or idle_wait_ns.
      const std::int64_t until_poll_ns = link_->polls_when_idle()
                                             ? last_send_ns_ + options_.poll_period_ns - now_ns
                                             : options_.idle_wait_ns;
      wait_for_work(std::min(options_.idle_wait_ns, until_poll_ns));
    }
    local_.counters = link_->counters();
    local_.setpoints_overwritten = setpoints.missed_total();
    local_.poses_overwritten = poses.missed_total();
    local_.enqueue_rejected = enqueue_rejected_.load();
    local_.t_ns = now_ns;
    status_.publish(local_);
  }
  local_.running = false;
  status_.publish(local_);
}

platform::DeviceStatus device_status(const LinkStatus& status, std::string_view uri) noexcept {
  using platform::DeviceState;
  const LinkCounters& c = status.counters;
  platform::DeviceStatus out;
  out.kind = platform::DeviceKind::kRadio;
  out.set_uri(uri);
  out.t_ns = status.t_ns;
  if (c.connected) {
    out.state = c.acked > 0 ? DeviceState::kStreaming : DeviceState::kOpen;
  } else {
    out.state = c.disconnects > 0 ? DeviceState::kLost : DeviceState::kWaiting;
  }
  if (status.last_error != LinkError::kNone) {
    out.set_error(static_cast<int>(status.last_error), to_string(status.last_error));
  }
  out.counters.items = c.acked;
  out.counters.errors = c.no_ack + c.io_errors + c.bad_responses;
  out.counters.drops = status.setpoints_dropped + status.poses_dropped + status.packets_dropped +
                       status.downlink_overflow;
  out.counters.timeouts = c.timeouts;
  out.counters.reopens = c.reopens;
  return out;
}

}  // namespace fbpf::drivers::radio
