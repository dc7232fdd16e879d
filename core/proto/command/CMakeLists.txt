# The command socket protocol: newline-delimited JSON requests and replies (docs/command-protocol.md).
fbpf_library(NAME core_proto_command
  SOURCES command.cpp line_assembler.cpp
  PUBLIC fbpf::core_common nlohmann_json::nlohmann_json)
