// Starting RT threads and locking memory, with a clear fallback when the process lacks the
// privileges (docs/realtime.md §3): developers and CI run unprivileged, so nothing here aborts;
// every outcome is reported, with the reason, for the log and the status command.
//
// - RtThread::start() creates a named thread with a fixed stack, and from inside it asks for
//   SCHED_FIFO at the given priority and for the CPU affinity, then pre-faults its stack. When
//   the kernel refuses SCHED_FIFO the thread runs at normal priority and the report says why:
//   RLIMIT_RTPRIO below the priority without CAP_SYS_NICE, or plain EPERM (e.g. a cgroup without
//   an RT budget). start() returns once the thread has applied its settings.
// - lock_memory() calls mlockall(MCL_CURRENT | MCL_FUTURE) only when that is safe: with
//   CAP_IPC_LOCK or an unlimited RLIMIT_MEMLOCK. Under a finite limit mlockall may succeed and
//   then make later allocations and thread stacks fail (checked, §3), so it is skipped and
//   reported instead.
//
// Thread context: start-up code on a normal thread (these calls allocate and make system calls);
// the body then runs on the new thread. stop and join from the thread that owns the RtThread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>

#include "core/common/expected.hpp"

namespace fbpf::drivers::platform {

// Whether the process has a capability in its effective set (CAP_SYS_NICE, CAP_IPC_LOCK, ...).
[[nodiscard]] bool has_capability(int capability) noexcept;

// ----------------------------------------------------------------------------------------------
// Scheduling

enum class SchedOutcome : std::uint8_t {
  kNotRequested,      // priority 0: SCHED_OTHER was asked for
  kRealtime,          // SCHED_FIFO at the requested priority
  kRlimitRtprio,      // EPERM; RLIMIT_RTPRIO < priority and no CAP_SYS_NICE: runs SCHED_OTHER
  kPermissionDenied,  // EPERM although the limit allows it (cgroup RT budget...): SCHED_OTHER
  kFailed,            // another error (EINVAL for a bad priority): runs SCHED_OTHER
};

struct ThreadOptions {
  std::string name;       // thread name as ps/top show it; cut to 15 characters
  int fifo_priority = 0;  // 1..99 asks for SCHED_FIFO; 0 means SCHED_OTHER
  int cpu = -1;           // pin to this CPU; -1 leaves the affinity alone
  std::size_t stack_bytes = 512 * 1024;
  std::size_t prefault_stack_bytes = 256 * 1024;  // touched at start; capped below stack_bytes
};

struct ThreadReport {
  std::string name;
  SchedOutcome sched = SchedOutcome::kNotRequested;
  int requested_priority = 0;
  int policy = 0;    // the policy the thread runs with (SCHED_OTHER = 0, SCHED_FIFO = 1)
  int priority = 0;  // and its priority
  int sched_errno = 0;
  std::uint64_t rlimit_rtprio = 0;  // the soft RLIMIT_RTPRIO when SCHED_FIFO was refused
  bool has_cap_sys_nice = false;
  int requested_cpu = -1;
  bool pinned = false;
  int affinity_errno = 0;
  std::size_t prefaulted_stack_bytes = 0;

  [[nodiscard]] bool realtime() const { return sched == SchedOutcome::kRealtime; }
  // One line for logs and status: "control: SCHED_FIFO 80, cpu 1, 256 KiB stack pre-faulted" or
  // "control: SCHED_OTHER (wanted FIFO 80: EPERM, RLIMIT_RTPRIO 0 < 80, no CAP_SYS_NICE), ...".
  [[nodiscard]] std::string describe() const;
};

// Start-up: logs describe() once, at info when the thread got what it asked for, at warn when
// it fell back (SCHED_OTHER instead of FIFO, or not pinned). For the tools and the daemon that
// start RT threads.
void log_thread_report(const ThreadReport& report);

// The reason SCHED_FIFO was refused, from the errno and the limits (pure; used by start()).
[[nodiscard]] SchedOutcome classify_sched_error(int error, int priority,
                                                std::uint64_t rlimit_rtprio,
                                                bool has_cap_sys_nice) noexcept;

class RtThread {
 public:
  using Body = std::function<void(std::stop_token)>;

  // Starts the thread; the error says why pthread_create failed (it does not fail for lack of
  // privileges: see the report). Allocates.
  static Expected<RtThread> start(ThreadOptions options, Body body);

  RtThread(RtThread&&) noexcept;
  RtThread& operator=(RtThread&&) noexcept;
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;
  // Requests stop and joins.
  ~RtThread();

  // What the thread obtained; valid from start() on.
  [[nodiscard]] const ThreadReport& report() const;
  // The body's stop_token becomes stop_requested(); the body is expected to notice and return.
  void request_stop();
  void join();
  // request_stop() and join().
  void stop();
  [[nodiscard]] bool joinable() const;

 private:
  struct State;
  explicit RtThread(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// ----------------------------------------------------------------------------------------------
// Memory locking

enum class MemoryLockOutcome : std::uint8_t {
  kLocked,        // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  kSkippedLimit,  // finite RLIMIT_MEMLOCK and no CAP_IPC_LOCK: not locked, see above
  kFailed,        // mlockall itself failed (errno in the report)
};

struct MemoryLockReport {
  MemoryLockOutcome outcome = MemoryLockOutcome::kSkippedLimit;
  bool has_cap_ipc_lock = false;
  std::uint64_t rlimit_memlock_bytes = 0;  // soft limit; UINT64_MAX for unlimited
  int lock_errno = 0;
  bool malloc_tuned = false;  // trimming and mmap off, so freed memory is not re-faulted

  [[nodiscard]] bool locked() const { return outcome == MemoryLockOutcome::kLocked; }
  [[nodiscard]] std::string describe() const;
};

// Whether mlockall is safe to call (pure; used by lock_memory()).
[[nodiscard]] bool memory_lock_is_safe(bool has_cap_ipc_lock,
                                       std::uint64_t rlimit_memlock_bytes) noexcept;

// Process-wide: locks current and future pages when safe (see above) and then tunes malloc.
// Call once at start-up, before the RT threads start.
MemoryLockReport lock_memory();

}  // namespace fbpf::drivers::platform
