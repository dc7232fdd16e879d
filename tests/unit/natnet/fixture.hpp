// Access to the real captures in ../shared/fixtures (read in place; tests skip when absent).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "drivers/platform/read_file.hpp"

namespace fbpf::test {

// FBPF_SOURCE_DIR/../shared/fixtures (the CI clone has ../shared beside it); the environment
// variable FBPF_FIXTURES_DIR overrides it (a git worktree elsewhere).
inline std::filesystem::path fixtures_dir() {
  if (const char* dir = std::getenv("FBPF_FIXTURES_DIR"); dir != nullptr && *dir != '\0') {
    return dir;
  }
  return FBPF_SOURCE_DIR "/../shared/fixtures";
}

inline std::filesystem::path natnet_fixture_dir() {
  return fixtures_dir() / "natnet/motive-2.1_natnet-3.0";
}

// The file's bytes; empty when it cannot be read (the caller's checks then fail, naming it).
inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  constexpr std::size_t kMaxFixtureBytes = 64 << 20;
  const auto bytes = drivers::platform::read_file(path, kMaxFixtureBytes);
  return bytes ? std::vector<std::uint8_t>(bytes->begin(), bytes->end())
               : std::vector<std::uint8_t>{};
}

}  // namespace fbpf::test

// Skips the calling test when the fixture file is absent.
#define FBPF_REQUIRE_FIXTURE(path)                                                           \
  do {                                                                                       \
    if (!std::filesystem::exists(path)) {                                                    \
      GTEST_SKIP() << "fixture absent (the CI clone needs ../shared beside it): " << (path); \
    }                                                                                        \
  } while (0)
