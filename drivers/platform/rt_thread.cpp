#include "drivers/platform/rt_thread.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

#include <linux/capability.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace fbpf::drivers::platform {
namespace {

constexpr std::size_t kThreadNameMax = 15;  // pthread_setname_np's limit without the NUL
constexpr std::size_t kKiB = 1024;
constexpr std::size_t kStackMarginBytes = 64 * kKiB;  // left untouched below the pre-fault

std::uint64_t soft_limit(int resource) {
  rlimit limit{};
  if (getrlimit(resource, &limit) != 0) {
    return 0;
  }
  return limit.rlim_cur == RLIM_INFINITY ? std::numeric_limits<std::uint64_t>::max()
                                         : static_cast<std::uint64_t>(limit.rlim_cur);
}

std::string limit_text(std::uint64_t value) {
  return value == std::numeric_limits<std::uint64_t>::max() ? "unlimited" : std::to_string(value);
}

// Touches `bytes` of this thread's stack, one write per page, so that the RT body does not take
// page faults when its stack grows. noinline: the alloca must live in its own frame.
[[gnu::noinline]] std::size_t prefault_stack(std::size_t bytes) {
  if (bytes == 0) {
    return 0;
  }
  const auto page_bytes = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  auto* stack = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t offset = 0; offset < bytes; offset += page_bytes) {
    stack[offset] = 0;
  }
  stack[bytes - 1] = 0;
  return bytes;
}

// Bytes of this thread's stack below the caller's frame, as pthread_getattr_np reports the
// stack. The thread's static TLS sits at the top of the same mapping, so with a large TLS (the
// sanitizers keep their per-thread state there) much less than stack_bytes is left.
std::size_t stack_room_below_here() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) {
    return 0;
  }
  void* low = nullptr;
  std::size_t size = 0;
  const int error = pthread_attr_getstack(&attr, &low, &size);
  pthread_attr_destroy(&attr);
  const auto here = reinterpret_cast<std::uintptr_t>(__builtin_frame_address(0));
  const auto bottom = reinterpret_cast<std::uintptr_t>(low);
  return error == 0 && here > bottom ? here - bottom : 0;
}

const char* sched_outcome_text(SchedOutcome outcome) {
  switch (outcome) {
    case SchedOutcome::kNotRequested:
      return "not requested";
    case SchedOutcome::kRealtime:
      return "granted";
    case SchedOutcome::kRlimitRtprio:
      return "RLIMIT_RTPRIO";
    case SchedOutcome::kPermissionDenied:
      return "EPERM";
    case SchedOutcome::kFailed:
      return "failed";
  }
  return "?";
}

}  // namespace

bool has_capability(int capability) noexcept {
  __user_cap_header_struct header{};
  header.version = _LINUX_CAPABILITY_VERSION_3;
  header.pid = 0;
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &header, data) != 0 || capability < 0 || capability >= 64) {
    return false;
  }
  const auto word = static_cast<std::size_t>(capability / 32);
  return ((data[word].effective >> (capability % 32)) & 1U) != 0;
}

SchedOutcome classify_sched_error(int error, int priority, std::uint64_t rlimit_rtprio,
                                  bool has_cap_sys_nice) noexcept {
  if (error == 0) {
    return SchedOutcome::kRealtime;
  }
  if (error != EPERM) {
    return SchedOutcome::kFailed;
  }
  // sched(7): without CAP_SYS_NICE an unprivileged thread may use SCHED_FIFO up to RLIMIT_RTPRIO.
  if (!has_cap_sys_nice && rlimit_rtprio < static_cast<std::uint64_t>(priority)) {
    return SchedOutcome::kRlimitRtprio;
  }
  return SchedOutcome::kPermissionDenied;
}

