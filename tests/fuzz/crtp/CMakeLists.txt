fbpf_fuzz(NAME fuzz_crtp_downlink SOURCES fuzz_crtp_downlink.cpp LIBS fbpf::core_proto_crtp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
fbpf_fuzz(NAME fuzz_crtp_log_param SOURCES fuzz_crtp_log_param.cpp LIBS fbpf::core_proto_crtp
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus_log_param)
