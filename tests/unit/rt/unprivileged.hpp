// Test helpers for the unprivileged fallback paths: run a check in a forked child that drops
// CAP_SYS_NICE / CAP_IPC_LOCK and lowers its limits first, so the test process keeps them.
#pragma once

#include <cstddef>

#include <linux/capability.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include "drivers/platform/rt_thread.hpp"

namespace fbpf::test {

inline constexpr int kSkipExit = 77;
// Removes a capability from this process's effective set (only in forked children).
inline bool drop_capability(int capability) {
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &header, data) != 0) {
    return false;
  }
  const auto word = static_cast<std::size_t>(capability / 32);
  data[word].effective &= ~(1U << (capability % 32));
  return syscall(SYS_capset, &header, data) == 0 && !drivers::platform::has_capability(capability);
}

inline bool set_limit(int resource, rlim_t value) {
  const rlimit limit{value, value};
  return setrlimit(resource, &limit) == 0;
}

// Runs `child` in a forked process and returns its exit code (kSkipExit: it could not set up).
template <class F>
int in_child(F child) {
  const pid_t pid = fork();
  if (pid == 0) {
    _exit(child());
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Drops what SCHED_FIFO needs (CAP_SYS_NICE, RLIMIT_RTPRIO): in a forked child only.
inline bool drop_realtime_privileges() {
  return drop_capability(CAP_SYS_NICE) && set_limit(RLIMIT_RTPRIO, 0);
}

}  // namespace fbpf::test