std::string ThreadReport::describe() const {
  std::string text = name + ": ";
  if (policy == SCHED_FIFO) {
    text += "SCHED_FIFO " + std::to_string(priority);
  } else {
    text += "SCHED_OTHER";
  }
  if (sched != SchedOutcome::kNotRequested && sched != SchedOutcome::kRealtime) {
    text += " (wanted FIFO " + std::to_string(requested_priority) + ": " +
            sched_outcome_text(sched) + ", " + std::strerror(sched_errno) + "; RLIMIT_RTPRIO " +
            limit_text(rlimit_rtprio) +
            (has_cap_sys_nice ? ", CAP_SYS_NICE" : ", no CAP_SYS_NICE") + ")";
  }
  if (requested_cpu >= 0) {
    text += pinned ? ", cpu " + std::to_string(requested_cpu)
                   : ", not pinned to cpu " + std::to_string(requested_cpu) + " (" +
                         std::strerror(affinity_errno) + ")";
  }
  text += ", " + std::to_string(prefaulted_stack_bytes / kKiB) + " KiB stack pre-faulted";
  return text;
}

void log_thread_report(const ThreadReport& report) {
  const bool fell_back = (report.sched != SchedOutcome::kNotRequested && !report.realtime()) ||
                         (report.requested_cpu >= 0 && !report.pinned);
  spdlog::log(fell_back ? spdlog::level::warn : spdlog::level::info, "thread {}",
              report.describe());
}

struct RtThread::State {
  ThreadOptions options;
  Body body;
  std::stop_source stop;
  ThreadReport report;
  std::atomic<bool> ready{false};
  pthread_t handle{};
  bool joinable = false;

  static void* main(void* arg) {
    auto* self = static_cast<State*>(arg);
    self->apply_settings();
    // Release: the report written by apply_settings() is visible to start()'s acquire.
    self->ready.store(true, std::memory_order_release);
    self->ready.notify_all();
    self->body(self->stop.get_token());
    return nullptr;
  }

  void apply_settings() {
    ThreadReport& r = report;
    r.name = options.name;
    const std::string short_name = options.name.substr(0, kThreadNameMax);
    pthread_setname_np(pthread_self(), short_name.c_str());

    r.requested_cpu = options.cpu;
    if (options.cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      if (options.cpu < CPU_SETSIZE) {
        CPU_SET(static_cast<std::size_t>(options.cpu), &set);
        r.affinity_errno = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      } else {
        r.affinity_errno = EINVAL;
      }
      r.pinned = r.affinity_errno == 0;
    }

    r.requested_priority = options.fifo_priority;
    if (options.fifo_priority > 0) {
      sched_param param{};
      param.sched_priority = options.fifo_priority;
      r.sched_errno = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
      if (r.sched_errno != 0) {
        r.rlimit_rtprio = soft_limit(RLIMIT_RTPRIO);
        r.has_cap_sys_nice = has_capability(CAP_SYS_NICE);
      }
      r.sched = classify_sched_error(r.sched_errno, options.fifo_priority, r.rlimit_rtprio,
                                     r.has_cap_sys_nice);
    } else {
      // A new thread inherits its creator's policy: one started from an RT thread would
      // otherwise run SCHED_FIFO unasked. Lowering to SCHED_OTHER needs no privilege.
      sched_param param{};
      pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
    }
    sched_param actual{};
    pthread_getschedparam(pthread_self(), &r.policy, &actual);
    r.priority = actual.sched_priority;

    // Never more than the stack has left below this frame, less a margin for the calls here.
    const std::size_t room = stack_room_below_here();
    const std::size_t fits = room > kStackMarginBytes ? room - kStackMarginBytes : 0;
    r.prefaulted_stack_bytes =
        prefault_stack(std::min({options.prefault_stack_bytes, options.stack_bytes / 2, fits}));
  }
};

