fbpf_test(NAME test_experiment
  SOURCES arena_file_test.cpp surface_strength_test.cpp
  LIBS fbpf::experiment)
