#include "drivers/camera/sim_stream.hpp"

#include <cstring>

namespace fbpf::drivers::camera::sim_stream {

namespace {

constexpr std::uint8_t kMagic[4] = {'F', 'B', 'C', 'S'};

template <class T>
void put(std::uint8_t* out, std::size_t offset, T value) {
  std::memcpy(out + offset, &value, sizeof value);
}
template <class T>
T get(const std::uint8_t* in, std::size_t offset) {
  T value{};
  std::memcpy(&value, in + offset, sizeof value);
  return value;
}

}  // namespace

void encode(const Header& h, std::uint8_t (&out)[kHeaderBytes]) noexcept {
  std::memset(out, 0, kHeaderBytes);
  std::memcpy(out, kMagic, sizeof kMagic);
  put<std::uint16_t>(out, 4, kVersion);
  put<std::uint16_t>(out, 6, static_cast<std::uint16_t>(h.kind));
  put<std::uint32_t>(out, 8, static_cast<std::uint32_t>(h.width_px));
  put<std::uint32_t>(out, 12, static_cast<std::uint32_t>(h.height_px));
  put<std::uint32_t>(out, 16, static_cast<std::uint32_t>(h.stride_bytes));
  out[20] = static_cast<std::uint8_t>(h.field);
  put<std::int64_t>(out, 24, h.t_ns);
  put<std::uint64_t>(out, 32, h.sequence);
  put<std::uint32_t>(out, 40, h.payload_bytes);
}

const char* to_string(DecodeError error) {
  switch (error) {
    case DecodeError::kOk:
      return "ok";
    case DecodeError::kShort:
      return "short header";
    case DecodeError::kMagic:
      return "bad magic";
    case DecodeError::kBadVersion:
      return "unsupported version";
    case DecodeError::kKind:
      return "unknown message kind";
    case DecodeError::kSize:
      return "width or height out of 1..4096";
    case DecodeError::kStride:
      return "stride smaller than width or above 16384";
    case DecodeError::kField:
      return "unknown field code";
    case DecodeError::kPayload:
      return "payload size does not match stride * height";
    case DecodeError::kReserved:
      return "reserved bytes not zero";
  }
  return "?";
}

DecodeError decode(const std::uint8_t* in, std::size_t size, Header& out) noexcept {
  if (size < kHeaderBytes) return DecodeError::kShort;
  if (std::memcmp(in, kMagic, sizeof kMagic) != 0) return DecodeError::kMagic;
  if (get<std::uint16_t>(in, 4) != kVersion) return DecodeError::kBadVersion;
  const auto kind = get<std::uint16_t>(in, 6);
  if (kind != static_cast<std::uint16_t>(Kind::kFormat) &&
      kind != static_cast<std::uint16_t>(Kind::kFrame)) {
    return DecodeError::kKind;
  }
  const auto width = get<std::uint32_t>(in, 8);
  const auto height = get<std::uint32_t>(in, 12);
  const auto stride = get<std::uint32_t>(in, 16);
  if (width < 1 || height < 1 || width > kMaxSidePx || height > kMaxSidePx) {
    return DecodeError::kSize;
  }
  if (stride < width || stride > kMaxStrideBytes) return DecodeError::kStride;
  if (in[20] > static_cast<std::uint8_t>(Field::kBottom)) return DecodeError::kField;
  if (in[21] != 0 || in[22] != 0 || in[23] != 0 || get<std::uint32_t>(in, 44) != 0) {
    return DecodeError::kReserved;
  }
  const auto payload = get<std::uint32_t>(in, 40);
  const std::uint32_t expected =
      kind == static_cast<std::uint16_t>(Kind::kFormat) ? 0 : stride * height;
  if (payload != expected) return DecodeError::kPayload;
  out = Header{.kind = static_cast<Kind>(kind),
               .width_px = static_cast<int>(width),
               .height_px = static_cast<int>(height),
               .stride_bytes = static_cast<int>(stride),
               .field = static_cast<Field>(in[20]),
               .t_ns = get<std::int64_t>(in, 24),
               .sequence = get<std::uint64_t>(in, 32),
               .payload_bytes = payload};
  return DecodeError::kOk;
}

}  // namespace fbpf::drivers::camera::sim_stream
