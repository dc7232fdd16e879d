// Reads one TOML table into typed fields (docs/style.md §8: typed configuration, checked at load).
// Every error names the file, the line and the dotted key; unknown keys are errors.
// Thread context: thread-bound (start-up only).
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "core/common/expected.hpp"
#include "core/common/range_error.hpp"

namespace fbpf::config {

// A number's range, for the tables whose component has no validate() of its own (a component
// with one checks its ranges there, once: the reader then checks types only).
using Range = Interval;

class TableReader {
 public:
  // `table` may be null (the table is absent: every field keeps its default).
  // `name` is the table's dotted name ("fbpf"); `file` the configuration file's path.
  TableReader(const toml::table* table, std::string name, std::string file);

  [[nodiscard]] bool present() const { return table_ != nullptr; }

  // Each reader leaves `out` untouched when the key is absent, and records the first error
  // (wrong type, not finite, out of range) otherwise. Integers are accepted where a float is
  // asked.
  void number(std::string_view key, double& out, const Range& range = {});
  void integer(std::string_view key, std::int64_t& out,
               std::int64_t min = std::numeric_limits<std::int64_t>::min(),
               std::int64_t max = std::numeric_limits<std::int64_t>::max());
  void boolean(std::string_view key, bool& out);
  void string(std::string_view key, std::string& out);
  // One of `choices`, e.g. "homography".
  void choice(std::string_view key, std::string& out, const std::vector<std::string_view>& choices);
  // An array of exactly `size` numbers, each within `range`.
  void numbers(std::string_view key, std::vector<double>& out, std::size_t size,
               const Range& range = {});
  // A nested table; the child must be finished before the parent.
  [[nodiscard]] TableReader table(std::string_view key);

  // Records an error against `key` (for checks across fields), with that key's line.
  void fail(std::string_view key, std::string_view message);
  // Records the error of a component's own validate(): Error::field names the key (relative to
  // this table); a message that starts with "<field>: " loses that prefix (the reader prints
  // the file, the line and the dotted key instead).
  void check(const Expected<void>& validated);
  // Records a finished child table's error as it is (it already names file, line and key).
  void adopt(const Expected<void>& child_finished);

  // Unknown keys are errors. Returns the first error recorded, if any.
  [[nodiscard]] Expected<void> finish();

 private:
  const toml::node* find(std::string_view key);
  // The value at `key` when it has type T; null when absent, or when of another type (then the
  // error "expected <expected>, found <type>" is recorded).
  template <class T>
  const toml::value<T>* typed(std::string_view key, const char* expected);
  std::string where(std::string_view key) const;
  void record(std::string_view key, std::string_view message);

  const toml::table* table_;
  std::string name_;
  std::string file_;
  std::set<std::string, std::less<>> known_;
  std::optional<Error> error_;
};

}  // namespace fbpf::config
