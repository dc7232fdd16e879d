#include "core/sim/log_param_service.hpp"

#include <algorithm>
#include <cstring>

#include "core/proto/crtp/toc.hpp"

namespace fbpf::core::sim {

namespace {

using crtp::LogType;
using crtp::Port;

constexpr std::uint8_t kCore = crtp::kParamCoreBit;
constexpr std::uint8_t kReadOnly = crtp::kParamReadOnlyBit;
constexpr std::uint8_t kPersistent = crtp::kParamExtendedBit;  // PARAM_PERSISTENT sets it
constexpr auto kU8 = static_cast<std::uint8_t>(crtp::ParamType::kUint8);
constexpr auto kU16 = static_cast<std::uint8_t>(crtp::ParamType::kUint16);
constexpr auto kU32 = static_cast<std::uint8_t>(crtp::ParamType::kUint32);
constexpr auto kF32 = static_cast<std::uint8_t>(crtp::ParamType::kFloat);
constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::uint8_t kTypeNibble = 0x0F;

std::uint32_t chain_crc(std::uint32_t crc, std::uint8_t type, std::string_view group,
                        std::string_view name) {
  std::array<std::uint8_t, 5> head{};
  std::memcpy(head.data(), &crc, sizeof crc);
  head[4] = type;
  crc = crc32(head, crc);
  crc = crc32({reinterpret_cast<const std::uint8_t*>(group.data()), group.size()}, crc);
  return crc32({reinterpret_cast<const std::uint8_t*>(name.data()), name.size()}, crc);
}

// "group.name" → index in `items`, or nothing.
template <class Items>
std::optional<std::size_t> find(const Items& items, std::string_view full_name) {
  const auto dot = full_name.find('.');
  if (dot == std::string_view::npos) {
    return std::nullopt;
  }
  const std::string_view group = full_name.substr(0, dot);
  const std::string_view name = full_name.substr(dot + 1);
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].group == group && items[i].name == name) {
      return i;
    }
  }
  return std::nullopt;
}

}  // namespace

std::vector<SimLogVariable> crazyflie_log_variables() {
  // Names and types as the firmware declares them (pm_stm32f4.c, estimator.c / stabilizer.c,
  // supervisor.c); a fully charged 1S LiPo at rest.
  return {
      {"pm", "vbat", LogType::kFloat, 4.2},
      {"pm", "vbatMV", LogType::kUint16, 4200},
      {"pm", "state", LogType::kInt8, 0},
      {"pm", "batteryLevel", LogType::kUint8, 100},
      {"stabilizer", "roll", LogType::kFloat, 0},
      {"stabilizer", "pitch", LogType::kFloat, 0},
      {"stabilizer", "yaw", LogType::kFloat, 0},
      {"stabilizer", "thrust", LogType::kFloat, 0},
      {"stateEstimate", "x", LogType::kFloat, 0},
      {"stateEstimate", "y", LogType::kFloat, 0},
      {"stateEstimate", "z", LogType::kFloat, 0},
      {"stateEstimate", "vx", LogType::kFloat, 0},
      {"stateEstimate", "vy", LogType::kFloat, 0},
      {"stateEstimate", "vz", LogType::kFloat, 0},
      {"stateEstimate", "roll", LogType::kFloat, 0},
      {"stateEstimate", "pitch", LogType::kFloat, 0},
      {"stateEstimate", "yaw", LogType::kFloat, 0},
      {"supervisor", "info", LogType::kUint16, 0},
  };
}

