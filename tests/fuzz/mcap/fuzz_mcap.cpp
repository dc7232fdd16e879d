// libFuzzer target: the flight log's MCAP reader (core/log/mcap_reader.hpp), which `fbpf log`
// runs on files from anywhere. Any input must give a file or an error; what it gives must hold
// the reader's rules, checked here:
// - accepted: every message is on a channel read before it, every channel's schema is 0 or read,
//   a complete file has no end note and an incomplete one says where it ends; written again by
//   McapWriter, the messages read back the same;
// - refused: the error says what was wrong.
// ASan/UBSan catch the rest.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>

#include "core/log/mcap_reader.hpp"
#include "core/log/mcap_writer.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace fbpf::core::log;  // NOLINT(google-build-using-namespace)
  const auto file = read_mcap({data, size});
  if (!file) {
    check(!file.error().message.empty());
    return 0;
  }
  check(file->complete == file->end_note.empty());
  check(file->data_bytes <= size);
  for (const McapChannel& c : file->channels) {
    bool found = c.schema_id == 0;
    for (const McapSchema& s : file->schemas) {
      found = found || s.id == c.schema_id;
    }
    check(found);
  }
  McapWriter w({.library = "fuzz"});
  std::map<std::uint16_t, std::uint16_t> ids;
  for (const McapChannel& c : file->channels) {
    ids[c.id] = w.add_channel(0, c.topic, c.message_encoding, c.metadata);
  }
  for (const McapMessage& m : file->messages) {
    check(file->channel(m.channel_id) != nullptr);
    w.add_message(ids.at(m.channel_id), m.log_time_ns, m.publish_time_ns, m.data);
  }
  w.finish();
  const auto again = read_mcap(w.pending());
  check(again.has_value() && again->complete);
  check(again->messages.size() == file->messages.size());
  for (std::size_t i = 0; i < again->messages.size(); ++i) {
    check(again->messages[i].data == file->messages[i].data);
    check(again->messages[i].log_time_ns == file->messages[i].log_time_ns);
  }
  return 0;
}
