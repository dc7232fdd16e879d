#include "drivers/radio/toc_cache.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <system_error>

#include <nlohmann/json.hpp>
#include <unistd.h>

namespace fbpf::drivers::radio {

namespace {

const char* port_dir(crtp::Port port) {
  return port == crtp::Port::kLog ? "log" : "param";
}

// Non-empty printable names without NUL or space, as read_toc_name accepts them.
bool valid_name(const std::string& s, bool may_be_empty) {
  if (s.empty()) {
    return may_be_empty;
  }
  for (char c : s) {
    if (c <= 0x20 || c >= 0x7F) {
      return false;
    }
  }
  return true;
}

}  // namespace

std::optional<std::filesystem::path> TocCache::default_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && xdg[0] == '/') {
    return std::filesystem::path(xdg) / "fbpf" / "toc";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && home[0] == '/') {
    return std::filesystem::path(home) / ".cache" / "fbpf" / "toc";
  }
  return std::nullopt;
}

std::filesystem::path TocCache::file(crtp::Port port, std::uint32_t crc) const {
  char name[16];
  std::snprintf(name, sizeof name, "%08X.json", crc);
  return dir_ / port_dir(port) / name;
}

std::optional<crtp::Toc> TocCache::load(crtp::Port port, std::uint32_t crc) const {
  std::ifstream in(file(port, crc));
  if (!in) {
    return std::nullopt;
  }
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("crc") || !j["crc"].is_number_unsigned() ||
      j["crc"].get<std::uint64_t>() != crc || !j.contains("entries") || !j["entries"].is_array()) {
    return std::nullopt;
  }
  std::vector<crtp::TocEntry> entries;
  for (const nlohmann::json& e : j["entries"]) {
    if (!e.is_object() || !e.contains("id") || !e.contains("type") || !e.contains("group") ||
        !e.contains("name") || !e["id"].is_number_unsigned() || !e["type"].is_number_unsigned() ||
        !e["group"].is_string() || !e["name"].is_string()) {
      return std::nullopt;
    }
    crtp::TocEntry entry;
    if (e["id"].get<std::uint64_t>() != entries.size() || e["type"].get<std::uint64_t>() > 0xFF) {
      return std::nullopt;  // ids are the positions, 0, 1, 2...
    }
    entry.id = static_cast<std::uint16_t>(entries.size());
    entry.type = static_cast<std::uint8_t>(e["type"].get<std::uint64_t>());
    entry.group = e["group"].get<std::string>();
    entry.name = e["name"].get<std::string>();
    if (!valid_name(entry.group, true) || !valid_name(entry.name, false) ||
        entries.size() >= 0xFFFF) {
      return std::nullopt;
    }
    entries.push_back(std::move(entry));
  }
  return crtp::Toc(crc, std::move(entries));
}

Expected<void> TocCache::store(crtp::Port port, const crtp::Toc& toc) const {
  const std::filesystem::path path = file(port, toc.crc());
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) {
    return make_error("cannot create " + path.parent_path().string() + ": " + ec.message());
  }
  nlohmann::json j;
  j["crc"] = toc.crc();
  j["port"] = port_dir(port);
  j["entries"] = nlohmann::json::array();
  for (const crtp::TocEntry& e : toc.entries()) {
    j["entries"].push_back({{"id", e.id}, {"type", e.type}, {"group", e.group}, {"name", e.name}});
  }
  // Write beside it, then rename: a reader never sees half a file.
  const std::filesystem::path tmp = path.string() + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << j.dump(1) << '\n';
    if (!out) {
      std::filesystem::remove(tmp, ec);
      return make_error("cannot write " + tmp.string());
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = "cannot write " + path.string() + ": " + ec.message();
    std::filesystem::remove(tmp, ec);
    return make_error(why);
  }
  return {};
}

}  // namespace fbpf::drivers::radio
