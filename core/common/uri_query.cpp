#include "core/common/uri_query.hpp"

#include <algorithm>
#include <optional>

namespace fbpf::core {

namespace {

std::optional<int> hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return std::nullopt;
}

// `text` with every %XX replaced by its byte. On failure `why` says what was wrong: a bad
// escape (shown as written, at most three characters) or a NUL byte, raw or as %00.
std::optional<std::string> percent_decode(std::string_view text, std::string& why) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\0') {
      why = "a NUL byte (not allowed)";
      return std::nullopt;
    }
    if (text[i] != '%') {
      out.push_back(text[i]);
      continue;
    }
    const std::optional<int> high = i + 1 < text.size() ? hex_digit(text[i + 1]) : std::nullopt;
    const std::optional<int> low = i + 2 < text.size() ? hex_digit(text[i + 2]) : std::nullopt;
    if (!high || !low) {
      why = "bad percent escape \"" + std::string(text.substr(i, 3)) +
            "\" (expected % and two hex digits)";
      return std::nullopt;
    }
    if (*high == 0 && *low == 0) {
      why = "a NUL byte, %00 (not allowed)";
      return std::nullopt;
    }
    out.push_back(static_cast<char>((*high << 4) | *low));
    i += 2;
  }
  return out;
}

Unexpected<Error> undecodable(std::string_view key, std::string_view part, const std::string& why,
                              std::string field) {
  return make_error("\"" + std::string(key) + "\": " + std::string(part) + ": " + why,
                    std::move(field));
}

}  // namespace

Expected<std::vector<QueryParam>> parse_uri_query(std::string_view query) {
  std::vector<QueryParam> params;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (pair.empty()) {
      continue;
    }
    const std::size_t eq = pair.find('=');
    const std::string_view raw_key = pair.substr(0, eq);
    if (eq == std::string_view::npos) {
      return make_error("\"" + std::string(pair) + "\": expected key=value", std::string(pair));
    }
    if (raw_key.empty()) {
      return make_error("\"" + std::string(pair) + "\": empty key (expected key=value)");
    }
    std::string why;
    std::optional<std::string> key = percent_decode(raw_key, why);
    if (!key) {
      return undecodable(raw_key, "key", why, std::string(raw_key));
    }
    std::optional<std::string> value = percent_decode(pair.substr(eq + 1), why);
    if (!value) {
      return undecodable(raw_key, "value", why, *key);
    }
    if (std::any_of(params.begin(), params.end(),
                    [&](const QueryParam& p) { return p.key == *key; })) {
      return make_error("\"" + std::string(raw_key) + "\": given twice", *key);
    }
    params.push_back({std::move(*key), std::move(*value)});
  }
  return params;
}

}  // namespace fbpf::core
