fbpf_test(NAME test_adapters
  SOURCES setpoint_packets_test.cpp pose_vision_test.cpp
  LIBS fbpf::core_adapters fbpf::core_sim)
