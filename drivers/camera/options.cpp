#include "drivers/camera/options.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

#include "core/common/enum_names.hpp"

namespace fbpf::drivers::camera {

const char* to_string(FormatChoice choice) {
  constexpr std::array<const char*, 4> kNames = {"auto", "yuyv", "grey", "mjpeg"};
  return enum_name(kNames, choice);
}

const char* to_string(VideoStandard standard) {
  constexpr std::array<const char*, 3> kNames = {"none", "ntsc", "pal"};
  return enum_name(kNames, standard);
}

const char* field_option_name(Field field) {
  constexpr std::array<const char*, 5> kNames = {"frame", "?", "top", "bottom", "alternate"};
  return enum_name(kNames, field);
}

Expected<FormatChoice> parse_format_choice(std::string_view text) {
  for (auto c :
       {FormatChoice::kAuto, FormatChoice::kYuyv, FormatChoice::kGrey, FormatChoice::kMjpeg}) {
    if (text == to_string(c)) return c;
  }
  return make_error("format: expected auto, yuyv, grey or mjpeg, got \"" + std::string(text) + "\"",
                    "format");
}

Expected<VideoStandard> parse_standard(std::string_view text) {
  for (auto s : {VideoStandard::kNone, VideoStandard::kNtsc, VideoStandard::kPal}) {
    if (text == to_string(s)) return s;
  }
  return make_error("standard: expected none, ntsc or pal, got \"" + std::string(text) + "\"",
                    "standard");
}

Expected<Field> parse_field_option(std::string_view text) {
  for (auto f : {Field::kProgressive, Field::kTop, Field::kBottom, Field::kAlternate}) {
    if (text == field_option_name(f)) return f;
  }
  return make_error(
      "field: expected frame, top, bottom or alternate, got \"" + std::string(text) + "\"",
      "field");
}

Expected<Uri> parse_uri(std::string_view uri) {
  const auto sep = uri.find("://");
  if (sep == std::string_view::npos || sep == 0) {
    return make_error("camera URI \"" + std::string(uri) +
                      "\": expected scheme://path (v4l2, file, images or sim)");
  }
  Uri out;
  out.scheme = std::string(uri.substr(0, sep));
  std::string_view rest = uri.substr(sep + 3);
  if (const auto q = rest.find('?'); q != std::string_view::npos) {
    out.query = std::string(rest.substr(q + 1));
    rest = rest.substr(0, q);
  }
  out.path = std::string(rest);
  if (out.path.empty()) {
    return make_error("camera URI \"" + std::string(uri) + "\": empty path");
  }
  return out;
}

namespace {

template <class T>
Expected<T> parse_number(std::string_view key, std::string_view value) {
  T out{};
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, out);
  if (ec != std::errc() || ptr != end) {
    return make_error(
        "camera URI: " + std::string(key) + "=" + std::string(value) + ": expected a number",
        std::string(key));
  }
  return out;
}

Expected<void> apply_pair(std::string_view key, std::string_view value, Options& o) {
  auto set_int = [&](auto& field) -> Expected<void> {
    auto v = parse_number<std::int64_t>(key, value);
    if (!v) return Unexpected(v.error());
    field = static_cast<std::remove_reference_t<decltype(field)>>(*v);
    return {};
  };
  if (key == "width") return set_int(o.width_px);
  if (key == "height") return set_int(o.height_px);
  if (key == "input") return set_int(o.input);
  if (key == "buffers") return set_int(o.buffers);
  if (key == "slots") return set_int(o.pool_slots);
  if (key == "reopen_min_ms") return set_int(o.reopen_min_ms);
  if (key == "reopen_max_ms") return set_int(o.reopen_max_ms);
  if (key == "timeout_ms") return set_int(o.timeout_ms);
  // A parsed value, or its parse error.
  auto set = [](auto parsed, auto& field) -> Expected<void> {
    if (!parsed) return Unexpected(parsed.error());
    field = *parsed;
    return {};
  };
  if (key == "rate") return set(parse_number<double>(key, value), o.rate_hz);
  if (key == "loop") {
    if (value != "0" && value != "1") {
      return make_error("camera URI: loop=" + std::string(value) + ": expected 0 or 1", "loop");
    }
    o.loop = value == "1";
    return {};
  }
  if (key == "format") return set(parse_format_choice(value), o.format);
  if (key == "std" || key == "standard") return set(parse_standard(value), o.standard);
  if (key == "field") return set(parse_field_option(value), o.field);
  return make_error("camera URI: unknown parameter \"" + std::string(key) +
                        "\" (width, height, format, field, input, std, buffers, slots, "
                        "reopen_min_ms, reopen_max_ms, timeout_ms, rate, loop)",
                    std::string(key));
}

}  // namespace

Expected<void> apply_query(std::string_view query, Options& options) {
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (pair.empty()) continue;
    const auto eq = pair.find('=');
    if (eq == std::string_view::npos) {
      return make_error("camera URI: \"" + std::string(pair) + "\": expected key=value");
    }
    if (auto ok = apply_pair(pair.substr(0, eq), pair.substr(eq + 1), options); !ok) {
      return ok;
    }
  }
  return validate(options);
}

Expected<void> validate(const Options& o) {
  constexpr int kMinSizePx = 16;
  constexpr int kMaxSizePx = 4096;
  if (o.width_px < kMinSizePx || o.width_px > kMaxSizePx) {
    return make_error("width_px: must be in [16, 4096]", "width_px");
  }
  if (o.height_px < kMinSizePx || o.height_px > kMaxSizePx) {
    return make_error("height_px: must be in [16, 4096]", "height_px");
  }
  if (o.buffers < 2 || o.buffers > 32) {
    return make_error("buffers: must be in [2, 32]", "buffers");
  }
  if (o.pool_slots < 2 || o.pool_slots > 64) {
    return make_error("pool_slots: must be in [2, 64]", "pool_slots");
  }
  if (o.input < -1 || o.input > 255) {
    return make_error("input: must be -1 (keep) or in [0, 255]", "input");
  }
  if (o.reopen_min_ms < 1 || o.reopen_max_ms < o.reopen_min_ms || o.reopen_max_ms > 600000) {
    return make_error("reopen_min_ms, reopen_max_ms: need 1 <= min <= max <= 600000",
                      "reopen_max_ms");
  }
  if (o.field == Field::kInterlaced) {
    return make_error("field: expected frame, top, bottom or alternate", "field");
  }
  if (o.timeout_ms < 1 || o.timeout_ms > 60000) {
    return make_error("timeout_ms: must be in [1, 60000]", "timeout_ms");
  }
  if (!std::isfinite(o.rate_hz) || o.rate_hz > 1000.0) {
    return make_error("rate_hz: must be < 0 (own rate), 0 (as fast as asked) or up to 1000",
                      "rate_hz");
  }
  return {};
}

}  // namespace fbpf::drivers::camera
