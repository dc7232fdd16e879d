fbpf_fuzz(NAME fuzz_command SOURCES fuzz_command.cpp LIBS fbpf::core_proto_command
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
