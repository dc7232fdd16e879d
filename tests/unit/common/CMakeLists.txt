fbpf_test(NAME test_common
  SOURCES units_test.cpp uri_query_test.cpp clock_source_test.cpp
  LIBS fbpf::core_common)