Expected<RtThread> RtThread::start(ThreadOptions options, Body body) {
  auto state = std::make_unique<State>();
  state->options = std::move(options);
  state->body = std::move(body);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  const std::size_t stack_bytes =
      std::max(state->options.stack_bytes, static_cast<std::size_t>(PTHREAD_STACK_MIN));
  state->options.stack_bytes = stack_bytes;
  int error = pthread_attr_setstacksize(&attr, stack_bytes);
  if (error == 0) {
    error = pthread_create(&state->handle, &attr, &State::main, state.get());
  }
  pthread_attr_destroy(&attr);
  if (error != 0) {
    return make_error("cannot start thread '" + state->options.name + "': " + std::strerror(error),
                      "stack_bytes");
  }
  state->joinable = true;
  // Acquire pairs with the thread's release: the report is complete.
  state->ready.wait(false, std::memory_order_acquire);
  return RtThread(std::move(state));
}

RtThread::RtThread(std::unique_ptr<State> state) : state_(std::move(state)) {}
RtThread::RtThread(RtThread&&) noexcept = default;

RtThread& RtThread::operator=(RtThread&& other) noexcept {
  if (this != &other) {
    if (joinable()) {
      request_stop();
      join();
    }
    state_ = std::move(other.state_);
  }
  return *this;
}

RtThread::~RtThread() {
  if (joinable()) {
    request_stop();
    join();
  }
}

const ThreadReport& RtThread::report() const {
  return state_->report;
}

void RtThread::request_stop() {
  if (state_) {
    state_->stop.request_stop();
  }
}

void RtThread::join() {
  if (joinable()) {
    pthread_join(state_->handle, nullptr);
    state_->joinable = false;
  }
}

void RtThread::stop() {
  request_stop();
  join();
}

bool RtThread::joinable() const {
  return state_ && state_->joinable;
}

bool memory_lock_is_safe(bool has_cap_ipc_lock, std::uint64_t rlimit_memlock_bytes) noexcept {
  return has_cap_ipc_lock || rlimit_memlock_bytes == std::numeric_limits<std::uint64_t>::max();
}

std::string MemoryLockReport::describe() const {
  const std::string limits = "RLIMIT_MEMLOCK " +
                             (rlimit_memlock_bytes == std::numeric_limits<std::uint64_t>::max()
                                  ? std::string("unlimited")
                                  : std::to_string(rlimit_memlock_bytes / kKiB) + " KiB") +
                             (has_cap_ipc_lock ? ", CAP_IPC_LOCK" : ", no CAP_IPC_LOCK");
  switch (outcome) {
    case MemoryLockOutcome::kLocked:
      return "memory locked (mlockall current+future; " + limits +
             (malloc_tuned ? "; malloc trim and mmap off)" : ")");
    case MemoryLockOutcome::kSkippedLimit:
      return "memory not locked: " + limits +
             " (locking future pages under a finite limit makes later allocations fail)";
    case MemoryLockOutcome::kFailed:
      return "memory not locked: mlockall failed: " + std::string(std::strerror(lock_errno)) +
             " (" + limits + ")";
  }
  return "memory lock: ?";
}

MemoryLockReport lock_memory() {
  MemoryLockReport report;
  report.has_cap_ipc_lock = has_capability(CAP_IPC_LOCK);
  report.rlimit_memlock_bytes = soft_limit(RLIMIT_MEMLOCK);
  if (!memory_lock_is_safe(report.has_cap_ipc_lock, report.rlimit_memlock_bytes)) {
    report.outcome = MemoryLockOutcome::kSkippedLimit;
    return report;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    report.outcome = MemoryLockOutcome::kFailed;
    report.lock_errno = errno;
    return report;
  }
  report.outcome = MemoryLockOutcome::kLocked;
  // Keep freed memory in the process (it stays locked and faulted in) instead of returning it.
  report.malloc_tuned = mallopt(M_TRIM_THRESHOLD, -1) == 1 && mallopt(M_MMAP_MAX, 0) == 1;
  return report;
}

}  // namespace fbpf::drivers::platform
