#include "drivers/radio/log_param_client.hpp"

#include <string>

namespace fbpf::drivers::radio {

namespace {

const char* port_name(crtp::Port port) {
  return port == crtp::Port::kLog ? "log" : "param";
}

std::string firmware_error_text(std::uint8_t error) {
  return std::string(crtp::firmware_error_name(error)) + ": " + crtp::firmware_error_meaning(error);
}

// One control request and its [command, block, errno] reply.
Expected<void> log_control(Link& link, const crtp::Packet& request, const char* what,
                           const LogParamOptions& options) {
  const auto reply = request_reply(
      link, request,
      [&](const crtp::Packet& p) {
        const auto r = crtp::decode_log_control_reply(p);
        return r && crtp::is_reply_to(*r, request);
      },
      options.request);
  if (!reply) {
    return make_error(std::string("no reply to the log ") + what + " request");
  }
  const auto r = crtp::decode_log_control_reply(*reply);
  if (r->error != 0) {
    return make_error(std::string("log ") + what + " of block " + std::to_string(r->block) +
                      " refused: " + firmware_error_text(r->error));
  }
  return {};
}

}  // namespace

Expected<TocFetch> fetch_toc(Link& link, crtp::Port port, const TocCache* cache,
                             const LogParamOptions& options) {
  const auto info_reply = request_reply(
      link, crtp::encode_toc_info_request(port),
      [port](const crtp::Packet& p) { return crtp::decode_toc_info(p, port).has_value(); },
      options.request);
  if (!info_reply) {
    return make_error(std::string("no reply to the ") + port_name(port) + " TOC info request");
  }
  TocFetch out;
  out.info = *crtp::decode_toc_info(*info_reply, port);
  if (cache != nullptr) {
    if (auto cached = cache->load(port, out.info.crc); cached && cached->size() == out.info.count) {
      out.toc = std::move(*cached);
      out.from_cache = true;
      return out;
    }
  }
  std::vector<crtp::TocEntry> entries;
  entries.reserve(out.info.count);
  for (std::uint16_t id = 0; id < out.info.count; ++id) {
    const auto match = [port, id](const crtp::Packet& p) {
      if (crtp::is_toc_item_past_end(p, port)) {
        return true;
      }
      const auto item = crtp::decode_toc_item(p, port);
      return item && item->id == id;
    };
    std::optional<crtp::Packet> reply;
    for (int attempt = 0; attempt < options.item_attempts && !reply; ++attempt) {
      reply = request_reply(link, crtp::encode_toc_item_request(port, id), match, options.request);
      out.item_timeouts += reply ? 0 : 1;
    }
    if (!reply) {
      return make_error(std::string("the ") + port_name(port) + " TOC item " + std::to_string(id) +
                        " never came (" + std::to_string(options.item_attempts) + " timeouts)");
    }
    if (crtp::is_toc_item_past_end(*reply, port)) {
      return make_error(std::string("the ") + port_name(port) + " TOC ends at " +
                        std::to_string(id) + " items; its info said " +
                        std::to_string(out.info.count));
    }
    const auto item = crtp::decode_toc_item(*reply, port);
    entries.push_back({id, item->type, std::string(item->group), std::string(item->name)});
  }
  out.toc = crtp::Toc(out.info.crc, std::move(entries));
  if (cache != nullptr) {
    (void)cache->store(port, out.toc);
  }
  return out;
}

Expected<ParamRef> find_param(const crtp::Toc& toc, std::string_view name) {
  const crtp::TocEntry* entry = toc.find(name);
  if (entry == nullptr) {
    return make_error("no parameter " + std::string(name) + " in the TOC", std::string(name));
  }
  const auto type = crtp::decode_param_type(entry->type);
  if (!type) {
    return make_error("parameter " + std::string(name) + " has a type byte fbpf cannot read",
                      std::string(name));
  }
  return ParamRef{entry, *type};
}

Expected<crtp::ParamValue> read_param(Link& link, const ParamRef& param,
                                      const LogParamOptions& options) {
  const std::uint16_t id = param.entry->id;
  const auto reply = request_reply(
      link, crtp::encode_param_read(id),
      [id](const crtp::Packet& p) {
        const auto r = crtp::decode_param_read_reply(p);
        return r && r->id == id;
      },
      options.request);
  const std::string name = param.entry->full_name();
  if (!reply) {
    return make_error("no reply reading " + name, name);
  }
  const auto r = crtp::decode_param_read_reply(*reply);
  if (r->error != 0) {
    return make_error("reading " + name + " refused: " + firmware_error_text(r->error), name);
  }
  auto value = crtp::param_value_from_bytes(param.type.type, r->value);
  if (!value) {
    return make_error("the value of " + name + " came back too short", name);
  }
  return *value;
}

Expected<crtp::ParamValue> write_param(Link& link, const ParamRef& param, double value,
                                       const LogParamOptions& options) {
  const std::string name = param.entry->full_name();
  if (param.type.read_only) {
    return make_error(name + " is read-only", name);
  }
  const auto encoded = crtp::param_value_from_double(param.type.type, value);
  if (!encoded) {
    return make_error(std::to_string(value) + " does not fit " + name + " (" +
                          crtp::to_string(param.type.type) + ")",
                      name);
  }
  const std::uint16_t id = param.entry->id;
  const auto reply = request_reply(
      link, crtp::encode_param_write(id, *encoded),
      [id](const crtp::Packet& p) {
        const auto w = crtp::decode_param_write(p);
        return w && w->id == id;
      },
      options.request);
  if (!reply) {
    return make_error("no echo writing " + name, name);
  }
  const auto echo = crtp::decode_param_write(*reply);
  const crtp::WriteEchoCheck check = crtp::check_write_echo(id, *encoded, *echo);
  switch (check.result) {
    case crtp::WriteEcho::kConfirmed:
      return *encoded;
    case crtp::WriteEcho::kFirmwareError:
      return make_error("writing " + name + " refused: " + firmware_error_text(check.error), name);
    case crtp::WriteEcho::kMismatch:
      break;
  }
  return make_error("writing " + name + ": the echo does not match the value sent", name);
}

Expected<LogBlock> make_log_block(const crtp::Toc& toc, std::uint8_t id,
                                  std::span<const std::string> names) {
  LogBlock block;
  block.id = id;
  for (const std::string& name : names) {
    const crtp::TocEntry* entry = toc.find(name);
    if (entry == nullptr) {
      return make_error("no log variable " + name + " in the TOC", name);
    }
    const auto type = crtp::log_type_from_byte(entry->type);
    if (!type) {
      return make_error("log variable " + name + " has a type fbpf cannot read", name);
    }
    block.names.push_back(name);
    block.variables.push_back({entry->id, *type});
    block.types.push_back(*type);
  }
  if (crtp::log_block_bytes(block.variables) > crtp::kLogMaxValueBytes) {
    return make_error("the variables take " +
                      std::to_string(crtp::log_block_bytes(block.variables)) +
                      " bytes; one log block carries 26");
  }
  return block;
}

Expected<void> create_log_block(Link& link, const LogBlock& block, const LogParamOptions& options) {
  const std::span<const crtp::LogBlockVariable> all = block.variables;
  const std::size_t first = std::min(all.size(), crtp::kLogMaxVariablesPerPacket);
  const auto create = crtp::encode_log_create_block(block.id, all.first(first));
  if (!create) {
    return make_error("the log block does not fit a create request");
  }
  if (auto ok = log_control(link, *create, "create", options); !ok) {
    return ok;
  }
  // More than 9 variables (all one-byte ones) go on with append.
  for (std::size_t at = first; at < all.size(); at += crtp::kLogMaxVariablesPerPacket) {
    const auto append = crtp::encode_log_append_block(
        block.id, all.subspan(at, std::min(all.size() - at, crtp::kLogMaxVariablesPerPacket)));
    if (auto ok = log_control(link, *append, "append", options); !ok) {
      return ok;
    }
  }
  return {};
}

Expected<void> start_log_block(Link& link, std::uint8_t id, int period_ms,
                               const LogParamOptions& options) {
  return log_control(link, crtp::encode_log_start_block(id, crtp::log_period_units(period_ms)),
                     "start", options);
}

Expected<void> stop_log_block(Link& link, std::uint8_t id, const LogParamOptions& options) {
  return log_control(link, crtp::encode_log_stop_block(id), "stop", options);
}

Expected<void> delete_log_block(Link& link, std::uint8_t id, const LogParamOptions& options) {
  return log_control(link, crtp::encode_log_delete_block(id), "delete", options);
}

Expected<void> reset_log(Link& link, const LogParamOptions& options) {
  return log_control(link, crtp::encode_log_reset(), "reset", options);
}

}  // namespace fbpf::drivers::radio
