# Real-time plumbing: lock-free primitives, RT threads, latency histograms, traces, RT event log.
# The one part of core/ that reads clocks and starts threads: it is what the daemon's threads
# are built from (docs/design.md §1, §2).
fbpf_library(NAME core_rt
  SOURCES frame_pool.cpp latency_histogram.cpp rt_thread.cpp trace_buffer.cpp event_log.cpp
  PUBLIC fbpf::core_common Threads::Threads spdlog::spdlog)
