#include "core/proto/command/command.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/proto/command/line_assembler.hpp"

namespace cmd = fbpf::core::proto::command;
using nlohmann::json;

namespace {

cmd::Request parse_ok(std::string_view line) {
  auto request = cmd::parse_request(line);
  EXPECT_TRUE(request.has_value()) << line << ": " << (request ? "" : request.error().message);
  return request ? *request : cmd::Request{};
}

cmd::RequestError parse_fail(std::string_view line) {
  auto request = cmd::parse_request(line);
  EXPECT_FALSE(request.has_value()) << line;
  return request ? cmd::RequestError{} : request.error();
}

}  // namespace

TEST(CommandProtocol, ParsesEveryCommand) {
  EXPECT_EQ(parse_ok(R"({"id":1,"cmd":"status"})").kind, cmd::CommandKind::kStatus);
  const cmd::Request takeoff = parse_ok(R"({"id":2,"cmd":"takeoff","height":0.8})");
  EXPECT_EQ(takeoff.kind, cmd::CommandKind::kTakeOff);
  EXPECT_EQ(takeoff.id, 2U);
  ASSERT_TRUE(takeoff.height_m.has_value());
  EXPECT_DOUBLE_EQ(*takeoff.height_m, 0.8);
  EXPECT_FALSE(parse_ok(R"({"id":3,"cmd":"takeoff"})").height_m.has_value());
  const cmd::Request go = parse_ok(R"({"id":4,"cmd":"goto","x":3.5,"y":-1,"z":0.7})");
  EXPECT_DOUBLE_EQ(go.x_m, 3.5);
  EXPECT_DOUBLE_EQ(go.y_m, -1.0);
  ASSERT_TRUE(go.z_m.has_value());
  EXPECT_DOUBLE_EQ(*go.z_m, 0.7);
  EXPECT_EQ(parse_ok(R"({"id":5,"cmd":"watch","rate_hz":100})").rate_hz, 100.0);
  EXPECT_EQ(parse_ok(R"({"id":5,"cmd":"watch"})").rate_hz, cmd::kDefaultWatchRateHz);
  EXPECT_EQ(parse_ok(R"({"id":6,"cmd":"get"})").key, "");
  EXPECT_EQ(parse_ok(R"({"id":6,"cmd":"get","key":"fbpf.lambda"})").key, "fbpf.lambda");
  const cmd::Request set = parse_ok(R"({"id":7,"cmd":"set","key":"fbpf.lambda","value":0.3})");
  EXPECT_EQ(set.value, cmd::ParamValue(0.3));
  EXPECT_EQ(parse_ok(R"({"id":7,"cmd":"set","key":"k","value":true})").value,
            cmd::ParamValue(true));
  EXPECT_EQ(parse_ok(R"({"id":7,"cmd":"set","key":"k","value":"grid"})").value,
            cmd::ParamValue(std::string("grid")));
  EXPECT_EQ(parse_ok(R"({"id":8,"cmd":"profile","action":"start"})").profile,
            cmd::ProfileAction::kStart);
  EXPECT_EQ(parse_ok(R"({"id":8,"cmd":"profile","action":"start","dir":"/var/tmp/p"})").profile_dir,
            "/var/tmp/p");
  for (const char* simple : {"hold", "land", "stop", "version"}) {
    const std::string line = std::string(R"({"id":9,"cmd":")") + simple + "\"}";
    EXPECT_EQ(cmd::command_name(parse_ok(line).kind), simple);
  }
  // A trailing carriage return (telnet, socat CRLF) is fine.
  EXPECT_EQ(parse_ok("{\"id\":1,\"cmd\":\"status\"}\r").kind, cmd::CommandKind::kStatus);
}

