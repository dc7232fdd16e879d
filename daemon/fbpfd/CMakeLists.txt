# fbpfd's parts. The command socket server (docs/command-protocol.md) is a library of its own so
# that its tests and fbpfctl's run it without the rest of the daemon.
fbpf_library(NAME command_server
  SOURCES command_server.cpp
  PUBLIC fbpf::core_proto_command)
