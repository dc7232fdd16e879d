#include "daemon/common/stop_signals.hpp"

#include <ctime>

#include <pthread.h>

namespace fbpf::common {

namespace {

// How long the waiter sleeps in sigtimedwait() before it looks whether it should end.
constexpr long kWaitSliceNs = 50'000'000;

sigset_t stop_set() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

}  // namespace

StopSignals::StopSignals() {
  const sigset_t set = stop_set();
  pthread_sigmask(SIG_BLOCK, &set, &previous_mask_);
  // An ignored signal is discarded even while blocked (a shell starts background jobs with
  // SIGINT ignored): the default disposition lets sigtimedwait() take it. Blocked, the default
  // action never runs.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigaction(SIGINT, &default_action, &previous_int_);
  sigaction(SIGTERM, &default_action, &previous_term_);
  waiter_ = std::jthread([this, set](const std::stop_token& own) {
    while (!own.stop_requested()) {
      const timespec slice{0, kWaitSliceNs};
      const int got = sigtimedwait(&set, nullptr, &slice);
      if (got > 0 && !source_.stop_requested()) {
        signal_.store(got, std::memory_order_release);
        source_.request_stop();
      } else if (got > 0) {
        urgent_.request_stop();
        return;
      }
    }
  });
}

StopSignals::~StopSignals() {
  waiter_.request_stop();
  waiter_.join();
  // A second Ctrl-C still pending would kill the process once unblocked: take it here.
  const sigset_t set = stop_set();
  const timespec now{0, 0};
  while (sigtimedwait(&set, nullptr, &now) > 0) {
  }
  sigaction(SIGINT, &previous_int_, nullptr);
  sigaction(SIGTERM, &previous_term_, nullptr);
  pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
}

}  // namespace fbpf::common
