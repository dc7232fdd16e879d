// The one reader of whole files: configuration, calibration and arena files, NatNet captures to
// decode. A file larger than the caller's limit is an error, not an allocation of its size.
// Thread context: any (reentrant; blocking I/O and allocation: start-up and tools, not RT threads).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "core/common/expected.hpp"

namespace fbpf::drivers::platform {

// The bytes of the file at `path`, as they are (binary: no newline translation, NUL bytes kept).
// Errors name the path and say why: "PATH: cannot read: No such file or directory" (the OS's
// strerror text; a directory is "Is a directory"), or "PATH: larger than the limit of N bytes"
// when the file holds more than `max_bytes`. Files whose size stat() does not know (/proc, pipes)
// are read to their end under the same limit.
[[nodiscard]] Expected<std::string> read_file(const std::filesystem::path& path,
                                              std::size_t max_bytes);

}  // namespace fbpf::drivers::platform
