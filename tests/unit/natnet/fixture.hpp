// Access to the real captures in ../shared/fixtures (read in place; tests skip when absent).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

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

inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

}  // namespace fbpf::test

// Skips the calling test when the fixture file is absent.
#define FBPF_REQUIRE_FIXTURE(path)                                                           \
  do {                                                                                       \
    if (!std::filesystem::exists(path)) {                                                    \
      GTEST_SKIP() << "fixture absent (the CI clone needs ../shared beside it): " << (path); \
    }                                                                                        \
  } while (0)
