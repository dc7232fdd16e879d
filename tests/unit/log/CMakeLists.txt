fbpf_test(NAME test_log_mcap
  SOURCES mcap_test.cpp
  LIBS fbpf::core_log)

# Its own program: the counting allocator replaces the whole process's.
fbpf_test(NAME test_log_mcap_alloc
  SOURCES mcap_alloc_test.cpp
  LIBS fbpf::core_log fbpf_test_alloc_counter)
