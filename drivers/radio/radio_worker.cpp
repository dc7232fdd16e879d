#include "drivers/radio/radio_worker.hpp"

#include <time.h>

namespace fbpf::drivers::radio {

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

void sleep_for_ns(std::int64_t ns) {
  timespec t{static_cast<time_t>(ns / kNsPerS), static_cast<long>(ns % kNsPerS)};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &t, nullptr);
}

}  // namespace

std::int64_t monotonic_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return std::int64_t{t.tv_sec} * kNsPerS + t.tv_nsec;
}

RadioWorker::RadioWorker(std::unique_ptr<Link> link, WorkerOptions options)
    : link_(std::move(link)),
      options_(options),
      uplink_(options.uplink_capacity),
      downlink_(options.downlink_capacity) {
  local_.counters = link_->counters();
  status_.publish(local_);
}

RadioWorker::~RadioWorker() {
  stop();
}

void RadioWorker::start() {
  if (running_.exchange(true, std::memory_order_acq_rel)) {
    return;
  }
  thread_ = std::thread([this] { run(); });
}

void RadioWorker::stop() {
  // acq_rel: the radio thread's last stores happen before join() returns anyway; the flag only
  // has to become visible to its loop.
  running_.store(false, std::memory_order_release);
  if (thread_.joinable()) {
    thread_.join();
  }
}

void RadioWorker::publish_setpoint(const crtp::Packet& packet, std::int64_t t_ns) {
  setpoint_.publish({packet, t_ns});
}

bool RadioWorker::enqueue(const crtp::Packet& packet) {
  if (uplink_.try_push(packet)) {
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

void RadioWorker::send(const crtp::Packet& packet, bool is_setpoint, std::int64_t now_ns) {
  const Exchange e = link_->exchange(packet, now_ns);
  last_send_ns_ = now_ns;
  local_.last_error = e.error;
  if (e.error == LinkError::kNone) {
    retry_pending_ = false;
    resends_ = 0;
    if (is_setpoint) {
      ++local_.setpoints_sent;
    } else if (!packet.is_null()) {
      ++local_.packets_sent;
    }
  } else if (!packet.is_null()) {
    // Resend the same packet next turn (null polls are not worth resending).
    if (retry_pending_) {
      ++resends_;
    }
    retry_ = packet;
    retry_pending_ = true;
    retry_is_setpoint_ = is_setpoint;
    if (resends_ >= options_.max_resends) {
      retry_pending_ = false;
      resends_ = 0;
      ++(is_setpoint ? local_.setpoints_dropped : local_.packets_dropped);
    }
  }
  if (e.has_downlink && !downlink_.try_push(e.downlink)) {
    ++local_.downlink_overflow;
  }
  if (e.error == LinkError::kDisconnected) {
    sleep_for_ns(options_.idle_wait_ns);  // the link retries reopening on its own schedule
  }
}

void RadioWorker::run() {
  core::rt::LatestReader<TimedPacket> setpoints(setpoint_);
  local_.running = true;
  while (running_.load(std::memory_order_acquire)) {
    const std::int64_t now_ns = monotonic_ns();
    crtp::Packet packet;
    TimedPacket setpoint;
    if (retry_pending_ && retry_is_setpoint_ && setpoints.updated()) {
      retry_pending_ = false;  // a newer setpoint replaces the one that failed
      resends_ = 0;
      ++local_.setpoints_superseded;
    }
    // A fresh setpoint goes before queued packets: there is at most one per publish, so the
    // queue gets the rest of the link, and a backlog of queued packets (a link slower than the
    // traffic) can never starve the setpoint stream the Crazyflie's watchdog depends on.
    if (retry_pending_) {
      packet = retry_;
      send(packet, retry_is_setpoint_, now_ns);
    } else if (setpoints.updated() &&
               setpoints.read(setpoint).status == core::rt::ReadStatus::kFresh) {
      const std::int64_t send_ns = monotonic_ns();
      local_.setpoint_age_ns = send_ns - setpoint.t_ns;
      setpoint_age_.record(local_.setpoint_age_ns);
      send(setpoint.packet, true, send_ns);
    } else if (uplink_.try_pop(packet)) {
      send(packet, false, now_ns);
    } else if (link_->needs_polling() && now_ns - last_send_ns_ >= options_.poll_period_ns) {
      send(crtp::null_packet(), false, now_ns);
    } else if (!link_->needs_polling()) {
      crtp::Packet down;
      if (link_->receive(down, options_.idle_wait_ns) && !downlink_.try_push(down)) {
        ++local_.downlink_overflow;
      }
    } else {
      sleep_for_ns(options_.idle_wait_ns);
    }
    local_.counters = link_->counters();
    local_.setpoints_overwritten = setpoints.missed_total();
    local_.enqueue_rejected = enqueue_rejected_.load();
    local_.t_ns = now_ns;
    status_.publish(local_);
  }
  local_.running = false;
  status_.publish(local_);
}

}  // namespace fbpf::drivers::radio
