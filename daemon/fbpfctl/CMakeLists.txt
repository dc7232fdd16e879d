# fbpfctl: the command-line client of fbpfd's command socket (docs/command-protocol.md).
fbpf_executable(NAME fbpfctl
  SOURCES main.cpp
  LIBS fbpf::core_proto_command fbpf::cli_reference CLI11::CLI11)
