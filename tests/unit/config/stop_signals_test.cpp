// Ctrl-C as a stop token: SIGINT and SIGTERM request stop instead of ending the process, threads
// started meanwhile inherit the block, and the signal mask comes back when the owner ends.
#include "daemon/common/stop_signals.hpp"

#include <csignal>
#include <thread>

#include <gtest/gtest.h>
#include <pthread.h>
#include <unistd.h>

namespace fbpf::common {
namespace {

bool blocked(int signal) {
  sigset_t now;
  pthread_sigmask(SIG_BLOCK, nullptr, &now);
  return sigismember(&now, signal) == 1;
}

// Waits (bounded by a count, not a time assertion) until stop is requested.
bool stopped(const std::stop_token& token) {
  for (int i = 0; i < 5000 && !token.stop_requested(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return token.stop_requested();
}

TEST(StopSignals, SigtermRequestsStopAndTheMaskIsRestoredAfter) {
  ASSERT_FALSE(blocked(SIGTERM));
  {
    const StopSignals stop;
    EXPECT_TRUE(blocked(SIGTERM));
    EXPECT_TRUE(blocked(SIGINT));
    EXPECT_FALSE(stop.token().stop_requested());
    EXPECT_EQ(stop.signal(), 0);
    ASSERT_EQ(kill(getpid(), SIGTERM), 0);
    ASSERT_TRUE(stopped(stop.token()));
    EXPECT_EQ(stop.signal(), SIGTERM);
  }
  EXPECT_FALSE(blocked(SIGTERM));
  EXPECT_FALSE(blocked(SIGINT));
}

TEST(StopSignals, ThreadsStartedLaterInheritTheBlockAndASecondCtrlCIsTakenToo) {
  bool thread_blocks = false;
  {
    const StopSignals stop;
    std::thread([&] { thread_blocks = blocked(SIGINT); }).join();
    ASSERT_EQ(kill(getpid(), SIGINT), 0);
    ASSERT_TRUE(stopped(stop.token()));
    EXPECT_EQ(stop.signal(), SIGINT);
    // A second one while the owner winds down: taken when it ends, not the default action
    // (which would end this test process).
    ASSERT_EQ(kill(getpid(), SIGINT), 0);
  }
  EXPECT_TRUE(thread_blocks);
  EXPECT_FALSE(blocked(SIGINT));
}

}  // namespace
}  // namespace fbpf::common
