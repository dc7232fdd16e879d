// Ctrl-C for the executables: SIGINT and SIGTERM become a std::stop_token that loops check (and
// that RtThread bodies and driver loops take), instead of a handler writing a global flag.
// Construction blocks both signals in the calling thread, so threads it starts afterwards inherit
// the block; one waiting thread of this object takes them with sigtimedwait() and requests stop.
// While a StopSignals lives, SIGINT and SIGTERM (even ones the parent ignored) no longer end the
// process but request stop: create it before starting other threads, and let its owner (the
// command's run function) return.
// Thread context: construct and destroy on one thread (the main thread); token() from any.
#pragma once

#include <atomic>
#include <csignal>
#include <stop_token>
#include <thread>

namespace fbpf::common {

class StopSignals {
 public:
  StopSignals();
  // Stops the waiting thread and restores the signal mask and dispositions it found.
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

  // Stop is requested at the first SIGINT or SIGTERM.
  [[nodiscard]] std::stop_token token() const noexcept { return source_.get_token(); }
  // Requested at the second one: a program that winds down gracefully on the first (fbpfd
  // lands) stops at once on this one.
  [[nodiscard]] std::stop_token urgent_token() const noexcept { return urgent_.get_token(); }
  // Requests stop as a signal would (tests, and a daemon that ends on its own).
  void request_stop() noexcept { source_.request_stop(); }
  // The signal that requested stop, or 0.
  [[nodiscard]] int signal() const noexcept { return signal_.load(std::memory_order_acquire); }

 private:
  sigset_t previous_mask_{};
  struct sigaction previous_int_ {};
  struct sigaction previous_term_ {};
  std::stop_source source_;
  std::stop_source urgent_;
  std::atomic<int> signal_{0};
  std::jthread waiter_;  // last: started after everything it reads
};

}  // namespace fbpf::common
