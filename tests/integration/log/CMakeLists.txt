# `fbpf log` on a flight log written here with the daemon's topics (docs/flight-log.md): info
# (text and --json), export (CSV a topic), plot (the figures), and the errors.
fbpf_test(NAME test_log_cli SOURCES log_cli_test.cpp
  LIBS fbpf::core_log nlohmann_json::nlohmann_json
  LABELS unit integration DEPENDS fbpf)
