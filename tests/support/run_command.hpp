// Runs a shell command line as a user would (the tools' integration tests): its stdout, with
// stderr too when asked (otherwise discarded), and its exit status (-1 when it did not exit).
#pragma once

#include <array>
#include <cstdio>
#include <string>

#include <sys/wait.h>

namespace fbpf::test {

inline std::string run_command(const std::string& command, int& status, bool with_stderr = false) {
  std::string out;
  FILE* pipe = popen((command + (with_stderr ? " 2>&1" : " 2>/dev/null")).c_str(), "r");
  if (pipe == nullptr) {
    status = -1;
    return out;
  }
  std::array<char, 512> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) {
    out += buffer.data();
  }
  const int rc = pclose(pipe);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

}  // namespace fbpf::test
