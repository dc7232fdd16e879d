fbpf_test(NAME test_crtp SOURCES crtp_test.cpp downlink_test.cpp log_param_test.cpp LIBS fbpf::core_proto_crtp)
