// libFuzzer target: every byte a command-socket peer can send goes through the line assembler
// and the request parser, and every reply the daemon could build from the result must be valid
// JSON that fbpfctl's reply parser reads back. Any input gives a request or an error; ASan/UBSan
// catch the rest.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>

#include "core/proto/command/command.hpp"
#include "core/proto/command/line_assembler.hpp"

namespace cmd = fbpf::core::proto::command;

namespace {

void check_line(std::string_view line) {
  auto request = cmd::parse_request(line);
  std::string reply;
  if (request) {
    // What fbpfctl would send for it parses back to the same request.
    const std::string again = cmd::encode_request(*request);
    auto reparsed = cmd::parse_request(std::string_view(again).substr(0, again.size() - 1));
    if (!reparsed || !(*reparsed == *request)) {
      std::abort();
    }
    reply = cmd::encode_ok(request->id);
  } else {
    // The error message may quote the peer's bytes: the reply must still be valid JSON.
    reply = cmd::encode_error(request.error().id, request.error().code,
                              request.error().message + std::string(line));
  }
  if (!cmd::parse_reply(std::string_view(reply).substr(0, reply.size() - 1))) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  cmd::LineAssembler lines(cmd::kMaxLineBytes);
  lines.feed(bytes, check_line, [] {});
  // The unterminated tail as one line too (a peer that never sends the newline).
  check_line(std::string_view(bytes.data(), bytes.size()));
  (void)cmd::parse_reply(std::string_view(bytes.data(), bytes.size()));
  return 0;
}
