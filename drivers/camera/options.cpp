#include "drivers/camera/options.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>
#include <type_traits>

#include "core/common/enum_names.hpp"
#include "core/common/range_error.hpp"
#include "core/common/uri_query.hpp"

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
  // Stores a parsed value in `field`, or passes the parser's error (naming the key) on.
  const auto set = [](auto& field, auto parsed) -> Expected<void> {
    if (!parsed) return Unexpected(parsed.error());
    field = static_cast<std::remove_reference_t<decltype(field)>>(*parsed);
    return {};
  };
  const auto integer = [&] { return parse_number<std::int64_t>(key, value); };
  if (key == "width") return set(o.width_px, integer());
  if (key == "height") return set(o.height_px, integer());
  if (key == "input") return set(o.input, integer());
  if (key == "buffers") return set(o.buffers, integer());
  if (key == "slots") return set(o.pool_slots, integer());
  if (key == "reopen_min_ms") return set(o.reopen_min_ms, integer());
  if (key == "reopen_max_ms") return set(o.reopen_max_ms, integer());
  if (key == "timeout_ms") return set(o.timeout_ms, integer());
  if (key == "rate") return set(o.rate_hz, parse_number<double>(key, value));
  if (key == "loop") {
    if (value != "0" && value != "1") {
      return make_error("camera URI: loop=" + std::string(value) + ": expected 0 or 1", "loop");
    }
    o.loop = value == "1";
    return {};
  }
  if (key == "format") return set(o.format, parse_format_choice(value));
  if (key == "std" || key == "standard") return set(o.standard, parse_standard(value));
  if (key == "field") return set(o.field, parse_field_option(value));
  return make_error("camera URI: unknown parameter \"" + std::string(key) +
                        "\" (width, height, format, field, input, std, buffers, slots, "
                        "reopen_min_ms, reopen_max_ms, timeout_ms, rate, loop)",
                    std::string(key));
}

}  // namespace

Expected<void> apply_query(std::string_view query, Options& options) {
  auto params = core::parse_uri_query(query);
  if (!params) {
    return make_error("camera URI: " + params.error().message, params.error().field);
  }
  for (const core::QueryParam& p : *params) {
    if (auto ok = apply_pair(p.key, p.value, options); !ok) {
      return ok;
    }
  }
  return validate(options);
}

Expected<void> validate(const Options& o) {
  const Interval side{.min = 16.0, .max = 4096.0};
  for (auto ok :
       {check_range("width_px", o.width_px, side), check_range("height_px", o.height_px, side),
        check_range("buffers", o.buffers, {.min = 2.0, .max = 32.0}),
        check_range("pool_slots", o.pool_slots, {.min = 2.0, .max = 64.0})}) {
    if (!ok) return ok;
  }
  if (o.input < -1 || o.input > 255) {
    return range_error("input", o.input, "-1 (keep) or in [0, 255]");
  }
  if (o.reopen_min_ms < 1 || o.reopen_max_ms < o.reopen_min_ms || o.reopen_max_ms > 600000) {
    return make_error("reopen_min_ms, reopen_max_ms: need 1 <= min <= max <= 600000",
                      "reopen_max_ms");
  }
  if (o.field == Field::kInterlaced) {
    return make_error("field: expected frame, top, bottom or alternate", "field");
  }
  if (auto ok = check_range("timeout_ms", static_cast<double>(o.timeout_ms),
                            {.min = 1.0, .max = 60000.0});
      !ok) {
    return ok;
  }
  if (!std::isfinite(o.rate_hz) || o.rate_hz > 1000.0) {
    return range_error("rate_hz", o.rate_hz, "< 0 (own rate), 0 (as fast as asked) or up to 1000");
  }
  return {};
}

}  // namespace fbpf::drivers::camera
