# The flight log's container: MCAP records encoded and decoded in memory (docs/flight-log.md).
# Pure: the writer hands its bytes to the caller, the reader takes a file's bytes; the file I/O
# is the daemon's and the tools'.
fbpf_library(NAME core_log
  SOURCES crc32.cpp mcap_writer.cpp mcap_reader.cpp
  PUBLIC fbpf::core_common)