TEST(CommandProtocol, RefusesWithTheRightCodeAndKeepsTheId) {
  struct Case {
    const char* line;
    cmd::ErrorCode code;
    bool has_id;
  };
  const std::vector<Case> cases = {
      {"", cmd::ErrorCode::kBadJson, false},
      {"not json", cmd::ErrorCode::kBadJson, false},
      {"[1,2]", cmd::ErrorCode::kBadJson, false},
      {R"({"id":1,"cmd":"status")", cmd::ErrorCode::kBadJson, false},
      {"{\"id\":1,\"cmd\":\"st\xff\"}", cmd::ErrorCode::kBadJson, false},
      {R"({"cmd":"status"})", cmd::ErrorCode::kBadRequest, false},
      {R"({"id":-1,"cmd":"status"})", cmd::ErrorCode::kBadRequest, false},
      {R"({"id":1.5,"cmd":"status"})", cmd::ErrorCode::kBadRequest, false},
      {R"({"id":"1","cmd":"status"})", cmd::ErrorCode::kBadRequest, false},
      {R"({"id":9007199254740993,"cmd":"status"})", cmd::ErrorCode::kBadRequest, false},
      {R"({"id":1})", cmd::ErrorCode::kBadRequest, true},
      {R"({"id":1,"cmd":7})", cmd::ErrorCode::kBadRequest, true},
      {R"({"id":1,"cmd":"fly"})", cmd::ErrorCode::kUnknownCommand, true},
      {R"({"id":1,"cmd":"status","verbose":true})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"goto","x":1})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"goto","x":"1","y":2})", cmd::ErrorCode::kBadArgument, true},
      // Numbers beyond double range are a JSON parse error (nlohmann refuses them).
      {R"({"id":1,"cmd":"goto","x":1e999,"y":2})", cmd::ErrorCode::kBadJson, false},
      {R"({"id":1,"cmd":"takeoff","height":0})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"takeoff","height":-1})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"watch","rate_hz":0})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"watch","rate_hz":101})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"set","value":1})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"set","key":"k"})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"set","key":"k","value":[1]})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"set","key":"k","value":null})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"get","key":3})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"profile"})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"profile","action":"pause"})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"profile","action":"start","dir":"rel/dir"})", cmd::ErrorCode::kBadArgument,
       true},
      {R"({"id":1,"cmd":"profile","action":"start","dir":""})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"profile","action":"start","dir":7})", cmd::ErrorCode::kBadArgument, true},
      {R"({"id":1,"cmd":"profile","action":"stop","dir":"/tmp/p"})", cmd::ErrorCode::kBadArgument,
       true},
  };
  for (const Case& c : cases) {
    const cmd::RequestError error = parse_fail(c.line);
    EXPECT_EQ(error.code, c.code) << c.line << ": " << error.message;
    EXPECT_EQ(error.id.has_value(), c.has_id) << c.line;
    EXPECT_FALSE(error.message.empty()) << c.line;
  }
  // The message names the offending field.
  EXPECT_NE(parse_fail(R"({"id":1,"cmd":"status","verbose":true})").message.find("verbose"),
            std::string::npos);
  EXPECT_NE(parse_fail(R"({"id":1,"cmd":"goto","x":1})").message.find("\"y\""), std::string::npos);
}

