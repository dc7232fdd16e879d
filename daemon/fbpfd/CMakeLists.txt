# fbpfd's parts. The command socket server (docs/command-protocol.md) is a library of its own so
# that its tests and fbpfctl's run it without the rest of the daemon; the daemon is a library too
# (fbpf::daemon), so that integration tests run it in their own process (under umockdev's fake
# Crazyradio, under TSan) exactly as the executable does.
fbpf_library(NAME command_server
  SOURCES command_server.cpp
  PUBLIC fbpf::core_proto_command)

fbpf_library(NAME daemon
  SOURCES daemon.cpp control_loop.cpp devices.cpp command_handler.cpp status.cpp notify.cpp
          journal_sink.cpp flight_log.cpp profiler.cpp telemetry_sender.cpp vehicle.cpp
  PUBLIC fbpf::app_config fbpf::command_server
  PRIVATE fbpf::core_adapters fbpf::core_log fbpf::flight_log_topics fbpf::platform fbpf::opencv
          spdlog::spdlog PkgConfig::SYSTEMD)
target_compile_definitions(fbpf_daemon PRIVATE FBPF_VERSION="${PROJECT_VERSION}")

fbpf_executable(NAME fbpfd
  SOURCES main.cpp
  LIBS fbpf::daemon fbpf::app_config fbpf::cli_reference CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(fbpfd PRIVATE FBPF_VERSION="${PROJECT_VERSION}")
