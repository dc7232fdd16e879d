// libFuzzer target: every URI query fbpf reads (link, mocap and camera URIs, from the command line
// and the configuration) goes through core::parse_uri_query. Any input must give pairs or an
// error; what it gives must hold the parser's rules, checked here:
// - accepted: keys are not empty and unique, and the pairs, each byte written again as %XX,
//   parse back to the same pairs (decoding inverts encoding);
// - refused: the error says what was wrong.
// ASan/UBSan catch the rest.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <string_view>

#include "core/common/uri_query.hpp"

namespace {

std::string encode_all(const std::string& bytes) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    out += '%';
    out += kHex[b >> 4];
    out += kHex[b & 0xF];
  }
  return out;
}

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view query(reinterpret_cast<const char*>(data), size);
  const auto params = fbpf::core::parse_uri_query(query);
  if (!params) {
    check(!params.error().message.empty());
    return 0;
  }
  std::set<std::string> keys;
  std::string again;
  for (const auto& p : *params) {
    check(!p.key.empty());
    check(keys.insert(p.key).second);
    check(p.key.find('\0') == std::string::npos && p.value.find('\0') == std::string::npos);
    again += encode_all(p.key) + "=" + encode_all(p.value) + "&";
  }
  const auto back = fbpf::core::parse_uri_query(again);
  check(back.has_value() && back->size() == params->size());
  for (std::size_t i = 0; i < params->size(); ++i) {
    check((*back)[i].key == (*params)[i].key && (*back)[i].value == (*params)[i].value);
  }
  return 0;
}
