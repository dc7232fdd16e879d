fbpf_test(NAME test_platform
  SOURCES read_file_test.cpp
  LIBS fbpf::platform)
