#include "drivers/camera/options.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "core/common/range_error.hpp"

namespace fbpf::drivers::camera {

const char* to_string(FormatChoice choice) {
  switch (choice) {
    case FormatChoice::kAuto:
      return "auto";
    case FormatChoice::kYuyv:
      return "yuyv";
    case FormatChoice::kGrey:
      return "grey";
    case FormatChoice::kMjpeg:
      return "mjpeg";
  }
  return "?";
}

const char* to_string(VideoStandard standard) {
  switch (standard) {
    case VideoStandard::kNone:
      return "none";
    case VideoStandard::kNtsc:
      return "ntsc";
    case VideoStandard::kPal:
      return "pal";
  }
  return "?";
}

const char* to_string(FieldMode mode) {
  switch (mode) {
    case FieldMode::kFrame:
      return "frame";
    case FieldMode::kTop:
      return "top";
    case FieldMode::kBottom:
      return "bottom";
    case FieldMode::kAlternate:
      return "alternate";
  }
  return "?";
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

Expected<FieldMode> parse_field_mode(std::string_view text) {
  for (auto m : {FieldMode::kFrame, FieldMode::kTop, FieldMode::kBottom, FieldMode::kAlternate}) {
    if (text == to_string(m)) return m;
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
  if (key == "rate") {
    auto v = parse_number<double>(key, value);
    if (!v) return Unexpected(v.error());
    o.rate_hz = *v;
    return {};
  }
  if (key == "loop") {
    if (value != "0" && value != "1") {
      return make_error("camera URI: loop=" + std::string(value) + ": expected 0 or 1", "loop");
    }
    o.loop = value == "1";
    return {};
  }
  if (key == "format") {
    auto v = parse_format_choice(value);
    if (!v) return Unexpected(v.error());
    o.format = *v;
    return {};
  }
  if (key == "std" || key == "standard") {
    auto v = parse_standard(value);
    if (!v) return Unexpected(v.error());
    o.standard = *v;
    return {};
  }
  if (key == "field") {
    auto v = parse_field_mode(value);
    if (!v) return Unexpected(v.error());
    o.field = *v;
    return {};
  }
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
