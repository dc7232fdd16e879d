// main() for fbpf's executables: whatever the set-up (the logger, a thread) or the program throws
// ends it with a message naming the program and `failure_status`, never an abort.
// Thread context: the main thread.
#pragma once

#include <exception>
#include <iostream>

namespace fbpf::common {

template <class Run>
int guarded_main(const char* program, int failure_status, Run&& run) noexcept {
  try {
    return run();
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << '\n';
  } catch (...) {
    std::cerr << program << ": unknown exception\n";
  }
  return failure_status;
}

}  // namespace fbpf::common
