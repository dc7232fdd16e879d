# Shared by the executables: configuration loading, logging set-up.
fbpf_library(NAME app_config
  SOURCES config.cpp toml_reader.cpp
  PUBLIC fbpf::core_fbpf fbpf::core_control fbpf::tomlpp)
