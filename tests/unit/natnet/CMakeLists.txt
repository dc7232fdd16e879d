fbpf_test(NAME test_natnet_codec
  SOURCES fixtures_test.cpp roundtrip_test.cpp bad_input_test.cpp latency_test.cpp
  LIBS fbpf::core_proto_natnet fbpf::platform)
