fbpf_test(NAME test_command_server SOURCES command_server_test.cpp
  LIBS fbpf::command_server
  LABELS integration unit)
fbpf_test(NAME test_fbpfctl SOURCES fbpfctl_test.cpp
  LIBS fbpf::command_server
  LABELS integration threads
  DEPENDS fbpfctl)
