// The host's side of the log and param services over any Link (docs/crtp.md §8): the TOC
// downloaded or taken from the cache by its CRC, parameters read and written by name (the
// write's echo checked, read-only ones refused before sending), and log blocks created,
// started, stopped and deleted with the firmware's errors reported by name and meaning.
// Every request goes through request_reply (link_tools.hpp): resent while no answer comes, so
// a lost packet costs a resend period, not the download.
// Thread context: thread-bound (the link's thread, before the RadioWorker owns the link, or a
// tool). These block up to their timeouts and allocate: start-up and tools, never RT.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/expected.hpp"
#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/param.hpp"
#include "core/proto/crtp/toc.hpp"
#include "drivers/radio/link.hpp"
#include "drivers/radio/link_tools.hpp"
#include "drivers/radio/toc_cache.hpp"

namespace fbpf::drivers::radio {

struct LogParamOptions {
  // One request: resent every resend period until its reply or the timeout.
  RequestOptions request{.timeout_ns = 1'000'000'000, .resend_period_ns = 50'000'000};
  // A TOC item that times out is asked again this often before the download fails.
  int item_attempts = 5;
};

struct TocFetch {
  crtp::Toc toc;
  crtp::TocInfo info;
  bool from_cache = false;
  int item_timeouts = 0;  // items asked again after a whole timeout
};

// The TOC of `port` (kLog or kParam): info first; with `cache` and a file for that CRC, the
// file; else every item by id, then stored in `cache` (a failed store is not an error: the TOC
// is still good). Errors: no info reply, an item that never comes, an item past the end the
// info promised, a malformed item.
[[nodiscard]] Expected<TocFetch> fetch_toc(Link& link, crtp::Port port, const TocCache* cache,
                                           const LogParamOptions& options = {});

// A parameter by "group.name" in `toc`: its entry and decoded type, or an error naming it.
struct ParamRef {
  const crtp::TocEntry* entry = nullptr;
  crtp::ParamTypeByte type;
};
[[nodiscard]] Expected<ParamRef> find_param(const crtp::Toc& toc, std::string_view name);

[[nodiscard]] Expected<crtp::ParamValue> read_param(Link& link, const ParamRef& param,
                                                    const LogParamOptions& options = {});
// Refuses a read-only parameter before sending (the firmware would not answer) and a value the
// type cannot hold; after sending, a reply other than the exact echo is an error
// ("echo mismatch", or the firmware's errno).
[[nodiscard]] Expected<crtp::ParamValue> write_param(Link& link, const ParamRef& param,
                                                     double value,
                                                     const LogParamOptions& options = {});

// A log block of variables by "group.name", each sent as its TOC type.
struct LogBlock {
  std::uint8_t id = 0;
  std::vector<std::string> names;
  std::vector<crtp::LogBlockVariable> variables;
  std::vector<crtp::LogType> types;  // decode_log_values() takes these
};
// Looks the names up; errors for an unknown name, a TOC type the firmware does not define or
// more than 26 value bytes (one block carries no more).
[[nodiscard]] Expected<LogBlock> make_log_block(const crtp::Toc& toc, std::uint8_t id,
                                                std::span<const std::string> names);

// Each sends one control request and checks the reply: an errno from the firmware is an error
// "E2BIG: the block's values exceed ..." (firmware_error_name/meaning).
[[nodiscard]] Expected<void> create_log_block(Link& link, const LogBlock& block,
                                              const LogParamOptions& options = {});
[[nodiscard]] Expected<void> start_log_block(Link& link, std::uint8_t id, int period_ms,
                                             const LogParamOptions& options = {});
[[nodiscard]] Expected<void> stop_log_block(Link& link, std::uint8_t id,
                                            const LogParamOptions& options = {});
[[nodiscard]] Expected<void> delete_log_block(Link& link, std::uint8_t id,
                                              const LogParamOptions& options = {});
[[nodiscard]] Expected<void> reset_log(Link& link, const LogParamOptions& options = {});

}  // namespace fbpf::drivers::radio
