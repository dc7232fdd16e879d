fbpf_test(NAME test_natnet_capture
  SOURCES capture_test.cpp options_test.cpp
  LIBS fbpf::drivers_mocap_natnet)
# Real sockets on loopback, a server thread during start-up.
fbpf_test(NAME test_natnet_loopback
  SOURCES loopback_test.cpp
  LIBS fbpf::drivers_mocap_natnet
  LABELS unit threads)
fbpf_test(NAME test_mocap_config
  SOURCES mocap_config_test.cpp
  LIBS fbpf::app_config)
