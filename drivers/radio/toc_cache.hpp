// The log and param TOCs on disk, one JSON file per TOC keyed by its CRC (docs/crtp.md §8.1):
// <dir>/log/<CRC>.json and <dir>/param/<CRC>.json, CRC in 8 upper-case hex digits as cflib
// names its cache files. The same firmware build gives the same CRC, so a second connection
// reads the file instead of downloading the TOC again; a new build has a new CRC and gets a
// fresh download. A file that does not parse, or whose CRC or entries do not check out, is a
// miss (and is overwritten by the next store).
// Thread context: any (files; allocates): start-up and tools.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/common/expected.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/toc.hpp"

namespace fbpf::drivers::radio {

namespace crtp = core::proto::crtp;

class TocCache {
 public:
  explicit TocCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

  // $XDG_CACHE_HOME/fbpf/toc, else $HOME/.cache/fbpf/toc; nothing without either.
  [[nodiscard]] static std::optional<std::filesystem::path> default_dir();

  // The TOC of `port` (kLog or kParam) with this CRC, or nothing.
  [[nodiscard]] std::optional<crtp::Toc> load(crtp::Port port, std::uint32_t crc) const;
  // Writes the file (creating the directories), replacing it atomically.
  [[nodiscard]] Expected<void> store(crtp::Port port, const crtp::Toc& toc) const;

  [[nodiscard]] std::filesystem::path file(crtp::Port port, std::uint32_t crc) const;
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

}  // namespace fbpf::drivers::radio
