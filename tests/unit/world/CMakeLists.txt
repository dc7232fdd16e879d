fbpf_test(NAME test_world
  SOURCES arena_file_test.cpp paper_setup_test.cpp
  LIBS fbpf::world)
