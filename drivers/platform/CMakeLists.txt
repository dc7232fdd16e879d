# The platform layer: what touches the OS for every driver, tool and the daemon. The monotonic
# clock, RT threads with priority and CPU (falling back and saying so), memory locking, the
# periodic loop, trace scopes, the drain of the RT event logs into spdlog, whole-file reads, and
# the one status-and-error shape every device kind reports through (DeviceStatus).
fbpf_library(NAME platform
  SOURCES rt_thread.cpp event_drain.cpp device_status.cpp read_file.cpp
  PUBLIC fbpf::core_common fbpf::core_rt Threads::Threads spdlog::spdlog)
