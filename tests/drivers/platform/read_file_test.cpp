// drivers/platform/read_file.hpp: whole files as they are, the limit, errors naming the path.
#include "drivers/platform/read_file.hpp"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fbpf::drivers::platform {
namespace {

class ReadFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("fbpf_read_file_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path write(const std::string& name, const std::string& bytes) {
    auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  std::filesystem::path dir_;
};

TEST_F(ReadFile, ReturnsTheBytesAsTheyAre) {
  const std::string bytes = std::string("a\r\nb\0c\xFF", 7) + std::string(200'000, 'x');
  const auto text = read_file(write("binary", bytes), 1 << 20);
  ASSERT_TRUE(text) << text.error().message;
  EXPECT_EQ(*text, bytes) << "no newline translation, NUL kept, past one read() chunk";

  const auto empty = read_file(write("empty", ""), 0);
  ASSERT_TRUE(empty) << empty.error().message;
  EXPECT_TRUE(empty->empty());
}

TEST_F(ReadFile, TheLimitIsInclusive) {
  const auto path = write("ten", "0123456789");
  EXPECT_TRUE(read_file(path, 10));
  const auto over = read_file(path, 9);
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().message, path.string() + ": larger than the limit of 9 bytes");
}

TEST_F(ReadFile, FilesWithoutAKnownSizeAreReadToTheEndUnderTheLimit) {
  // /proc files report size 0 to stat() and still have content.
  const auto status = read_file("/proc/self/status", 1 << 20);
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_NE(status->find("Name:"), std::string::npos);
  const auto capped = read_file("/proc/self/status", 16);
  ASSERT_FALSE(capped);
  EXPECT_NE(capped.error().message.find("larger than the limit of 16 bytes"), std::string::npos);
}

TEST_F(ReadFile, ErrorsNameThePathAndTheReason) {
  const auto missing = read_file(dir_ / "missing.toml", 1024);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message,
            (dir_ / "missing.toml").string() + ": cannot read: No such file or directory");

  const auto directory = read_file(dir_, 1024);
  ASSERT_FALSE(directory);
  EXPECT_EQ(directory.error().message, dir_.string() + ": cannot read: Is a directory");

  const auto path = write("secret", "x");
  ASSERT_EQ(::chmod(path.c_str(), 0), 0);
  if (::geteuid() != 0) {  // root reads it anyway
    const auto denied = read_file(path, 1024);
    ASSERT_FALSE(denied);
    EXPECT_EQ(denied.error().message, path.string() + ": cannot read: Permission denied");
  }
}

}  // namespace
}  // namespace fbpf::drivers::platform