std::vector<SimParam> crazyflie_params() {
  // Types as the firmware declares them (firmware's version info is read-only; pm's thresholds
  // persistent, platform_defaults.h values; locSrv's defaults from crtp_localization_service.c).
  return {
      {"firmware", "revision0", kU32 | kCore | kReadOnly, 0},
      {"firmware", "modified", kU8 | kCore | kReadOnly, 0},
      {"locSrv", "extPosStdDev", kF32 | kCore, 0.01},
      {"locSrv", "extQuatStdDev", kF32 | kCore, 4.5e-3},
      {"pm", "lowVoltage", kF32 | kCore | kPersistent, 3.2},
      {"pm", "criticalLowVoltage", kF32 | kCore | kPersistent, 3.0},
      {"stabilizer", "estimator", kU8 | kCore, 0},
      {"stabilizer", "controller", kU8 | kCore, 0},
      {"stabilizer", "stop", kU8 | kCore, 0},
      {"supervisor", "landedTimeout", kU16 | kPersistent, 3000},
  };
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  crc = ~crc;
  for (std::uint8_t b : bytes) {
    crc ^= b;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return ~crc;
}

LogParamService::LogParamService(std::vector<SimLogVariable> log, std::vector<SimParam> params)
    : log_(std::move(log)), params_(std::move(params)) {
  for (const SimLogVariable& v : log_) {
    log_crc_ = chain_crc(log_crc_, static_cast<std::uint8_t>(v.type), v.group, v.name);
  }
  for (const SimParam& p : params_) {
    param_crc_ = chain_crc(param_crc_, p.type_byte, p.group, p.name);
  }
}

std::optional<crtp::Packet> LogParamService::handle(const crtp::Packet& in, std::int64_t t_ns) {
  if (in.is(Port::kLog, crtp::kTocChannel)) {
    return toc(in, Port::kLog);
  }
  if (in.is(Port::kLog, crtp::kLogControlChannel)) {
    return log_control(in, t_ns);
  }
  if (in.is(Port::kParam, crtp::kTocChannel)) {
    return toc(in, Port::kParam);
  }
  if (in.is(Port::kParam, crtp::kParamReadChannel)) {
    return param_read(in);
  }
  if (in.is(Port::kParam, crtp::kParamWriteChannel)) {
    return param_write(in);
  }
  if (in.is(Port::kParam, crtp::kParamMiscChannel)) {
    return param_set_by_name(in);
  }
  return std::nullopt;
}

std::optional<crtp::Packet> LogParamService::toc(const crtp::Packet& in, Port port) const {
  const bool log = port == Port::kLog;
  const std::size_t count = log ? log_.size() : params_.size();
  if (in.size >= 1 && in.data[0] == crtp::kTocCmdInfoV2) {
    return crtp::encode_toc_info_reply(
        port, {.count = static_cast<std::uint16_t>(count),
               .crc = log ? log_crc_ : param_crc_,
               .max_blocks = log ? static_cast<std::uint8_t>(kMaxBlocks) : std::uint8_t{0},
               .max_ops = log ? static_cast<std::uint8_t>(kMaxLogOps) : std::uint8_t{0}});
  }
  if (in.size < 3 || in.data[0] != crtp::kTocCmdItemV2) {
    return std::nullopt;  // v1 commands and garbage: not modelled, no answer
  }
  const auto id = static_cast<std::uint16_t>(in.data[1] | in.data[2] << 8);
  if (id >= count) {
    return crtp::encode_toc_item_past_end(port);
  }
  const crtp::TocItemView item =
      log ? crtp::TocItemView{id, static_cast<std::uint8_t>(log_[id].type), log_[id].group,
                              log_[id].name}
          : crtp::TocItemView{id, params_[id].type_byte, params_[id].group, params_[id].name};
  auto reply = crtp::encode_toc_item_reply(port, item);
  return reply ? std::optional<crtp::Packet>(*reply) : std::nullopt;
}

LogParamService::Block* LogParamService::find_block(std::uint8_t id) {
  for (Block& b : blocks_) {
    if (b.used && b.id == id) {
      return &b;
    }
  }
  return nullptr;
}

std::size_t LogParamService::ops_in_use() const {
  std::size_t n = 0;
  for (const Block& b : blocks_) {
    n += b.used ? b.count : 0;
  }
  return n;
}

std::size_t LogParamService::active_blocks() const {
  return static_cast<std::size_t>(
      std::count_if(blocks_.begin(), blocks_.end(), [](const Block& b) { return b.used; }));
}

std::uint8_t LogParamService::append(Block& block, const crtp::LogControlRequest& request) {
  for (std::size_t i = 0; i < request.variable_bytes.size() / 3; ++i) {
    std::size_t bytes = 0;
    for (std::size_t k = 0; k < block.count; ++k) {
      bytes += crtp::log_type_size(block.vars[k].type);
    }
    // The firmware masks the nibble and looks its size up; a nibble it has no type for has
    // size 0 there: treat it as a byte-sized type so it cannot overflow the block.
    const auto var = crtp::log_request_variable(request, i);
    const LogType type = var ? var->type : LogType::kUint8;
    if (bytes + crtp::log_type_size(type) > crtp::kLogMaxValueBytes ||
        block.count >= block.vars.size()) {
      return crtp::kErrTooBig;
    }
    if (ops_in_use() >= kMaxLogOps) {
      return crtp::kErrNoMemory;
    }
    const std::uint16_t id =
        var ? var->id
            : static_cast<std::uint16_t>(request.variable_bytes[i * 3 + 1] |
                                         request.variable_bytes[i * 3 + 2] << 8);
    if (id >= log_.size()) {
      return crtp::kErrNoEntry;  // raw addresses (0xFFFF) are not modelled either
    }
    block.vars[block.count++] = {id, type};
  }
  return 0;
}

crtp::Packet LogParamService::log_control(const crtp::Packet& in, std::int64_t t_ns) {
  const std::uint8_t command = in.size > 0 ? in.data[0] : 0;
  const std::uint8_t block_id = in.size > 1 ? in.data[1] : 0;
  crtp::LogControlReply reply{static_cast<crtp::LogCommand>(command), block_id, 0};
  const auto request = crtp::decode_log_control_request(in);
  if (!request) {
    // Unknown command: ENOEXEC; a known one cut short reads whatever follows (zeros here).
    reply.error =
        request.error() == crtp::DecodeError::kTooShort ? crtp::kErrNoEntry : crtp::kErrNoExec;
    return crtp::encode_log_control_reply(reply);
  }
  Block* block = find_block(request->block);
  switch (request->command) {
    case crtp::LogCommand::kCreate: {
      if (block != nullptr) {
        reply.error = crtp::kErrExists;
        break;
      }
      const auto free =
          std::find_if(blocks_.begin(), blocks_.end(), [](const Block& b) { return !b.used; });
      if (free == blocks_.end()) {
        reply.error = crtp::kErrNoMemory;
        break;
      }
      *free = Block{};
      free->used = true;
      free->id = request->block;
      reply.error = append(*free, *request);
      break;
    }
    case crtp::LogCommand::kAppend:
      reply.error = block != nullptr ? append(*block, *request) : crtp::kErrNoEntry;
      break;
    case crtp::LogCommand::kDelete:
      if (block != nullptr) {
        *block = Block{};
      }
      reply.error = block != nullptr ? 0 : crtp::kErrNoEntry;
      break;
    case crtp::LogCommand::kStart:
    case crtp::LogCommand::kStartMs:
      if (block == nullptr) {
        reply.error = crtp::kErrNoEntry;
        break;
      }
      block->running = true;
      block->period_ns = std::int64_t{request->period_ms} * kNsPerMs;
      block->next_ns = t_ns + block->period_ns;
      break;
    case crtp::LogCommand::kStop:
      if (block != nullptr) {
        block->running = false;
      }
      reply.error = block != nullptr ? 0 : crtp::kErrNoEntry;
      break;
    case crtp::LogCommand::kReset:
      blocks_ = {};
      break;
  }
  return crtp::encode_log_control_reply(reply);
}

std::size_t LogParamService::due(std::int64_t t_ns, std::span<crtp::Packet> out) {
  std::size_t n = 0;
  for (Block& b : blocks_) {
    if (!b.used || !b.running || t_ns < b.next_ns || n >= out.size()) {
      continue;
    }
    // Stamped with the tick it fell due at, as the firmware's timer runs the block then.
    const std::int64_t stamp_ns = b.period_ns == 0 ? t_ns : b.next_ns;
    const auto t_ms = static_cast<std::uint32_t>((stamp_ns / kNsPerMs) & 0xFFFFFF);
    crtp::Packet p = crtp::encode_log_data_header(b.id, t_ms);
    for (std::size_t k = 0; k < b.count; ++k) {
      if (!crtp::append_log_value(p, b.vars[k].type, log_[b.vars[k].var].value)) {
        break;
      }
    }
    out[n++] = p;
    if (b.period_ns == 0) {
      b.running = false;  // single shot
    } else {
      b.next_ns += b.period_ns * ((t_ns - b.next_ns) / b.period_ns + 1);  // on its grid
    }
  }
  return n;
}

crtp::ParamValue LogParamService::param_value(std::size_t i) const {
  const auto type = static_cast<crtp::ParamType>(params_[i].type_byte & kTypeNibble);
  auto v = crtp::param_value_from_double(type, params_[i].value);
  return v ? *v : crtp::ParamValue{type, {}};
}

std::optional<crtp::Packet> LogParamService::param_read(const crtp::Packet& in) const {
  const auto id = crtp::decode_param_read_request(in);
  if (!id) {
    return std::nullopt;
  }
  if (*id >= params_.size()) {
    return crtp::encode_param_error_reply(crtp::kParamReadChannel, *id, crtp::kErrNoEntry);
  }
  return crtp::encode_param_read_reply(*id, param_value(*id));
}

std::optional<crtp::Packet> LogParamService::param_write(const crtp::Packet& in) {
  const auto write = crtp::decode_param_write(in);
  if (!write) {
    return std::nullopt;
  }
  if (write->id >= params_.size()) {
    return crtp::encode_param_error_reply(crtp::kParamWriteChannel, write->id, crtp::kErrNoEntry);
  }
  SimParam& p = params_[write->id];
  if ((p.type_byte & kReadOnly) != 0) {
    return std::nullopt;  // the firmware answers nothing
  }
  const auto type = static_cast<crtp::ParamType>(p.type_byte & kTypeNibble);
  const auto value = crtp::param_value_from_bytes(type, write->value);
  if (!value) {
    return std::nullopt;  // short value: the firmware would copy whatever follows; not modelled
  }
  p.value = crtp::param_value_as_double(*value);
  ++param_writes_;
  return in;  // the echo
}

std::optional<crtp::Packet> LogParamService::param_set_by_name(const crtp::Packet& in) {
  if (in.size < 1 || in.data[0] != 0x00) {
    return std::nullopt;
  }
  std::size_t offset = 1;
  const auto group = crtp::read_toc_name(in.payload(), offset);
  const auto name = group ? crtp::read_toc_name(in.payload(), offset) : std::nullopt;
  if (!name || offset >= in.size) {
    return std::nullopt;
  }
  const std::uint8_t type_byte = in.data[offset++];
  crtp::Packet reply = in;
  reply.size = static_cast<std::uint8_t>(offset);  // [0, group, name, errno]: errno replaces type
  std::uint8_t& error = reply.data[offset - 1];
  std::optional<std::size_t> index;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (params_[i].group == *group && params_[i].name == *name) {
      index = i;
    }
  }
  if (!index) {
    error = crtp::kErrNoEntry;
    return reply;
  }
  SimParam& p = params_[*index];
  if (type_byte != (p.type_byte & ~(kCore | kReadOnly))) {
    error = crtp::kErrInvalid;
    return reply;
  }
  if ((p.type_byte & kReadOnly) != 0) {
    error = crtp::kErrAccess;
    return reply;
  }
  const auto type = static_cast<crtp::ParamType>(p.type_byte & kTypeNibble);
  const auto value = crtp::param_value_from_bytes(type, in.payload().subspan(offset));
  if (!value) {
    error = crtp::kErrInvalid;
    return reply;
  }
  p.value = crtp::param_value_as_double(*value);
  ++param_writes_;
  error = 0;
  return reply;
}

bool LogParamService::set_log(std::string_view full_name, double value) {
  const auto i = find(log_, full_name);
  if (i) {
    log_[*i].value = value;
  }
  return i.has_value();
}

std::optional<double> LogParamService::param(std::string_view full_name) const {
  const auto i = find(params_, full_name);
  return i ? std::optional<double>(params_[*i].value) : std::nullopt;
}

bool LogParamService::set_param(std::string_view full_name, double value) {
  const auto i = find(params_, full_name);
  if (i) {
    params_[*i].value = value;
  }
  return i.has_value();
}

}  // namespace fbpf::core::sim
