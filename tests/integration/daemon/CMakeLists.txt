# fbpfd end to end on loopback: the daemon library in the test's process and the executable.
fbpf_test(NAME test_fbpfd SOURCES daemon_test.cpp
  LIBS fbpf::daemon fbpf_udp_crazyflie fbpf::drivers_mocap_natnet
  LABELS integration threads
  DEPENDS fbpfd TIMEOUT 240)
