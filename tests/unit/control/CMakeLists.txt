fbpf_test(NAME test_control
  SOURCES blocks_test.cpp flight_controller_test.cpp state_table_test.cpp
  LIBS fbpf::core_control fbpf_test_alloc_counter)
