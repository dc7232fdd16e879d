// libFuzzer target: the log and param decoders (TOC info and items, log control replies and
// requests, log data with the block's types, param replies, writes and set-by-name replies) read
// what a Crazyflie or a peer on UDP sends. Input: one type byte per value of a log block until
// a 0xFF, then a CRTP frame. Any input must give a value or a DecodeError; a decoded TOC item
// must encode back to a packet that decodes to the same item.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/param.hpp"
#include "core/proto/crtp/toc.hpp"

namespace crtp = fbpf::core::proto::crtp;

namespace {

void check_item_round_trip(const crtp::Packet& p, crtp::Port port) {
  const auto item = crtp::decode_toc_item(p, port);
  if (!item) {
    return;
  }
  const auto again = crtp::encode_toc_item_reply(port, *item);
  if (!again) {
    std::abort();  // it came in one packet, so it fits one
  }
  const auto back = crtp::decode_toc_item(*again, port);
  if (!back || back->id != item->id || back->type != item->type || back->group != item->group ||
      back->name != item->name) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::array<crtp::LogType, crtp::kLogMaxValueBytes> types{};
  std::size_t n_types = 0;
  std::size_t i = 0;
  for (; i < size && data[i] != 0xFF && n_types < types.size(); ++i) {
    if (auto t = crtp::log_type_from_byte(data[i])) {
      types[n_types++] = *t;
    }
  }
  if (i < size && data[i] == 0xFF) {
    ++i;
  }
  const auto packet = crtp::packet_from_frame(std::span(data + i, size - i));
  if (!packet) {
    return 0;
  }
  const crtp::Packet& p = *packet;
  for (crtp::Port port : {crtp::Port::kLog, crtp::Port::kParam}) {
    (void)crtp::decode_toc_info(p, port);
    (void)crtp::is_toc_item_past_end(p, port);
    check_item_round_trip(p, port);
  }
  if (auto reply = crtp::decode_log_control_reply(p)) {
    (void)crtp::firmware_error_name(reply->error);
    (void)crtp::firmware_error_meaning(reply->error);
  }
  if (auto request = crtp::decode_log_control_request(p)) {
    for (std::size_t v = 0; v < request->variable_bytes.size() / 3; ++v) {
      (void)crtp::log_request_variable(*request, v);
    }
  }
  if (auto log = crtp::decode_log_data(p)) {
    std::array<double, crtp::kLogMaxValueBytes> values{};
    (void)crtp::decode_log_values(*log, std::span(types.data(), n_types), values);
    crtp::LogTimestampUnwrapper unwrap;
    (void)unwrap.unwrap(log->timestamp_ms);
  }
  (void)crtp::decode_param_read_reply(p);
  (void)crtp::decode_param_read_request(p);
  if (auto write = crtp::decode_param_write(p)) {
    for (std::uint8_t t = 0; t < 0x10; ++t) {
      if (auto type = crtp::decode_param_type(t)) {
        if (auto value = crtp::param_value_from_bytes(type->type, write->value)) {
          (void)crtp::param_value_as_double(*value);
          (void)crtp::check_write_echo(write->id, *value, *write);
        }
      }
    }
  }
  (void)crtp::decode_param_set_by_name_reply(p);
  return 0;
}
