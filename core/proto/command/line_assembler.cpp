#include "core/proto/command/line_assembler.hpp"

namespace fbpf::core::proto::command {

LineAssembler::LineAssembler(std::size_t max_line_bytes) : max_line_bytes_(max_line_bytes) {
  pending_.reserve(max_line_bytes_);
}

}  // namespace fbpf::core::proto::command
