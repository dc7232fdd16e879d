fbpf_test(NAME test_command_protocol SOURCES command_test.cpp LIBS fbpf::core_proto_command)
