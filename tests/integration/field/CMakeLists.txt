fbpf_test(NAME test_field_cli SOURCES field_cli_test.cpp LIBS nlohmann_json::nlohmann_json fbpf::platform
  LABELS unit integration DEPENDS fbpf)