TEST(CommandProtocol, RefusesDeepNestingAndLongLinesBeforeParsing) {
  const std::string deep = std::string(R"({"id":1,"cmd":"set","key":"k","value":)") +
                           std::string(100000, '[') + std::string(100000, ']') + "}";
  EXPECT_EQ(parse_fail(deep).code, cmd::ErrorCode::kLineTooLong);
  const std::string nested = std::string(R"({"id":1,"cmd":"set","key":"k","value":)") +
                             std::string(20, '[') + std::string(20, ']') + "}";
  EXPECT_EQ(parse_fail(nested).code, cmd::ErrorCode::kBadJson);
  // Brackets inside strings do not count.
  EXPECT_EQ(cmd::json_depth(R"({"a":"[[[[[[[[[[[[\"[[["})", 8), 1);
  EXPECT_EQ(cmd::json_depth("[[[]]]", 8), 3);
  EXPECT_EQ(cmd::json_depth("[[[]]]", 2), 3);
}

TEST(CommandProtocol, RequestsRoundTrip) {
  std::vector<cmd::Request> requests(6);
  requests[0].kind = cmd::CommandKind::kGoTo;
  requests[0].id = 42;
  requests[0].x_m = 3.5;
  requests[0].y_m = 1.25;
  requests[0].z_m = 0.75;
  requests[1].kind = cmd::CommandKind::kTakeOff;
  requests[1].height_m = 1.0;
  requests[2].kind = cmd::CommandKind::kSet;
  requests[2].key = "fbpf.lambda";
  requests[2].value = 0.45;
  requests[3].kind = cmd::CommandKind::kWatch;
  requests[3].rate_hz = 25.0;
  requests[4].kind = cmd::CommandKind::kProfile;
  requests[4].profile = cmd::ProfileAction::kStart;
  requests[4].profile_dir = "/tmp/fbpf profile";
  requests[5].kind = cmd::CommandKind::kGet;
  requests[5].id = cmd::kMaxId;
  for (const cmd::Request& request : requests) {
    const std::string line = cmd::encode_request(request);
    ASSERT_FALSE(line.empty());
    EXPECT_EQ(line.back(), '\n');
    EXPECT_EQ(line.find('\n'), line.size() - 1);
    EXPECT_EQ(parse_ok(std::string_view(line).substr(0, line.size() - 1)), request) << line;
  }
}

TEST(CommandProtocol, RepliesCarryIdOkAndError) {
  const std::string ok = cmd::encode_ok(7, json{{"state", "hover"}, {"ok", "ignored"}});
  const json ok_json = json::parse(ok);
  EXPECT_EQ(ok_json["id"], 7);
  EXPECT_EQ(ok_json["ok"], true);
  EXPECT_EQ(ok_json["state"], "hover");

  const std::string bad =
      cmd::encode_error(std::nullopt, cmd::ErrorCode::kBadJson, "quote: \xff\xfe end");
  const json bad_json = json::parse(bad);  // valid UTF-8 although the message was not
  EXPECT_TRUE(bad_json["id"].is_null());
  EXPECT_EQ(bad_json["ok"], false);
  EXPECT_EQ(bad_json["error"]["code"], "bad_json");

  auto reply = cmd::parse_reply(cmd::encode_error(3, cmd::ErrorCode::kForbidden, "not in group"));
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->id, std::optional<std::uint64_t>(3));
  EXPECT_FALSE(reply->ok);
  EXPECT_EQ(reply->code, cmd::ErrorCode::kForbidden);
  EXPECT_EQ(reply->message, "not in group");

  auto event = cmd::parse_reply(cmd::encode_event(9, "telemetry", json{{"x", 1.0}}));
  ASSERT_TRUE(event.has_value());
  EXPECT_EQ(event->body["event"], "telemetry");
  EXPECT_FALSE(cmd::parse_reply("{\"id\":1}").has_value());
  EXPECT_FALSE(cmd::parse_reply("[]").has_value());
  EXPECT_FALSE(cmd::parse_reply(R"({"id":1,"ok":false})").has_value());
}

TEST(CommandProtocol, NamesRoundTripAndMutatingIsExactlyTheFlightAndSetCommands) {
  for (int i = 0; i < cmd::kErrorCodeCount; ++i) {
    const auto code = static_cast<cmd::ErrorCode>(i);
    EXPECT_EQ(cmd::error_code_from_name(cmd::error_code_name(code)), code);
  }
  std::vector<std::string> mutating;
  for (int i = 0; i < cmd::kCommandKindCount; ++i) {
    const auto kind = static_cast<cmd::CommandKind>(i);
    EXPECT_EQ(cmd::command_from_name(cmd::command_name(kind)), kind);
    if (cmd::is_mutating(kind)) {
      mutating.emplace_back(cmd::command_name(kind));
    }
  }
  EXPECT_EQ(mutating, (std::vector<std::string>{"takeoff", "goto", "hold", "land", "stop", "set",
                                                "profile"}));
}

TEST(LineAssembler, SplitsAcrossReadsAndSkipsOversizedLinesOnce) {
  cmd::LineAssembler lines(8);
  std::vector<std::string> got;
  int overflows = 0;
  auto on_line = [&](std::string_view line) { got.emplace_back(line); };
  auto on_overflow = [&] { ++overflows; };
  const std::string stream = "ab\ncd";
  lines.feed(stream, on_line, on_overflow);
  EXPECT_EQ(got, (std::vector<std::string>{"ab"}));
  EXPECT_EQ(lines.pending_bytes(), 2U);
  const std::string rest = "e\n0123456789abcdef\nok\n\n";
  lines.feed(rest, on_line, on_overflow);
  EXPECT_EQ(got, (std::vector<std::string>{"ab", "cde", "ok", ""}));
  EXPECT_EQ(overflows, 1);
  EXPECT_EQ(lines.overflows(), 1U);
  // Exactly the limit is fine.
  const std::string exact = "12345678\n";
  lines.feed(exact, on_line, on_overflow);
  EXPECT_EQ(got.back(), "12345678");
  EXPECT_EQ(overflows, 1);
  // An oversized line split across reads still overflows once.
  lines.feed(std::string(20, 'x'), on_line, on_overflow);
  EXPECT_TRUE(lines.skipping());
  lines.feed(std::string(20, 'y') + "\nz\n", on_line, on_overflow);
  EXPECT_EQ(overflows, 2);
  EXPECT_EQ(got.back(), "z");
}
