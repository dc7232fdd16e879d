fbpf_test(NAME test_experiment
  SOURCES surface_strength_test.cpp trial_logs_test.cpp
  LIBS fbpf::experiment fbpf::core_log nlohmann_json::nlohmann_json)
