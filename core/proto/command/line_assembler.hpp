// Splits a byte stream into lines for the command socket: each complete line (its '\n' removed)
// goes to `on_line`; a line longer than the limit goes nowhere but to `on_overflow`, once, and the
// rest of it is skipped up to its newline, so one oversized request costs one error reply and
// never more memory than the limit. Pure: bytes in, calls out.
// Thread context: one LineAssembler per connection, used by one thread.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace fbpf::core::proto::command {

class LineAssembler {
 public:
  // Reserves `max_line_bytes` once: feeding never allocates after this.
  explicit LineAssembler(std::size_t max_line_bytes);

  // on_line(std::string_view line), on_overflow(): called in stream order.
  template <class OnLine, class OnOverflow>
  void feed(std::span<const char> bytes, OnLine&& on_line, OnOverflow&& on_overflow) {
    for (const char c : bytes) {
      if (c == '\n') {
        if (!skipping_) {
          on_line(std::string_view(pending_));
        }
        pending_.clear();
        skipping_ = false;
        continue;
      }
      if (skipping_) {
        continue;
      }
      if (pending_.size() == max_line_bytes_) {
        pending_.clear();
        skipping_ = true;
        ++overflows_;
        on_overflow();
        continue;
      }
      pending_.push_back(c);
    }
  }

  // Bytes of the current unfinished line (0 while skipping an oversized one).
  [[nodiscard]] std::size_t pending_bytes() const { return pending_.size(); }
  // Whether an oversized line is being skipped.
  [[nodiscard]] bool skipping() const { return skipping_; }
  [[nodiscard]] std::size_t overflows() const { return overflows_; }

 private:
  std::size_t max_line_bytes_;
  std::string pending_;
  bool skipping_ = false;
  std::size_t overflows_ = 0;
};

}  // namespace fbpf::core::proto::command
