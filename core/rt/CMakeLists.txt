# Real-time primitives: lock-free rings and cells, latency histograms, traces, the RT event
# log's records. Pure: no clock reads, no threads, no logging sink; what touches the OS (the
# clock, RtThread, the periodic loop, memory locking, the drain into spdlog) is
# drivers/platform's (docs/design.md §1, §2).
fbpf_library(NAME core_rt
  SOURCES frame_pool.cpp latency_histogram.cpp trace_buffer.cpp
  PUBLIC fbpf::core_common)
