# Shared by the executables: configuration loading, logging set-up, stopping on SIGINT/SIGTERM.
fbpf_library(NAME app_config
  SOURCES config.cpp toml_reader.cpp camera_calibration.cpp stop_signals.cpp
  PUBLIC fbpf::core_fbpf fbpf::core_vision fbpf::core_control fbpf::tomlpp
         fbpf::drivers_mocap_natnet fbpf::drivers_radio fbpf::drivers_camera
  PRIVATE fbpf::platform)

# The tools' man pages and bash completion, generated from their CLI11 definitions; the version;
# one parse with one set of exit codes (cli_parse.hpp).
fbpf_library(NAME cli_reference
  SOURCES cli_reference.cpp cli_parse.cpp
  PUBLIC CLI11::CLI11)
target_compile_definitions(fbpf_cli_reference PUBLIC FBPF_VERSION="${PROJECT_VERSION}")

# The flight log's topics and schemas (docs/flight-log.md §3): fbpfd's and the experiment's.
fbpf_library(NAME flight_log_topics
  SOURCES flight_log_topics.cpp
  PUBLIC fbpf::core_log nlohmann_json::nlohmann_json)
