#include "core/proto/command/command.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "core/common/enum_names.hpp"

namespace fbpf::core::proto::command {

namespace {

using nlohmann::json;

constexpr std::array<std::string_view, kErrorCodeCount> kErrorNames = {
    "bad_json", "bad_request", "unknown_command",  "bad_argument", "line_too_long", "forbidden",
    "rejected", "unknown_key", "too_many_clients", "idle",         "unavailable",   "internal",
};

constexpr std::array<std::string_view, kCommandKindCount> kCommandNames = {
    "status", "watch", "takeoff", "goto",    "hold",    "land",
    "stop",   "get",   "set",     "version", "profile",
};

// Per command, in CommandKind's order: whether it changes what the vehicle or the daemon does.
constexpr std::array<bool, kCommandKindCount> kMutating = {
    false, false, true, true, true, true, true, false, true, false, true,
};

constexpr std::array<std::string_view, 3> kProfileActions = {"start", "stop", "report"};

// Serialises without ever throwing: strings that are not UTF-8 are repaired (U+FFFD).
std::string dump_line(const json& value) {
  std::string out = value.dump(-1, ' ', false, json::error_handler_t::replace);
  out.push_back('\n');
  return out;
}

Unexpected<RequestError> fail(std::optional<std::uint64_t> id, ErrorCode code,
                              std::string message) {
  return Unexpected<RequestError>(RequestError{id, code, std::move(message)});
}

// The fields each command takes, besides "id" and "cmd".
struct Fields {
  std::array<std::string_view, 3> names{};
  std::size_t count = 0;
};
// In CommandKind's order: status, watch, takeoff, goto, hold, land, stop, get, set, version,
// profile.
constexpr std::array<Fields, kCommandKindCount> kFields = {{
    {},
    {{"rate_hz"}, 1},
    {{"height"}, 1},
    {{"x", "y", "z"}, 3},
    {},
    {},
    {},
    {{"key"}, 1},
    {{"key", "value"}, 2},
    {},
    {{"action", "dir"}, 2},
}};
Fields fields_of(CommandKind kind) {
  return kFields.at(static_cast<std::size_t>(kind));
}

// A finite JSON number (integers too) from `object[name]`; absent gives nullopt.
Expected<std::optional<double>, RequestError> number_field(const json& object,
                                                           std::string_view name,
                                                           std::uint64_t id) {
  const auto it = object.find(name);
  if (it == object.end()) {
    return std::optional<double>{};
  }
  if (!it->is_number()) {
    return fail(id, ErrorCode::kBadArgument, "\"" + std::string(name) + "\" must be a number");
  }
  const double value = it->get<double>();
  if (!std::isfinite(value)) {
    return fail(id, ErrorCode::kBadArgument, "\"" + std::string(name) + "\" must be finite");
  }
  return std::optional<double>{value};
}

Expected<std::optional<std::string>, RequestError> string_field(const json& object,
                                                                std::string_view name,
                                                                std::uint64_t id) {
  const auto it = object.find(name);
  if (it == object.end()) {
    return std::optional<std::string>{};
  }
  if (!it->is_string()) {
    return fail(id, ErrorCode::kBadArgument, "\"" + std::string(name) + "\" must be a string");
  }
  return std::optional<std::string>{it->get<std::string>()};
}

// Fills the command's arguments from `object`; the field names were checked already.
Expected<void, RequestError> read_arguments(const json& object, Request& request) {
  const std::uint64_t id = request.id;
  auto required_number = [&](std::string_view name, double& out) -> Expected<void, RequestError> {
    auto value = number_field(object, name, id);
    if (!value) {
      return Unexpected<RequestError>(value.error());
    }
    if (!value->has_value()) {
      return fail(id, ErrorCode::kBadArgument, "\"" + std::string(name) + "\" is required");
    }
    out = **value;
    return {};
  };
  switch (request.kind) {
    case CommandKind::kTakeOff: {
      auto height = number_field(object, "height", id);
      if (!height) {
        return Unexpected<RequestError>(height.error());
      }
      if (height->has_value() && **height <= 0.0) {
        return fail(id, ErrorCode::kBadArgument, "\"height\" must be above 0 m");
      }
      request.height_m = *height;
      return {};
    }
    case CommandKind::kGoTo: {
      if (auto x = required_number("x", request.x_m); !x) {
        return x;
      }
      if (auto y = required_number("y", request.y_m); !y) {
        return y;
      }
      auto z = number_field(object, "z", id);
      if (!z) {
        return Unexpected<RequestError>(z.error());
      }
      request.z_m = *z;
      return {};
    }
    case CommandKind::kWatch: {
      auto rate = number_field(object, "rate_hz", id);
      if (!rate) {
        return Unexpected<RequestError>(rate.error());
      }
      if (rate->has_value()) {
        if (!(**rate > 0.0 && **rate <= kMaxWatchRateHz)) {
          return fail(id, ErrorCode::kBadArgument, "\"rate_hz\" must be in (0, 100]");
        }
        request.rate_hz = **rate;
      }
      return {};
    }
    case CommandKind::kGet:
    case CommandKind::kSet: {
      auto key = string_field(object, "key", id);
      if (!key) {
        return Unexpected<RequestError>(key.error());
      }
      if (key->has_value()) {
        request.key = **key;
      } else if (request.kind == CommandKind::kSet) {
        return fail(id, ErrorCode::kBadArgument, "\"key\" is required");
      }
      if (request.kind == CommandKind::kGet) {
        return {};
      }
      const auto value = object.find("value");
      if (value == object.end()) {
        return fail(id, ErrorCode::kBadArgument, "\"value\" is required");
      }
      if (value->is_boolean()) {
        request.value = value->get<bool>();
      } else if (value->is_string()) {
        request.value = value->get<std::string>();
      } else if (value->is_number() && std::isfinite(value->get<double>())) {
        request.value = value->get<double>();
      } else {
        return fail(id, ErrorCode::kBadArgument,
                    "\"value\" must be a finite number, a boolean or a string");
      }
      return {};
    }
    case CommandKind::kProfile: {
      auto action = string_field(object, "action", id);
      if (!action) {
        return Unexpected<RequestError>(action.error());
      }
      if (!action->has_value()) {
        return fail(id, ErrorCode::kBadArgument, "\"action\" is required (start, stop or report)");
      }
      if (auto profile = enum_from_name<ProfileAction>(kProfileActions, **action)) {
        request.profile = *profile;
        auto dir = string_field(object, "dir", id);
        if (!dir) {
          return Unexpected<RequestError>(dir.error());
        }
        if (dir->has_value()) {
          if (request.profile != ProfileAction::kStart) {
            return fail(id, ErrorCode::kBadArgument, "\"dir\" is for profile start only");
          }
          if ((*dir)->empty() || (**dir)[0] != '/' || (*dir)->find('\0') != std::string::npos) {
            return fail(id, ErrorCode::kBadArgument,
                        "\"dir\" must be an absolute path, not \"" + **dir + "\"");
          }
          request.profile_dir = **dir;
        }
        return {};
      }
      return fail(id, ErrorCode::kBadArgument,
                  "\"action\" must be start, stop or report, not \"" + **action + "\"");
    }
    case CommandKind::kStatus:
    case CommandKind::kHold:
    case CommandKind::kLand:
    case CommandKind::kStop:
    case CommandKind::kVersion:
      break;
  }
  return {};
}

std::optional<std::uint64_t> id_of(const json& object) {
  const auto it = object.find("id");
  if (it == object.end() || !it->is_number_unsigned()) {
    return std::nullopt;
  }
  const auto id = it->get<std::uint64_t>();
  if (id > kMaxId) {
    return std::nullopt;
  }
  return id;
}

}  // namespace

std::string_view error_code_name(ErrorCode code) {
  return kErrorNames.at(static_cast<std::size_t>(code));
}

std::optional<ErrorCode> error_code_from_name(std::string_view name) {
  return enum_from_name<ErrorCode>(kErrorNames, name);
}

std::string_view command_name(CommandKind kind) {
  return kCommandNames.at(static_cast<std::size_t>(kind));
}

std::optional<CommandKind> command_from_name(std::string_view name) {
  return enum_from_name<CommandKind>(kCommandNames, name);
}

bool is_mutating(CommandKind kind) {
  return kMutating.at(static_cast<std::size_t>(kind));
}

int json_depth(std::string_view text, int limit) {
  int depth = 0;
  int deepest = 0;
  bool in_string = false;
  bool escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > deepest) {
        deepest = depth;
        if (deepest > limit) {
          return limit + 1;
        }
      }
    } else if ((c == '}' || c == ']') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

Expected<Request, RequestError> parse_request(std::string_view line) {
  if (!line.empty() && line.back() == '\r') {
    line.remove_suffix(1);
  }
  if (line.size() > kMaxLineBytes) {
    return fail(std::nullopt, ErrorCode::kLineTooLong,
                "request longer than " + std::to_string(kMaxLineBytes) + " bytes");
  }
  if (json_depth(line, kMaxDepth) > kMaxDepth) {
    return fail(std::nullopt, ErrorCode::kBadJson,
                "nested deeper than " + std::to_string(kMaxDepth) + " levels");
  }
  const json object = json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (object.is_discarded()) {
    return fail(std::nullopt, ErrorCode::kBadJson, "not valid JSON (or not UTF-8)");
  }
  if (!object.is_object()) {
    return fail(std::nullopt, ErrorCode::kBadJson, "a request is a JSON object");
  }
  const std::optional<std::uint64_t> id = id_of(object);
  if (!id) {
    return fail(std::nullopt, ErrorCode::kBadRequest, "\"id\" must be an integer from 0 to 2^53");
  }
  const auto cmd = object.find("cmd");
  if (cmd == object.end() || !cmd->is_string()) {
    return fail(id, ErrorCode::kBadRequest, "\"cmd\" must be a string naming a command");
  }
  const auto& name = cmd->get_ref<const std::string&>();
  const std::optional<CommandKind> kind = command_from_name(name);
  if (!kind) {
    return fail(id, ErrorCode::kUnknownCommand, "unknown command \"" + name + "\"");
  }
  Request request;
  request.id = *id;
  request.kind = *kind;
  const Fields fields = fields_of(*kind);
  for (const auto& [key, value] : object.items()) {
    if (key == "id" || key == "cmd") {
      continue;
    }
    bool known = false;
    for (std::size_t i = 0; i < fields.count; ++i) {
      known = known || fields.names[i] == key;
    }
    if (!known) {
      return fail(id, ErrorCode::kBadArgument, name + " takes no argument \"" + key + "\"");
    }
  }
  if (auto read = read_arguments(object, request); !read) {
    return Unexpected<RequestError>(read.error());
  }
  return request;
}

std::string encode_request(const Request& request) {
  json out = {{"id", request.id}, {"cmd", std::string(command_name(request.kind))}};
  switch (request.kind) {
    case CommandKind::kTakeOff:
      if (request.height_m) {
        out["height"] = *request.height_m;
      }
      break;
    case CommandKind::kGoTo:
      out["x"] = request.x_m;
      out["y"] = request.y_m;
      if (request.z_m) {
        out["z"] = *request.z_m;
      }
      break;
    case CommandKind::kWatch:
      out["rate_hz"] = request.rate_hz;
      break;
    case CommandKind::kGet:
      if (!request.key.empty()) {
        out["key"] = request.key;
      }
      break;
    case CommandKind::kSet:
      out["key"] = request.key;
      std::visit([&](const auto& v) { out["value"] = v; }, request.value);
      break;
    case CommandKind::kProfile:
      out["action"] = std::string(kProfileActions.at(static_cast<std::size_t>(request.profile)));
      if (!request.profile_dir.empty()) {
        out["dir"] = request.profile_dir;
      }
      break;
    case CommandKind::kStatus:
    case CommandKind::kHold:
    case CommandKind::kLand:
    case CommandKind::kStop:
    case CommandKind::kVersion:
      break;
  }
  return dump_line(out);
}

std::string encode_ok(std::uint64_t id, const json& body) {
  json out = body.is_object() ? body : json::object();
  out["id"] = id;
  out["ok"] = true;
  return dump_line(out);
}

std::string encode_error(std::optional<std::uint64_t> id, ErrorCode code,
                         std::string_view message) {
  json out = json::object();
  out["id"] = id ? json(*id) : json(nullptr);
  out["ok"] = false;
  out["error"] = {{"code", std::string(error_code_name(code))}, {"message", std::string(message)}};
  return dump_line(out);
}

std::string encode_event(std::uint64_t id, std::string_view kind, const json& body) {
  json out = body.is_object() ? body : json::object();
  out["id"] = id;
  out["event"] = std::string(kind);
  return dump_line(out);
}

Expected<Reply> parse_reply(std::string_view line) {
  if (!line.empty() && line.back() == '\r') {
    line.remove_suffix(1);
  }
  if (json_depth(line, 2 * kMaxDepth) > 2 * kMaxDepth) {
    return make_error("reply nested too deep");
  }
  json object = json::parse(line, nullptr, /*allow_exceptions=*/false);
  if (object.is_discarded() || !object.is_object()) {
    return make_error("reply is not a JSON object");
  }
  Reply reply;
  reply.id = id_of(object);
  const auto ok = object.find("ok");
  if (ok != object.end()) {
    if (!ok->is_boolean()) {
      return make_error("reply's \"ok\" is not a boolean");
    }
    reply.ok = ok->get<bool>();
  } else if (!object.contains("event")) {
    return make_error("reply has neither \"ok\" nor \"event\"");
  }
  if (ok != object.end() && !reply.ok) {
    const auto error = object.find("error");
    if (error == object.end() || !error->is_object()) {
      return make_error("error reply without an \"error\" object");
    }
    const auto code = error->find("code");
    const auto message = error->find("message");
    if (code != error->end() && code->is_string()) {
      reply.code_name = code->get<std::string>();
      reply.code = error_code_from_name(reply.code_name);
    }
    if (message != error->end() && message->is_string()) {
      reply.message = message->get<std::string>();
    }
  }
  reply.body = std::move(object);
  return reply;
}

}  // namespace fbpf::core::proto::command
