fbpf_test(NAME test_rt
  SOURCES primitives_test.cpp histogram_test.cpp thread_test.cpp trace_log_test.cpp
          device_status_test.cpp
  LIBS fbpf::platform nlohmann_json::nlohmann_json)
# Multi-thread stress tests: TSan runs label `threads` (release runs every label).
fbpf_test(NAME test_rt_stress
  SOURCES stress_test.cpp
  LIBS fbpf::platform
  LABELS threads)
