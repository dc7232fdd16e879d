fbpf_test(NAME test_control
  SOURCES blocks_test.cpp flight_controller_test.cpp state_table_test.cpp
          alloc_counter.cpp
  LIBS fbpf::core_control)
