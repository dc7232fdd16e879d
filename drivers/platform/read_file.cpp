#include "drivers/platform/read_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fbpf::drivers::platform {

namespace {

// Bytes asked of each read(): regular files are read in one go into the size fstat() gave.
constexpr std::size_t kChunkBytes = 64 * 1024;

Unexpected<Error> cannot_read(const std::filesystem::path& path, int err) {
  return make_error(path.string() + ": cannot read: " + std::generic_category().message(err));
}

Unexpected<Error> too_large(const std::filesystem::path& path, std::size_t max_bytes) {
  return make_error(path.string() + ": larger than the limit of " + std::to_string(max_bytes) +
                    " bytes");
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

Expected<std::string> read_file(const std::filesystem::path& path, std::size_t max_bytes) {
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) {
    return cannot_read(path, errno);
  }
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    return cannot_read(path, errno);
  }
  if (S_ISDIR(st.st_mode)) {
    return cannot_read(path, EISDIR);
  }
  const auto known_size = S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) : 0;
  if (known_size > max_bytes) {
    return too_large(path, max_bytes);
  }
  // Read one byte past the limit, and past the known size: a file that grew is seen whole.
  const std::size_t most = max_bytes == SIZE_MAX ? max_bytes : max_bytes + 1;
  std::string text;
  text.reserve(std::min(most, known_size + 1));
  while (text.size() < most) {
    const std::size_t at = text.size();
    const std::size_t want =
        std::min(most - at, std::max(kChunkBytes, known_size > at ? known_size - at + 1 : 0));
    text.resize(at + want);
    const ssize_t n = ::read(fd.get(), text.data() + at, want);
    if (n < 0) {
      text.resize(at);
      if (errno == EINTR) continue;
      return cannot_read(path, errno);
    }
    text.resize(at + static_cast<std::size_t>(n));
    if (n == 0) {
      return text;
    }
  }
  return too_large(path, max_bytes);
}

}  // namespace fbpf::drivers::platform
