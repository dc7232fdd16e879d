#include "daemon/common/toml_reader.hpp"

#include <array>
#include <cmath>
#include <sstream>

#include "core/common/enum_names.hpp"

namespace fbpf::config {

namespace {

// The message of a range_error without its "<field>: " prefix.
std::string without_field(const Error& e) {
  const std::string prefix = e.field + ": ";
  return e.message.starts_with(prefix) ? e.message.substr(prefix.size()) : e.message;
}

std::optional<double> as_number(const toml::node& node) {
  if (const auto* f = node.as_floating_point()) {
    return f->get();
  }
  if (const auto* i = node.as_integer()) {
    return static_cast<double>(i->get());
  }
  return std::nullopt;
}

// What a value of each toml::node_type is, in that enumeration's order.
constexpr std::array<const char*, 10> kNodeTypeNames{
    "nothing", "a table",   "an array",       "a string",       "an integer",
    "a float", "a boolean", "a date or time", "a date or time", "a date or time"};
static_assert(static_cast<std::size_t>(toml::node_type::boolean) == 6 &&
              static_cast<std::size_t>(toml::node_type::date_time) == 9);

const char* type_name(const toml::node& node) {
  return enum_name(kNodeTypeNames, node.type());
}

}  // namespace

TableReader::TableReader(const toml::table* table, std::string name, std::string file)
    : table_(table), name_(std::move(name)), file_(std::move(file)) {}

const toml::node* TableReader::find(std::string_view key) {
  known_.emplace(key);
  return table_ ? table_->get(key) : nullptr;
}

std::string TableReader::where(std::string_view key) const {
  std::ostringstream text;
  text << file_;
  const toml::node* node = table_ ? table_->get(key) : nullptr;
  if (node && node->source().begin.line > 0) {
    text << ':' << node->source().begin.line;
  } else if (table_ && table_->source().begin.line > 0) {
    text << ':' << table_->source().begin.line;
  }
  text << ": " << name_;
  if (!key.empty()) {
    text << '.' << key;
  }
  return text.str();
}

void TableReader::record(std::string_view key, std::string_view message) {
  if (!error_) {
    error_ = Error{where(key) + ": " + std::string(message), std::string(key)};
  }
}

void TableReader::fail(std::string_view key, std::string_view message) {
  record(key, message);
}

void TableReader::check(const Expected<void>& validated) {
  if (validated) {
    return;
  }
  record(validated.error().field, without_field(validated.error()));
}

void TableReader::adopt(const Expected<void>& child_finished) {
  if (!child_finished && !error_) {
    error_ = child_finished.error();
  }
}

void TableReader::number(std::string_view key, double& out, const Range& range) {
  const toml::node* node = find(key);
  if (!node) {
    return;
  }
  const auto value = as_number(*node);
  if (!value) {
    record(key, std::string("expected a number, found ") + type_name(*node));
    return;
  }
  if (!std::isfinite(*value)) {
    record(key, "expected a finite number, found " + number_text(*value));
    return;
  }
  if (auto ok = check_range(key, *value, range); !ok) {
    record(key, without_field(ok.error()));
    return;
  }
  out = *value;
}

template <class T>
const toml::value<T>* TableReader::typed(std::string_view key, const char* expected) {
  const toml::node* node = find(key);
  if (!node) {
    return nullptr;
  }
  const auto* value = node->as<T>();
  if (!value) {
    record(key, std::string("expected ") + expected + ", found " + type_name(*node));
  }
  return value;
}

void TableReader::integer(std::string_view key, std::int64_t& out, std::int64_t min,
                          std::int64_t max) {
  const auto* value = typed<std::int64_t>(key, "an integer");
  if (!value) {
    return;
  }
  if (value->get() < min || value->get() > max) {
    const Interval range{.min = static_cast<double>(min), .max = static_cast<double>(max)};
    record(key, without_field(range_error(key, static_cast<double>(value->get()), range).error()));
    return;
  }
  out = value->get();
}

void TableReader::boolean(std::string_view key, bool& out) {
  if (const auto* value = typed<bool>(key, "true or false")) {
    out = value->get();
  }
}

void TableReader::string(std::string_view key, std::string& out) {
  if (const auto* value = typed<std::string>(key, "a string")) {
    out = value->get();
  }
}

void TableReader::choice(std::string_view key, std::string& out,
                         const std::vector<std::string_view>& choices) {
  std::string value = out;
  string(key, value);
  for (std::string_view c : choices) {
    if (c == value) {
      out = value;
      return;
    }
  }
  std::string list;
  for (std::string_view c : choices) {
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  record(key, "\"" + value + "\" is not one of: " + list);
}

void TableReader::numbers(std::string_view key, std::vector<double>& out, std::size_t size,
                          const Range& range) {
  const toml::node* node = find(key);
  if (!node) {
    return;
  }
  const auto* array = node->as_array();
  if (!array || array->size() != size) {
    record(key, "expected an array of " + std::to_string(size) + " numbers");
    return;
  }
  std::vector<double> values;
  values.reserve(size);
  for (const toml::node& element : *array) {
    const auto value = as_number(element);
    if (!value || !range.contains(*value)) {
      record(key, "every element must be a finite number " + to_string(range));
      return;
    }
    values.push_back(*value);
  }
  out = std::move(values);
}

TableReader TableReader::table(std::string_view key) {
  const toml::node* node = find(key);
  const toml::table* child = node ? node->as_table() : nullptr;
  if (node && !child) {
    record(key, std::string("expected a table, found ") + type_name(*node));
  }
  return TableReader(child, name_ + "." + std::string(key), file_);
}

Expected<void> TableReader::finish() {
  if (!error_ && table_) {
    for (const auto& [key, node] : *table_) {
      if (!known_.contains(key.str())) {
        std::ostringstream text;
        text << file_ << ':' << key.source().begin.line << ": " << name_ << '.' << key.str()
             << ": unknown key";
        error_ = Error{text.str(), std::string(key.str())};
        break;
      }
    }
  }
  if (error_) {
    return Unexpected(*error_);
  }
  return {};
}

}  // namespace fbpf::config
