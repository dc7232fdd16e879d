fbpf_test(NAME test_experiment
  SOURCES surface_strength_test.cpp
  LIBS fbpf::experiment)
