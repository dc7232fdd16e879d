# The OS layer every driver and the daemon use: whole-file reads (read_file.hpp).
fbpf_library(NAME platform
  SOURCES read_file.cpp
  PUBLIC fbpf::core_common)
