// The Crazyflie's log (port 5) and param (port 2) services as the host reaches them, for the
// simulated Crazyflies (the live world's vehicle, the fake Crazyradio's and the UDP test peer's):
// a log TOC and a param TOC, log blocks sent at their periods, parameter reads and writes.
//
// What it models (facts from the firmware's log.c and param_logic.c; docs/crtp.md §8):
// - TOC v2 info and items; an id past the end gets the lone [0x02].
// - Log control: create v2 (EEXIST for a block id in use, ENOMEM with all 16 blocks or all 128
//   variable slots taken), append v2 (ENOENT for an unknown block or variable id, E2BIG past the
//   26 value bytes; the variables before the failing one stay in the block, as in the firmware),
//   delete, start (period in 10 ms units; 0 = one packet now), start v2 (ms), stop, reset;
//   ENOENT for an unknown block, ENOEXEC for an unknown command. Every request is answered
//   [command, block, errno].
// - Log data: [block, ms since boot mod 2^24, values], the values converted to the type the
//   block asked for (a float sent as FP16, an integer sent as a float).
// - Params: read → [id, 0, value] or [id, ENOENT]; write → the same packet back, [id, ENOENT],
//   or nothing at all for a read-only parameter; set by name (misc channel) → ENOENT, EINVAL
//   (another type), EACCES (read-only) or 0.
// The TOC CRC is fbpf's CRC-32 chained over each entry's type, group and name, like the
// firmware's: the same table gives the same CRC, another table another one.
// Not modelled: v1 TOC commands, raw-address log variables, persistent params, the
// value-updated notices.
// Thread context: thread-bound. Construction allocates; handle() and due() do not.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/proto/crtp/log.hpp"
#include "core/proto/crtp/packet.hpp"
#include "core/proto/crtp/param.hpp"

namespace fbpf::core::sim {

namespace crtp = core::proto::crtp;

struct SimLogVariable {
  std::string group;
  std::string name;
  crtp::LogType type = crtp::LogType::kFloat;
  double value = 0.0;
};

struct SimParam {
  std::string group;
  std::string name;
  std::uint8_t type_byte = 0;  // param.hpp: the type nibble plus read-only/core bits
  double value = 0.0;
};

// The firmware's names, types and order for the variables fbpf reads and a few more (pm.*,
// stateEstimate.*, stabilizer.*, supervisor.info), and the params it sets
// (stabilizer.estimator, locSrv.extPosStdDev / extQuatStdDev, ...), with their defaults.
[[nodiscard]] std::vector<SimLogVariable> crazyflie_log_variables();
[[nodiscard]] std::vector<SimParam> crazyflie_params();

// CRC-32 (IEEE 802.3, reflected, as the firmware's crc32.c) of `bytes`, continuing `crc`.
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

class LogParamService {
 public:
  static constexpr std::size_t kMaxBlocks = 16;     // the firmware's LOG_MAX_BLOCKS
  static constexpr std::size_t kMaxLogOps = 128;    // LOG_MAX_OPS
  static constexpr std::size_t kMaxBlockVars = 26;  // 26 one-byte values at the most

  LogParamService() : LogParamService(crazyflie_log_variables(), crazyflie_params()) {}
  LogParamService(std::vector<SimLogVariable> log, std::vector<SimParam> params);

  // The reply to one uplink packet on port 2 or 5 (nothing for other ports, a read-only write
  // or a request the firmware ignores). `t_ns` is the Crazyflie's time since boot; a block
  // started now sends its first packet at t_ns + its period (period 0: at t_ns).
  [[nodiscard]] std::optional<crtp::Packet> handle(const crtp::Packet& in, std::int64_t t_ns);
  // The log data packets due at `t_ns`, written into `out` (at most kMaxBlocks); returns how
  // many. A block late by several periods sends one packet (the firmware's timer does too).
  std::size_t due(std::int64_t t_ns, std::span<crtp::Packet> out);

  // The simulation's side: a log variable's value by "group.name" (false when there is none).
  bool set_log(std::string_view full_name, double value);
  // A parameter's value by "group.name" (as written by the host), or nothing.
  [[nodiscard]] std::optional<double> param(std::string_view full_name) const;
  bool set_param(std::string_view full_name, double value);

  [[nodiscard]] std::uint32_t log_crc() const { return log_crc_; }
  [[nodiscard]] std::uint32_t param_crc() const { return param_crc_; }
  [[nodiscard]] std::size_t active_blocks() const;
  // Parameter writes accepted so far (read-only refusals and errors not counted).
  [[nodiscard]] std::uint64_t param_writes() const { return param_writes_; }

 private:
  struct BlockVar {
    std::uint16_t var = 0;
    crtp::LogType type = crtp::LogType::kFloat;
  };
  struct Block {
    bool used = false;
    std::uint8_t id = 0;
    bool running = false;
    std::int64_t period_ns = 0;
    std::int64_t next_ns = 0;
    std::size_t count = 0;
    std::array<BlockVar, kMaxBlockVars> vars{};
  };

  std::optional<crtp::Packet> toc(const crtp::Packet& in, crtp::Port port) const;
  crtp::Packet log_control(const crtp::Packet& in, std::int64_t t_ns);
  std::uint8_t append(Block& block, const crtp::LogControlRequest& request);
  std::optional<crtp::Packet> param_read(const crtp::Packet& in) const;
  std::optional<crtp::Packet> param_write(const crtp::Packet& in);
  std::optional<crtp::Packet> param_set_by_name(const crtp::Packet& in);
  Block* find_block(std::uint8_t id);
  [[nodiscard]] std::size_t ops_in_use() const;
  [[nodiscard]] crtp::ParamValue param_value(std::size_t i) const;

  std::vector<SimLogVariable> log_;
  std::vector<SimParam> params_;
  std::uint32_t log_crc_ = 0;
  std::uint32_t param_crc_ = 0;
  std::array<Block, kMaxBlocks> blocks_{};
  std::uint64_t param_writes_ = 0;
};

}  // namespace fbpf::core::sim
